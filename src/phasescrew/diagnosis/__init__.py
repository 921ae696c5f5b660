"""Diagnosis: from a failing quantity to a cause (localization, a catalogue of hypotheses, a bounded search).

:func:`diagnose_values` (:mod:`.api`: the diagnosis of values already computed; it never runs anything,
:func:`phasescrew.diagnose` is the run, :mod:`phasescrew.compare.diagnose`); the hypotheses and their fixed ids (one registry of
:class:`Hypothesis` records, :data:`REGISTRY`, :mod:`.catalogue`; their proposers
in :mod:`.readings` and :mod:`.repairs`; the evidence besides the outputs in
:mod:`.evidence`); URDF variants (:mod:`.variants`); output transforms
and the reference predictions (:mod:`.predict`); localization
(:mod:`.localize`); ranking and combinations (:mod:`.search`); the derivatives'
diagnosis (:mod:`.derivatives`, :mod:`.derivative_models`); and what every
renderer shows of a diagnosis (:func:`shown`, :mod:`.shown`).
"""

from .api import DEFAULT_SAMPLES, MAX_FINDINGS, TIME_BUDGET, Diagnosis, diagnose_values, render_text
from .catalogue import EFFECTS, HYPOTHESES, REGISTRY, UNEXPLAINED, Hypothesis
from .derivative_diagnosis import DERIVATIVE_HYPOTHESES
from ..report.shown import Shown, cause_label, cause_sentence, shown

__all__ = ["diagnose_values", "Diagnosis", "render_text", "HYPOTHESES", "UNEXPLAINED", "EFFECTS",
           "REGISTRY", "Hypothesis", "DEFAULT_SAMPLES", "TIME_BUDGET", "MAX_FINDINGS", "DERIVATIVE_HYPOTHESES",
           "Shown", "shown", "cause_label", "cause_sentence"]
