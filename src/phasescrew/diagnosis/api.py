"""``diagnose``: from a failing quantity to a cause, on values the implementation already computed.

:func:`~.run.diagnose` runs the implementation once on ``samples`` states (or
takes its ``values``), compares every quantity with Pinocchio like
:func:`~phasescrew.validate`, and for every failing quantity localizes the
disagreement (:mod:`.localize`) and searches the catalogue
(:mod:`.catalogue`) for the variants of the robot under which Pinocchio
agrees with the implementation (:mod:`.search`). :func:`diagnose_values` is
the same on values already at hand (what ``validate(..., diagnose=True)``
calls). The implementation is never run again: every hypothesis is a
variant of the *reference*.

Each failing quantity gets a list, best first, of entries, each a
:class:`~phasescrew.report.finding.Finding` (read as its JSON object too)::

    {"hypothesis": id, "target": name | [names] | None, "residual_max_rel_error": r,
     "explains": bool, "closest": bool, "evidence": one sentence}

``explains`` is true when the hypothesis brings the quantity within the
tolerance, makes no passing quantity fail, and every value it fitted is
physically admissible (no negative armature, mass or principal moment, no
gravity of a non-standard magnitude). When nothing explains it, the
first entry has ``hypothesis = "unexplained"``, the localization as
evidence and the quantity's own error as residual; the entries after it
are the hypotheses that reduce the error most. ``closest`` marks every
entry that is a reading which does not explain (rendered "closest, does
not explain"). The evidence sentence quotes what supports a reading besides
the outputs: the loader's warning about the link, the peer's own message
naming it (``messages``), the peer's known behaviour (its adapter's
``KNOWN_BEHAVIOURS``; :mod:`.evidence`). A passing quantity has an
empty list. The diagnosis uses at most ``samples`` states (the first ones,
plus the worst state of each failing quantity): enough to tell an exact
reconciliation (residuals at rounding level) from a near miss. A quantity
the implementation returned NaN or inf for at some states, agreeing at the
others, opens with the ``non_finite`` entry instead (:mod:`.non_finite`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._text import sci
from ..contract.quantities import NAMES
from ..reference.pinocchio import PinocchioReference
from ..reference.precision import SOLVES_M, precision_band, solve_factor
from ..reference.solve_bounds import state_coefficients
from ..report.finding import Finding
from ..report.result import Status, extra_base
from .catalogue import HYPOTHESES, UNEXPLAINED
from .evidence import priors
from .localize import FLOAT32_BAND, localize, parts
from .non_finite import non_finite_finding
from .derivative_models import Cause, DerivativeModel
from ..report.shown import LOCALIZATION, shown
from .search import MAX_PARTS, SearchContext, Evaluated, predictor, prepare, run_search

__all__ = ["diagnose_values", "with_derivatives", "precision_bands", "Diagnosis", "render_text", "unsupported", "DEFAULT_SAMPLES", "TIME_BUDGET",
           "MAX_FINDINGS", "HYPOTHESES", "UNEXPLAINED", "CLOSEST"]

#: States a diagnosis uses (the validation's first ones, plus the worst state of each failing quantity).
DEFAULT_SAMPLES = 32
#: Seconds the search may take for one robot before it stops and says so.
TIME_BUDGET = 30.0
#: Entries per failing quantity.
MAX_FINDINGS = 5
#: A hypothesis that reconciles nothing is listed only if it leaves less than this fraction of the error.
USEFUL = 0.9
#: How every renderer labels a reading that does not explain the quantity.
CLOSEST = "closest, does not explain"


@dataclass(frozen=True)
class Diagnosis:
    """The diagnosis of one implementation on one robot.

    ``findings``: failing quantity -> its entries, best first (module
    docstring); ``localization``: failing quantity -> where and how it
    deviates (:func:`~.localize.localize`); ``parts``: for ``tau``/``h``,
    which of its parts deviates; ``search``: what was tried and whether the
    search stopped short (``stopped``: the reason, or ``None``).
    """

    robot: str
    implementation: str
    tolerance: float
    states: int
    findings: dict = field(default_factory=dict)
    localization: dict = field(default_factory=dict)
    parts: dict = field(default_factory=dict)
    search: dict = field(default_factory=dict)
    causes: dict = field(default_factory=dict, repr=False, compare=False)   # failing value -> its Cause (not in JSON)

    def __getitem__(self, quantity: str) -> list:
        """The entries of ``quantity``, best first (empty when it passes or was not diagnosed)."""
        return list(self.findings.get(quantity, ()))

    @property
    def failing(self) -> tuple:
        return tuple(self.findings)

    def top(self, quantity: str) -> Finding | None:
        entries = self.findings.get(quantity, ())
        return entries[0] if entries else None

    def to_dict(self) -> dict:
        return {"robot": self.robot, "implementation": self.implementation, "tolerance": self.tolerance,
                "states": self.states, "findings": {k: [dict(e) for e in v] for k, v in self.findings.items()},
                "localization": self.localization, "parts": self.parts, "search": self.search}

    def __str__(self) -> str:
        return render_text(self)


def render_text(d: Diagnosis, quantities=None) -> str:
    """The ranked lists as plain text (what ``phasescrew diagnose`` prints); ``quantities``: only these.

    Per quantity: where it deviates (the localization), then every entry, each marked ``explains``,
    ``unexplained`` or ``closest, does not explain`` with its reason; then ``shown:``, what every report shows
    of it (:func:`~.shown.shown`).
    """
    lines = [f"{d.robot}: {d.implementation} against Pinocchio, {d.states} states, tolerance {d.tolerance:g}"]
    names = list(quantities) if quantities is not None else list(d.findings)
    if not d.findings and quantities is None:
        lines.append("every checked quantity agrees: nothing to diagnose")
    for k in names:
        if k not in d.findings:
            lines.append(f"{k}: agrees (nothing to diagnose)")
            continue
        lines.append(f"{k}: {d.localization[k]['sentence'].split(': ', 1)[-1]}")
        if d.parts.get(k):
            lines.append(f"  parts: {d.parts[k].split(': ', 1)[1]}")
        entries = [e for e in map(Finding.of, d.findings[k]) if e.hypothesis != LOCALIZATION]
        for i, e in enumerate(entries, 1):
            target = e.target if not isinstance(e.target, list) else ", ".join(e.target)
            mark = "explains" if e.explains else "unexplained" if e.hypothesis == UNEXPLAINED else CLOSEST
            r = e.residual_max_rel_error
            lines.append(f"  {i}. {e.hypothesis}" + (f" [{target}]" if target else "")
                         + (f": residual {r:.1e}, {mark}" if r is not None else f": {mark}"))
            lines.append(f"     {e.evidence}")
            if not e.explains and e.reason and e.reason not in e.evidence:
                lines.append(f"     does not explain: {e.reason}")
        said = shown(d.findings[k])
        if said is not None:
            lines.append(f"  shown: {said.label}" + ("" if said.explains else " (nothing explains it)"))
    s = d.search
    if s:
        lines.append(f"search: {s['singles_tried']} of {s['singles_total']} single hypotheses, "
                     f"{s['combinations_tried']} combinations, {s['seconds']:.1f} s"
                     + (f"; {s['stopped']}" if s.get("stopped") else ""))
    return "\n".join(lines)


def with_derivatives(d: Diagnosis, findings: dict) -> Diagnosis:
    """``d`` with the derivative quantities' entries (:func:`~.derivatives.derivative_findings`) added: their
    findings, and their localization (the first entry) as ``localization[k]["sentence"]``."""
    if not findings:
        return d
    loc = dict(d.localization)
    for k, entries in findings.items():
        first = Finding.of(entries[0])
        loc[k] = {"quantity": k, "sentence": first.evidence, "deviating": first.target or [],
                  "pattern": None}
    return dataclasses.replace(d, findings={**d.findings, **findings}, localization=loc)


def unsupported(chain) -> str | None:
    """Why the diagnosis cannot handle ``chain`` (``None`` when it can).

    It works on chains of 1-DoF joints, fixed-base or on a free base
    (``floating_base=True``: the free joint ``root_joint`` first), their
    ``<mimic>`` joints independent or coupled (``mimic=True``). The URDF
    variants are loaded with the same model settings; the coordinate maps
    (reversed axes in the projection, permutations, armature) act on the
    1-DoF joints' own coordinates only: the free joint's 6 velocity
    coordinates are kept whole, a coupled mimic joint has none (it follows
    its master's). Planar or floating joints inside a URDF's tree are not
    diagnosed (yet): their coordinates are neither one per joint nor the
    free base's, and the URDF edits do not handle them.

    On a chain read from MJCF there is no URDF to edit: the hypotheses are those without edits (the
    readings of the outputs and of the chain's own numbers: the reference frames, the centre of mass's
    convention, coordinates, armature, gravity, ...; :func:`~.catalogue.candidates`), on any of its joints,
    ball and free joints' coordinates kept whole as a free base's are.
    """
    if chain.source_format != "urdf":
        return None
    free = 1 if getattr(chain, "floating_base", False) else 0
    coupled = tuple(getattr(chain, "mimic_master", ())) or (-1,) * len(chain.joint_names)
    inner = [n for j, (n, q, v) in enumerate(zip(chain.joint_names, chain.joint_nq, chain.joint_nv))
             if j >= free and (q, v) != (1, 1) and not (coupled[j] >= 0 and (q, v) == (0, 0))]
    if inner:
        return ("the diagnosis handles 1-DoF joints (with a free base, coupled mimic joints) only (this model has "
                "planar or floating "
                f"joints inside the tree: {', '.join(inner[:4])}{' ...' if len(inner) > 4 else ''})")
    return None


def _target(t: tuple):
    if not t:
        return None
    return t[0] if len(t) == 1 else list(t)


def _entry(ev: Evaluated, name: str, e0: float, tolerance: float, band: float = FLOAT32_BAND,
           dtype: str = "float32") -> Finding:
    c = ev.candidate
    r = ev.residuals[name]
    others = [n for n in ev.reconciled if n != name]
    reason = ""
    if ev.explains(name):
        text = f"agrees with Pinocchio to {sci(r, 0, zero='0')} once {c.phrase}"
        if r > tolerance:
            text = (f"agrees with Pinocchio to {sci(r, 0, zero='0')}, the rounding level of {dtype} (at most "
                    f"{band:.1e} of the scale, its {dtype} precision band, no structured hypothesis closer), once "
                    f"{c.phrase}")
        if c.note:
            text += f": {c.note}"
        if others:
            text += f"; the same reconciles {', '.join(others)}"
    elif name in ev.reconciled and not c.admissible:
        reason = f"would agree with Pinocchio to {sci(r, 0, zero='0')}, but a fitted value is not physical ({c.inadmissible})"
        text = f"{CLOSEST}: {c.phrase}: {reason}"
    elif name in ev.reconciled:
        reason = (f"would agree with Pinocchio to {sci(r, 0, zero='0')}, but then {', '.join(ev.contradicted)} would fail (they "
                  "agree as they are)")
        text = f"{CLOSEST}: {c.phrase}: {reason}"
    else:
        factor = e0 / r if r > 0 else math.inf
        reason = f"reduces the error from {e0:.1e} to {r:.1e} ({factor:.3g} times smaller), not within {ev.limit:g}"
        if not c.admissible:
            reason += f"; a fitted value is not physical ({c.inadmissible})"
        text = f"{CLOSEST}: {c.phrase}: {reason}"
        if others:
            text += f"; it reconciles {', '.join(others)}"
    if c.evidence:
        text += "; evidence: " + "; ".join(c.evidence)
    return Finding(c.hypothesis, _target(c.target), float(r), bool(ev.explains(name)), text,
                   closest=not ev.explains(name), reason=reason or None)


def _unexplained(name: str, loc: dict, part: str | None, best: Evaluated | None, e0: float,
                 stopped: str | None) -> Finding:
    text = f"no hypothesis of the catalogue (nor a combination searched, up to {MAX_PARTS}) reconciles it"
    text += "; " + loc["sentence"].split(": ", 1)[1]
    if part:
        text += "; " + part.split(": ", 1)[1]
    if best is not None:
        r = best.residuals[name]
        why = _entry(best, name, e0, 0.0).reason or ""
        text += f"; {CLOSEST}: {best.candidate.hypothesis} ({best.candidate.phrase}) leaves {r:.1e}"
        if why and not why.startswith("reduces"):
            text += f": it {why}"
        elif not best.candidate.admissible:
            text += f" with a value that is not physical ({best.candidate.inadmissible})"
    if stopped:
        text += f"; search: {stopped}"
    target = loc["deviating"] if loc["deviating"] and len(loc["deviating"]) < len(loc["joint_errors"] or {}) else None
    return Finding(UNEXPLAINED, _target(tuple(target)) if target else None, float(e0), False, text, closest=False)


def _findings(ctx: SearchContext, name: str, evaluated, loc: dict, part, stopped) -> tuple:
    e0 = float(loc["max_rel_error"])
    useful = [ev for ev in evaluated if name in ev.reconciled or ev.residuals[name] < e0 * USEFUL]
    # A combination with a part that cannot change this quantity (damping for M) leaves it as its other parts
    # do: it says nothing about this quantity that the smaller combination does not.
    useful = [ev for ev in useful if all(not p.effects or name in p.effects for p in ev.candidate.parts)]
    # A combination whose smaller part already explains this quantity says nothing more about it.
    explaining = [frozenset(id(p) for p in (ev.candidate.parts or (ev.candidate,))) for ev in useful
                  if ev.explains(name)]
    useful = [ev for ev in useful if not any(
        s < frozenset(id(p) for p in ev.candidate.parts) for s in explaining)] if explaining else useful
    # Among the hypotheses that reconcile the quantity, residuals are rounding noise: the simpler first (fewer
    # parts, fewer names); the others by their residual.
    useful.sort(key=lambda ev: (not ev.explains(name), name not in ev.reconciled, -ev.score,
                                0.0 if name in ev.reconciled else ev.residuals[name]) + ev.simplicity)
    entries = [_entry(ev, name, e0, ctx.tolerance, ctx.bands.get(name, FLOAT32_BAND), ctx.dtype)
               for ev in useful[:MAX_FINDINGS]]
    if useful and useful[0].explains(name):
        # Hypotheses that explain exactly as much: the outputs at hand cannot tell them apart; say so.
        same = [ev for ev in useful[1:] if ev.explains(name) and set(ev.reconciled) == set(useful[0].reconciled)
                and ev.candidate.size == 1]
        if same:
            entries[0] = entries[0].with_evidence("; these outputs cannot tell it from: "
                                                  + "; ".join(f"{ev.candidate.hypothesis} ({ev.candidate.phrase})"
                                                              for ev in same[:2]))
    if not entries or not entries[0].explains:
        entries = [_unexplained(name, loc, part, useful[0] if useful else None, e0, stopped)] + \
                  entries[:MAX_FINDINGS - 1]
    return tuple(entries), (useful[0] if useful and useful[0].explains(name) else None)


def _cause(ctx: SearchContext, ev: Evaluated) -> Cause:
    """What the derivative diagnosis applies of a value's explanation ``ev`` (:class:`~.derivative_models.Cause`)."""
    c = ev.candidate
    target = ", ".join(c.target)
    return Cause(c.hypothesis + (f" [{target}]" if target else ""), c.phrase, tuple(ev.reconciled),
                 lambda: DerivativeModel(ctx.chain, predictor(ctx, c)[0], analytic=not c.transforms))


def _peer_name(label: str) -> str:
    """``phasescrew.peers.pybullet`` -> ``pybullet`` (the name the evidence quotes)."""
    return str(label).rsplit(".", 1)[-1] or "the implementation"


def _subset(n_states: int, samples: int, worst) -> np.ndarray:
    first = list(range(min(n_states, samples)))
    return np.array(sorted(set(first) | {int(w) for w in worst if w is not None and w < n_states}), dtype=int)


def precision_bands(chain, ref: dict, inputs: dict, scale: dict, dtype: str, tolerance: float) -> tuple[dict, dict]:
    """``(bands, state_bands)``: what the ``precision`` hypothesis allows each quantity when computed in ``dtype``.

    ``bands``: quantity -> one number relative to its scale: the recursions' band
    (:func:`~phasescrew.reference.precision.precision_band`); for a quantity that solves with ``M``, the largest of
    its ``state_bands``. ``state_bands``: solve quantity -> per state of ``inputs`` the verdict's own limit there,
    ``tolerance + solve_factor(chain, dtype) c_s / scale`` (``c_s`` of
    :func:`~phasescrew.reference.solve_bounds.state_coefficients`, at every state: the same bound the verdict
    judges a state by, so that a quantity the verdict fails at its dtype is never explained by that dtype's
    rounding).
    """
    bands, state_bands = {}, {}
    k = solve_factor(chain, dtype)
    every = np.arange(np.shape(inputs["q"])[0])
    reference = None
    for name, D in scale.items():
        if name in SOLVES_M and name in ref and "mass_matrix" in ref:
            reference = reference or PinocchioReference(chain)
            c = state_coefficients(chain, reference, name, inputs, ref, every)
            state_bands[name] = float(tolerance) + (np.where(np.isfinite(c), k * c / D, math.inf) if D > 0
                                                    else np.full(c.shape, math.inf))
            bands[name] = float(np.max(state_bands[name])) if c.size else float(tolerance)
        else:
            bands[name] = precision_band(dtype, name, chain.nv)
    return bands, state_bands


def diagnose_values(chain, ours: dict, ref: dict, inputs: dict, results: dict, tolerance: float, *,
                    implementation: str = "implementation", samples: int = DEFAULT_SAMPLES,
                    time_budget: float = TIME_BUDGET, messages=(), known=None, dtype: str = "float32") -> Diagnosis:
    """The diagnosis of values already computed (``validate``'s; the implementation is not called).

    ``ours``: quantity -> the implementation's array on the states
    ``inputs`` (``q, v, a, tau, p``, ``(B, dof)``; entries that are not arrays
    are ignored); ``ref``: Pinocchio's values there (as
    :meth:`~phasescrew.reference.PinocchioReference.evaluate` returns them);
    ``results``: quantity -> :class:`~phasescrew.report.result.QuantityResult`
    of the comparison (its ``status`` says failing or passing, its ``scale``
    is the error measure's denominator). ``messages``: lines the
    implementation printed or logged (evidence when one names a link);
    ``known``: its known behaviours, hypothesis id -> sentence (the
    ``KNOWN_BEHAVIOURS`` of a peer's adapter; :mod:`.evidence`). ``dtype``: the precision the implementation
    computes in (its ``DTYPE``): the ``precision`` hypothesis's band and words are that dtype's, never float32's
    for a float64 implementation.
    """
    t0 = time.perf_counter()
    arrays = {k: np.asarray(v, dtype=float) for k, v in ours.items() if isinstance(v, np.ndarray) and k in ref}
    failing = tuple(k for k in NAMES if k in arrays and results[k].status is Status.FAILED)
    passing = tuple(k for k in NAMES if k in arrays and results[k].status is Status.PASSED)
    B = inputs["q"].shape[0]
    if not failing:
        return Diagnosis(chain.name, implementation, float(tolerance), int(B))
    idx = _subset(B, int(samples), [results[k].worst_state.index for k in failing if results[k].worst_state]
                  + [results[k].solve_bound.state for k in failing if results[k].solve_bound is not None])
    sub_inputs: dict = {k: np.ascontiguousarray(inputs[k][idx]) for k in ("q", "v", "a", "tau", "p")}
    if "frames" in inputs:                       # the frame set of the frame-level quantities
        sub_inputs["frames"] = tuple(inputs["frames"])
    sub_ours = {k: arrays[k][idx] for k in failing + passing}
    sub_ref = {k: np.asarray(ref[k])[idx] for k in set(failing + passing) | {"mass_matrix", "v_p"} if k in ref}
    scale = {k: float(results[k].scale) for k in failing + passing}
    loc = {k: localize(chain, k, arrays[k], ref[k], scale[k], tolerance) for k in failing}
    for k in failing:
        end = extra_base(results[k])
        if end is not None and loc[k]["max_rel_error"] <= tolerance:     # failing by its shape alone
            loc[k] = {**loc[k], "pattern": None, "deviating": [], "sentence": (
                f"{k}: returned for {chain.dof + 6} coordinates (6 free-base ones {end}); its fixed-base block "
                f"agrees (largest error {loc[k]['max_rel_error']:.1e})")}
    part = {k: p for k in failing if (p := parts(k, arrays, ref, inputs, scale[k], tolerance))}
    ctx = SearchContext(chain, sub_inputs, sub_ours, sub_ref, scale, failing, passing, float(tolerance),
                  patterns={k: loc[k]["pattern"] for k in failing},
                  extended={k: e for k in failing if (e := extra_base(results[k])) is not None})
    ctx.bands, ctx.state_bands = precision_bands(chain, sub_ref, sub_inputs, scale, str(np.dtype(dtype)), tolerance)
    ctx.dtype = str(np.dtype(dtype))
    prepare(ctx, loc)
    ctx.priors = priors(chain, ctx.layout, messages, known, peer=_peer_name(implementation))
    spent = time.perf_counter() - t0
    found = run_search(ctx, time_budget=max(0.0, float(time_budget) - spent))
    made = {k: _findings(ctx, k, found.evaluated, loc[k], part.get(k), found.stopped) for k in failing}
    findings = {k: entries for k, (entries, _) in made.items()}
    for k in failing:                    # NaN or inf at some states, the others agreeing: said so, first
        if (nf := non_finite_finding(arrays[k], ref[k], scale[k], tolerance)) is not None:
            findings[k] = (nf,) + tuple(e for e in findings[k] if e.hypothesis != UNEXPLAINED)[:MAX_FINDINGS - 1]
    causes = {k: _cause(ctx, ev) for k, (_, ev) in made.items() if ev is not None}
    search = {"singles_total": found.singles_total, "singles_tried": found.singles_tried,
              "combinations_tried": found.combinations_tried, "explained_all": found.explained_all,
              "stopped": found.stopped, "refused": found.refused, "seconds": time.perf_counter() - t0}
    return Diagnosis(chain.name, implementation, float(tolerance), int(idx.size), findings, loc, part, search, causes)
