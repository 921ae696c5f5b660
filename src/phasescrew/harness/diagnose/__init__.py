"""Diagnosis: from a failing quantity to a cause (localization, a catalogue of hypotheses, a bounded search).

:func:`diagnose` (also ``phasescrew.diagnose``) and :func:`diagnose_values`
(:mod:`.run`, :mod:`.api`); the hypotheses and their fixed ids (one registry of
:class:`Hypothesis` records, :data:`REGISTRY`, :mod:`.catalogue`; their proposers
in :mod:`.readings` and :mod:`.repairs`; the evidence besides the outputs in
:mod:`.evidence`); URDF variants (:mod:`.variants`); output transforms
and the reference predictions (:mod:`.predict`); localization
(:mod:`.localize`); ranking and combinations (:mod:`.search`); the derivatives'
diagnosis (:mod:`.derivatives`, :mod:`.derivative_models`); and what every
renderer shows of a diagnosis (:func:`shown`, :mod:`.shown`).
"""

from .api import DEFAULT_SAMPLES, MAX_FINDINGS, TIME_BUDGET, Diagnosis, diagnose_values, render_text
from .run import diagnose
from .catalogue import EFFECTS, HYPOTHESES, REGISTRY, UNEXPLAINED, Hypothesis
from .derivatives import DERIVATIVE_HYPOTHESES
from .shown import Shown, cause_label, cause_sentence, shown

__all__ = ["diagnose", "diagnose_values", "Diagnosis", "render_text", "HYPOTHESES", "UNEXPLAINED", "EFFECTS",
           "REGISTRY", "Hypothesis", "DEFAULT_SAMPLES", "TIME_BUDGET", "MAX_FINDINGS", "DERIVATIVE_HYPOTHESES",
           "Shown", "shown", "cause_label", "cause_sentence"]
