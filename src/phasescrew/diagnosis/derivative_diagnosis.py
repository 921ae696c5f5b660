"""The diagnosis of a derivative quantity that disagrees with Pinocchio.

:func:`diagnose_derivative` works on the values the comparison already holds (the implementation's
derivative on the first ``derivative_samples`` states, Pinocchio's, and -- when the implementation gives the
value too -- the differences of its own values, :mod:`phasescrew.compare.own_values`) plus reference
evaluations (:mod:`.derivative_models`); the implementation is not called again. It returns entries in the
form of the value diagnosis (``hypothesis``, ``target``, ``residual_max_rel_error``, ``explains``,
``evidence``, and ``reason`` for one that does not explain). The first is always the localization (where
the derivative deviates: by column, the coordinates whose derivatives are off); then every hypothesis,
those that explain first (:data:`DERIVATIVE_HYPOTHESES`, ids fixed):

* ``transposed``, ``base_linear_first``, ``world_frame_tangent``, ``scaled_column``, ``scaled_row``,
  ``finite_difference``, ``dropped_*_term(s)``: a way of taking the derivative otherwise, each a prediction
  from a model's derivative. They are tried on Pinocchio's model, and -- when the value diagnosis explains
  a failing value by a cause (:class:`~.derivative_models.Cause`) -- on that cause's model too, so that a
  transposed derivative of a model whose inertial rpy is ignored is named ``transposed``, on that model;
* ``propagated``: the cause of the failing value applied to the derivative reference (a URDF variant's
  analytical derivative, or the differences of the transformed values); it explains only when its residual
  is within the tolerance (:data:`~.derivative_models.DIFFERENCE_PRECISION` for differences);
* ``follows_own_values``: the derivative agrees with the differences of the implementation's own values,
  which fail: "your values' model differs from Pinocchio's, and your derivatives follow it";
* ``not_own_derivative``: the derivative disagrees with those differences, and the differences agree with
  Pinocchio: "your derivatives are not those of your values".

Ranking among the entries that explain: a way of taking the derivative (on Pinocchio's model, then on the
value cause's) before ``propagated``, before the two readings of the implementation's own values; those
that do not explain follow by residual. A hypothesis explains when its residual (the implementation against
its prediction, in the registry's error measure and denominator) is within the tolerance.
"""

from __future__ import annotations

import dataclasses
import itertools
from types import MappingProxyType

import numpy as np

from ..model.record import Chain
from ..contract.quantities import BY_NAME
from ..report.finding import Finding
from .computed import DerivativeRun, OwnValues
from .derivative_models import (DIFFERENCE_PRECISION, Cause, DerivativeModel, base_order, forward_differences,
                                free_root, residual, term_split, world_frame)

__all__ = ["diagnose_derivative", "derivative_findings", "DERIVATIVE_HYPOTHESES", "STEPS", "OwnValues", "coordinate_names"]

#: The finite-difference steps tried by the ``finite_difference`` hypothesis.
STEPS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
#: The entries of a derivative's diagnosis: id -> what it supposes (ids fixed; ``docs/diagnose-catalogue.md``).
DERIVATIVE_HYPOTHESES = MappingProxyType({
    "localization": "where the derivative deviates: the coordinates whose columns exceed the tolerance (not a cause)",
    "transposed": "rows and columns exchanged (dM_dq: its three axes in another order)",
    "base_linear_first": "the free base's 6 coordinates in Pinocchio's (v; omega) order, on the rows, the columns "
                         "or both",
    "world_frame_tangent": "the free base's coordinates along the world-frame twist (exp(xi) T instead of "
                           "T exp(xi)), on the rows, the columns or both, each axis transformed by its kind",
    "scaled_column": "one coordinate's column scaled by a constant (a recursion bug), with the factor and joint",
    "scaled_row": "one coordinate's row scaled by a constant, with the factor and joint",
    "finite_difference": "forward or central differences of the value with a step 1e-2 .. 1e-9, undeclared",
    "dropped_dM_dq_term": "dtau_dq (dFD_dq) without its dM/dq . a term",
    "dropped_velocity_terms": "dtau_dq (dFD_dq) without its velocity terms",
    "dropped_gravity_term": "dtau_dq (dFD_dq) without its static dg/dq term",
    "propagated": "the cause the value diagnosis found for the value it follows, applied to the derivative",
    "follows_own_values": "the derivative is that of the implementation's own values, which fail",
    "not_own_derivative": "the derivative is not that of the implementation's own values, which agree with Pinocchio",
})
_STATES = 3          # states of the worst errors on which the step estimate differences
_RANK = {"propagated": 2, "follows_own_values": 3, "not_own_derivative": 4}


def coordinate_names(chain: Chain) -> list[str]:
    """One name per velocity coordinate: the joint's, ``name#k`` for a joint of several."""
    names = []
    for j, name in enumerate(chain.joint_names):
        nv = chain.joint_nv[j]
        names += [name] if nv == 1 else [f"{name}#{k}" for k in range(nv)]
    return names


def _entry(hypothesis, target, r, limit, evidence, reason: str = "", rank: int = 0) -> Finding:
    r = None if r is None else float(r)
    explains = r is not None and r <= limit
    why = None if explains else (reason or (f"leaves {r:.1e}, over {limit:g}" if r is not None else "not checked"))
    return Finding(hypothesis, target, r, bool(explains), evidence, reason=why, rank=rank)


def _localize(chain, name, ours, ref, scale, tolerance) -> Finding:
    """The columns (last axis) whose error exceeds the tolerance."""
    col_err = np.max(np.abs(ours - ref).reshape(-1, ours.shape[-1]), axis=0) / scale
    bad = [int(c) for c in np.flatnonzero(col_err > tolerance)]
    names = coordinate_names(chain)
    which = [names[c] if c < len(names) else f"#{c}" for c in bad]
    if not bad:
        sentence = "no column exceeds the tolerance alone"
    elif len(bad) == ours.shape[-1]:
        sentence = "every column (every coordinate's derivative) is off"
    else:
        sentence = f"the derivative along {', '.join(which)} is off (column{'s' if len(bad) > 1 else ''} " \
                   f"{', '.join(map(str, bad))}); the others agree"
    worst = int(np.argmax(col_err))
    e = _entry("localization", which or None, None, tolerance,
               f"{name}: {sentence}; worst column {names[worst] if worst < len(names) else worst} "
               f"({col_err[worst]:.2e} of the scale {scale:.3g})")
    return dataclasses.replace(e, reason=None)


def _scaled(chain, name, ours, ref, scale, limit, axis: int, on: str, rank: int) -> Finding | None:
    """One coordinate's slice along ``axis`` (last: a column; 1: a row) scaled by a fitted constant."""
    names = coordinate_names(chain)
    best = None
    for c in range(ref.shape[axis]):
        rc, oc = np.take(ref, c, axis=axis), np.take(ours, c, axis=axis)
        rr = float(np.sum(rc * rc))
        if rr == 0.0:
            continue
        s = float(np.sum(oc * rc) / rr)
        pred = np.array(ref)
        idx: list = [slice(None)] * ref.ndim
        idx[axis] = c
        pred[tuple(idx)] = s * rc
        r = residual(ours, pred, scale)
        if best is None or r < best[0]:
            best = (r, c, s)
    if best is None or abs(best[2] - 1.0) < 1e-12:
        return None
    r, c, s = best
    what = "column" if axis == ref.ndim - 1 else "row"
    joint = names[c] if c < len(names) else f"#{c}"
    return _entry(f"scaled_{what}", joint, r, limit,
                  f"{name} agrees with Pinocchio's{on} once the {what} of `{joint}` ({what} {c}) is scaled by "
                  f"{s:.9g} (factor fitted): a recursion that counts that coordinate's term {s:.3g} times",
                  rank=rank)


def _ways(chain: Chain, name: str, ours, ref, inputs: dict, model: DerivativeModel, scale: float,
          tolerance: float, on: str = "", rank: int = 0) -> list[Finding]:
    """Every way of taking the derivative otherwise, predicted from ``ref`` (the derivative of ``model``)."""
    limit = model.precision(tolerance)
    spec = BY_NAME[name]
    found = []
    if ref.ndim == 3:
        found.append(_entry("transposed", name, residual(ours, np.swapaxes(ref, -1, -2), scale), limit,
                            f"{name} agrees with the transpose of Pinocchio's{on}, state by state (rows and columns "
                            "exchanged: the layout [column, row])", rank=rank))
    else:
        for perm in itertools.permutations((1, 2, 3)):
            if perm != (1, 2, 3):
                found.append(_entry("transposed", f"{name} axes {perm}",
                                    residual(ours, np.transpose(ref, (0,) + perm), scale), limit,
                                    f"{name} agrees with Pinocchio's{on} with its axes (i, j, k) in the order "
                                    f"{tuple('ijk'[p - 1] for p in perm)}", rank=rank))
    if free_root(chain) is not None:
        last = ref.ndim - 1
        for target, axes in (("free base columns", (last,)), ("free base rows", tuple(range(1, last))),
                             ("free base rows and columns", tuple(range(1, last + 1)))):
            found.append(_entry("base_linear_first", target, residual(ours, base_order(chain, ref, axes), scale),
                                limit, f"{name} agrees with Pinocchio's{on} with the {target} in Pinocchio's "
                                "(v; omega) order instead of phasescrew's (omega; v)", rank=rank))
            found.append(_entry("world_frame_tangent", target.replace("free base", "free base's"),
                                residual(ours, world_frame(chain, name, ref, inputs["q"], axes), scale), limit,
                                f"{name} agrees with Pinocchio's{on} with the {target} taken along the world-frame "
                                "twist (exp(xi) T instead of T exp(xi): velocity-like axes by Ad(T^-1)^-1, "
                                "force-like ones and derivative columns by Ad(T^-1)^T)", rank=rank))
    for axis in (ref.ndim - 1, 1):
        e = _scaled(chain, name, ours, ref, scale, limit, axis, on, rank)
        if e is not None:
            found.append(e)
    if name in ("dtau_dq", "dFD_dq"):
        for hyp, (what, term) in term_split(model, name, inputs).items():
            found.append(_entry(hyp, what, residual(ours, ref - term, scale), limit,
                                f"{name} agrees with Pinocchio's{on} without the {what} term"
                                + (" (through -M^-1)" if name == "dFD_dq" else ""), rank=rank))
    if spec.derivative_of is not None:
        fd = _finite_difference(model, name, ours, ref, inputs, scale, limit, on, rank)
        if fd is not None:
            found.append(fd)
    return found


def _finite_difference(model, name, ours, ref, inputs, scale, limit, on, rank):
    """The step (and scheme) of differences of the model's values that best reproduces ``ours`` (on the
    states of its largest errors)."""
    err = np.max(np.abs(ours - ref).reshape(ours.shape[0], -1), axis=1)
    idx = np.sort(np.argsort(-err)[:_STATES])
    sub = {k: np.asarray(v)[idx] for k, v in inputs.items() if k in ("q", "v", "a", "tau", "p")}
    best = None
    for scheme in ("forward", "central"):
        for h in STEPS:
            fd = forward_differences(model, name, sub, h, scheme)
            if fd is None:
                return None
            r = residual(ours[idx], fd, scale)
            if best is None or r < best[0]:
                best = (r, h, scheme)
    assert best is not None                      # STEPS is not empty
    r, h, scheme = best
    value = BY_NAME[name].derivative_of
    return _entry("finite_difference", f"{scheme}, h = {h:g}", r, limit,
                  f"{name} is reproduced by {scheme} differences of Pinocchio's {value}{on} with step h = {h:g} "
                  f"to {r:.2e} (steps {STEPS[0]:g} .. {STEPS[-1]:g} tried): a finite-difference implementation; "
                  "declare derivative_method = 'finite_difference' and derivative_step to be judged in its band",
                  rank=rank)


def _propagated(name, ours, inputs, scale, tolerance, value, value_result, cause: Cause | None):
    """The value cause applied to the derivative reference: ``(entry, cause's model, its derivative)``."""
    failing = value_result is not None and value_result.status.value == "failed"
    said = (f"the value {value} fails too (max relative error {value_result.max_rel_error:.2e})" if failing
            else f"the value {value} is not compared here" if value_result is None or value_result.max_rel_error
            is None else f"the value {value} agrees ({value_result.max_rel_error:.1e})")
    if cause is None:
        if not failing:
            return None, None, None
        return _entry("propagated", value, None, tolerance, f"{said}: the derivative of a wrong value is expected to "
                      f"be wrong; fix {value} first", reason=f"{value}'s cause is not known (unexplained): nothing "
                      "to apply to the derivative", rank=_RANK["propagated"]), None, None
    model = cause.model()
    predicted = model.derivative(inputs, name)
    limit = model.precision(tolerance)
    r = residual(ours, predicted, scale) if predicted is not None else None
    how = "its analytical derivative" if model.analytic else "Richardson differences of its values"
    e = _entry("propagated", cause.label, r, limit,
               f"{said}; the value diagnosis found {cause.label} ({cause.phrase}; it explains "
               f"{', '.join(cause.explains)}); {name} agrees with the derivative of that model ({how}) to {r:.1e}: "
               f"fix the model and the derivative follows" if r is not None else said,
               reason="" if r is None else f"the derivative of that model ({how}) leaves {r:.1e}, over {limit:g}: "
               "the derivative has a fault of its own", rank=_RANK["propagated"])
    return e, model, predicted


def _own(name, ours, ref, scale, tolerance, own: OwnValues, value_result) -> Finding:
    """The derivative against the differences of the implementation's own values (module docstring)."""
    band = max(float(tolerance), DIFFERENCE_PRECISION, float(own.estimate))
    r_own = residual(ours, own.array, scale)
    r_ref = residual(own.array, ref, scale)
    failing = value_result is not None and value_result.status.value == "failed"
    how = f"Richardson differences of your own {own.value}" if name != "M_inv" else f"the inverse of your own {own.value}"
    if r_own <= band:
        text = (f"your derivatives are those of your values ({name} agrees with {how} to {r_own:.1e}), and your "
                f"values' model differs from Pinocchio's ({own.value} fails): your derivatives follow it; fix the "
                f"model and both agree" if failing else f"{name} agrees with {how} to {r_own:.1e}")
        e = _entry("follows_own_values", own.value, r_own, band if failing else -1.0, text,
                   reason="" if failing else f"{own.value} agrees with Pinocchio: the derivatives follow values that "
                   "agree, yet differ from Pinocchio's derivative", rank=_RANK["follows_own_values"])
        return e
    text = (f"your derivatives are not those of your values: {name} differs from {how} by {r_own:.1e} of the scale, "
            f"and those agree with Pinocchio's {name} to {r_ref:.1e}: the model is right, its derivative is not")
    return _entry("not_own_derivative", own.value, r_ref, band, text,
                  reason=f"{name} differs from {how} by {r_own:.1e}, and those differ from Pinocchio's by {r_ref:.1e}: "
                  "both the derivative and the values are off", rank=_RANK["not_own_derivative"])


def diagnose_derivative(chain: Chain, name: str, ours, ref, inputs: dict, scale: float, tolerance: float, *,
                        ref_model=None, value_results: dict | None = None, cause: Cause | None = None,
                        own: OwnValues | None = None) -> tuple[Finding, ...]:
    """Diagnosis entries of the failing derivative quantity ``name`` (the localization first, then best first).

    ``ours``, ``ref``: ``(n, ...)`` on the first ``n`` states of ``inputs``; ``scale``: the error measure's
    denominator of the comparison; ``ref_model``: the chain's
    :class:`~phasescrew.reference.PinocchioReference` (``None``: made here); ``value_results``: quantity ->
    result of the same report; ``cause``: the value diagnosis' cause of the value it follows (``propagated``);
    ``own``: the differences of the implementation's own value (:class:`OwnValues`).
    """
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    n = ours.shape[0]
    first = {k: np.asarray(inputs[k])[:n] for k in ("q", "v", "a", "tau", "p")}
    local = _localize(chain, name, ours, ref, scale, tolerance)
    base = DerivativeModel(chain)
    found = _ways(chain, name, ours, ref, first, base, scale, tolerance)
    value = BY_NAME[name].tied_value
    value_result = (value_results or {}).get(value)
    prop, model, predicted = _propagated(name, ours, first, scale, tolerance, value, value_result, cause)
    if prop is not None:
        found.append(prop)
    if cause is not None and model is not None and predicted is not None and prop is not None \
            and not prop.explains:
        found += _ways(chain, name, ours, np.asarray(predicted, dtype=float), first, model, scale, tolerance,
                       on=f" on the model the value diagnosis found ({cause.label})", rank=1)
    if own is not None:
        found.append(_own(name, ours, ref, scale, tolerance, own, value_result))
    found.sort(key=lambda e: (not e.explains, e.rank if e.explains else 0,
                              e.residual_max_rel_error if e.residual_max_rel_error is not None else np.inf))
    return (local,) + tuple(found)


def _cause_for(name: str, causes: dict, results: dict) -> Cause | None:
    """The value cause a failing derivative follows: its tied value's; else, when that value is not compared or
    fails unexplained, the cause that explains the most failing values (``None`` when there is none)."""
    value = BY_NAME[name].tied_value
    if value in causes:
        return causes[value]
    r = results.get(value)
    if r is not None and r.status.value == "passed":
        return None
    return max(causes.values(), key=lambda c: len(c.explains), default=None)


def derivative_findings(chain: Chain, derivatives: DerivativeRun | None, results: dict,
                        causes: dict | None = None) -> dict:
    """Failing derivative quantity -> its entries (:func:`diagnose_derivative`), from a comparison's
    ``derivatives`` (:class:`~.computed.DerivativeRun`; ``None``: none compared) and ``results``; ``causes``: the
    value diagnosis' causes (:attr:`.api.Diagnosis.causes`)."""
    if derivatives is None:
        return {}
    failing = [k for k in derivatives.reference if k in results and results[k].status.value == "failed"]
    out = {}
    for k in failing:
        out[k] = diagnose_derivative(
            chain, k, derivatives.values[k], derivatives.reference[k], derivatives.inputs, results[k].scale,
            results[k].tolerance if results[k].tolerance is not None else 0.0, value_results=results,
            cause=_cause_for(k, causes or {}, results), own=derivatives.own.get(k))
    return out
