"""What a verdict means: precision-aware verdicts of the solve quantities, the arbiter, vacuous passes, base hints.

* :func:`precision_verdicts`: every compared quantity records the ``dtype`` the
  implementation computed in. A quantity that solves with ``M``
  (:data:`~phasescrew.reference.solve_bounds.SOLVES_M`, from the registry) is
  judged per state: a state passes when its error is within ``tolerance +
  bound_s``, ``bound_s = solve_factor(chain, dtype) c_s / scale``
  (:func:`~phasescrew.reference.precision.solve_factor`: ``SAFETY depth
  eps(dtype)``; ``c_s`` of
  :func:`~phasescrew.reference.solve_bounds.bound_coefficients`, computed
  where the error exceeds the tolerance). Every state within: ``passed``, and
  ``agrees_at_precision`` when some state needed its bound. The recursions
  keep the flat tolerance (a float32 implementation's recursion within
  ``10 dof eps`` is still marked ``agrees_at_precision``, and still fails).
* :func:`arbitrate_solves`: for each solve quantity over the tolerance somewhere
  (it fails, or it passes at precision), the arbiter of
  :mod:`phasescrew.reference.arbiter` on its worst states: who is closer to
  the answer in extended precision is worth knowing in both cases (a pass at
  precision says that the two sides differ by what rounding allows, not
  which one rounds less).
* :func:`conditioning`: where ``cond(M)`` makes the bounds large, the joints of
  ``M``'s smallest eigenvector and the lightest bodies.
* :func:`vacuous_reason`, :func:`floating_base_hint`: a pass with nothing to
  compare (no mass; a quantity zero on both sides), and a fixed-base
  validation of a URDF whose root link carries mass.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from ..model.record import Chain
from ..reference.arbiter import arbitrate
from ..reference.precision import DEFAULT_DTYPE, agrees_at_precision, machine_epsilon, precision_band, solve_factor
from ..reference.solve_bounds import SOLVES_M
from .comparison import Comparison
from ..report.result import extra_base
from ..report.result import SolveBound, Status

__all__ = ["diagnosis_dtype", "precision_verdicts", "arbitrate_solves", "conditioning", "vacuous_reason", "floating_base_hint",
           "ARBITER_STATES", "LARGE_BOUND"]

#: How many of an arbitrated quantity's worst states the arbiter computes.
ARBITER_STATES = 3

#: ``cond(M) eps(dtype)`` above which the report names what makes ``M`` ill-conditioned (relative to the tolerance).
LARGE_BOUND = 1.0


def verdict_dtype(comparison: Comparison) -> str:
    """The dtype a comparison's precision verdicts use: the run's ``dtype`` setting, else the implementation's
    declared ``DTYPE`` (:class:`~phasescrew.contract.Declared`), else float64."""
    return comparison.settings.dtype or comparison.declared.dtype or DEFAULT_DTYPE


def diagnosis_dtype(comparison: Comparison) -> str:
    """The dtype the diagnosis's ``precision`` hypothesis names: the run's ``dtype`` setting, else the
    implementation's declared ``DTYPE`` (phasescrew's engine declares float64); float32 for one that declares
    nothing (computing in single precision is then a hypothesis worth testing: MJX, Newton and Genesis do by
    default)."""
    return comparison.settings.dtype or comparison.declared.dtype or "float32"


def _solve_verdict(r, err: np.ndarray, coef: np.ndarray | None, conditions, tolerance: float, dtype: str,
                   k: float):
    """``(status, agrees, SolveBound, precision_tolerance)`` of one solve quantity from its per-state errors
    (``k``: :func:`~phasescrew.reference.precision.solve_factor`)."""
    scale = float(r.scale) if r.scale is not None and r.scale > 0 and math.isfinite(r.scale) else math.inf
    coef = np.zeros(err.shape) if coef is None else coef[:err.shape[0]]
    bound = np.where(np.isfinite(coef), k * coef / scale, math.inf) if math.isfinite(scale) else np.full(err.shape,
                                                                                                        math.inf)
    over = np.flatnonzero(~(err <= tolerance))                   # NaN errors count as over
    beyond = over[~(err[over] <= tolerance + bound[over])]
    cond = None if conditions is None else np.asarray(conditions)[:err.shape[0]]
    if over.size:
        ratio = np.where(np.isfinite(err[over]), err[over] / (tolerance + bound[over]), math.inf)
        s = int(over[int(np.argmax(ratio))])
        crange = () if cond is None else (float(np.min(cond[over])), float(np.max(cond[over])))
        verdict = SolveBound(dtype, int(over.size), int(beyond.size), s, float(err[s]), float(bound[s]),
                             None if cond is None else float(cond[s]), crange)
    else:
        verdict = SolveBound(dtype, 0, 0)
    passed = r.non_finite_states == 0 and beyond.size == 0 and extra_base(r) is None
    status = Status.PASSED if passed else Status.FAILED
    limit = tolerance + (float(bound[verdict.state]) if verdict.state is not None else 0.0)
    return status, bool(passed and over.size), verdict, limit


def precision_verdicts(comparison: Comparison, results: dict, dtype) -> dict:
    """``results`` with the precision verdicts of the module docstring (``dtype``: the implementation's)."""
    dtype = str(np.dtype(dtype))
    dof = comparison.chain.nv
    out = dict(results)
    for name, r in results.items():
        if r.status not in (Status.PASSED, Status.FAILED):
            continue
        if name in SOLVES_M and name in comparison.errors:
            tol = r.tolerance if r.tolerance is not None else comparison.tolerance
            status, agrees, verdict, limit = _solve_verdict(
                r, np.asarray(comparison.errors[name], dtype=float), comparison.solve_bounds.get(name),
                comparison.conditions, tol, dtype, solve_factor(comparison.chain, dtype))
            out[name] = dataclasses.replace(r, status=status, dtype=dtype, precision_tolerance=limit,
                                            agrees_at_precision=agrees, solve_bound=verdict)
            continue
        band = precision_band(dtype, name, dof)
        within = (r.status is Status.FAILED and r.non_finite_states == 0 and extra_base(r) is None
                  and agrees_at_precision(r.max_rel_error, band))
        out[name] = dataclasses.replace(r, dtype=dtype, precision_tolerance=band, agrees_at_precision=within)
    return out


def arbitrate_solves(comparison: Comparison, results: dict) -> dict:
    """Each solve quantity over the tolerance at some state (failing, or passing at precision) with the arbiter's
    verdict on its worst states (at most :data:`ARBITER_STATES` of the states the comparison kept: the worst
    state, then the first chunk's largest errors)."""
    out = dict(results)
    for name, r in results.items():
        over = r.status is Status.FAILED or (r.status is Status.PASSED and r.agrees_at_precision)
        if name not in SOLVES_M or not over or r.worst_state is None or extra_base(r):
            continue
        w = r.worst_state
        d = comparison.derivatives
        deriv = d is not None and name in d.reference
        pool_in = d.inputs if d is not None and deriv else comparison.inputs
        pool_ref = d.reference.get(name) if d is not None and deriv else comparison.reference.get(name)
        pool_ours = d.values.get(name) if d is not None and deriv else comparison.values.get(name)
        err = np.asarray(comparison.errors.get(name, []), dtype=float)
        picks = [int(w.index)]
        if isinstance(pool_ours, np.ndarray) and pool_ref is not None and err.size:
            kept = err[:int(np.shape(pool_ours)[0])]
            for s in np.argsort(-np.where(np.isfinite(kept), kept, math.inf)):
                if len(picks) >= ARBITER_STATES:
                    break
                if int(s) not in picks:
                    picks.append(int(s))
        rows = {int(w.index): ({a: np.asarray(w.inputs[a]) for a in ("q", "v", "tau", "p")}, w.ours, w.ref)}
        for s in picks[1:]:
            assert pool_ours is not None
            assert pool_ref is not None
            rows[s] = ({a: np.asarray(pool_in[a][s]) for a in ("q", "v", "tau", "p")}, pool_ours[s], pool_ref[s])
        inputs = {a: np.stack([rows[s][0][a] for s in picks]) for a in ("q", "v", "tau", "p")}
        ours = np.stack([np.asarray(rows[s][1], dtype=float) for s in picks])
        ref = np.stack([np.asarray(rows[s][2], dtype=float) for s in picks])
        coef = comparison.solve_bounds.get(name)                # the verdict's c_s, 0 where within the tolerance
        own = None if coef is None else np.asarray([coef[s] if s < len(coef) else 0.0 for s in picks])
        verdict = arbitrate(comparison.chain, name, inputs, ours, ref, float(r.scale or 0.0), picks, own)
        out[name] = dataclasses.replace(r, arbiter=verdict.to_dict())
    return out


def conditioning(comparison: Comparison, dtype) -> dict | None:
    """What makes ``M`` ill-conditioned, when ``cond(M) eps(dtype)`` exceeds :data:`LARGE_BOUND` times the
    tolerance: at the worst-conditioned state of the first chunk, the joints of ``M``'s smallest eigenvector
    (components over 0.1 of its largest) and the three lightest bodies (mass, smallest principal inertia)."""
    chain, M = comparison.chain, comparison.reference.get("mass_matrix")
    if M is None or not comparison.max_condition_number * machine_epsilon(dtype) > LARGE_BOUND * comparison.tolerance:
        return None
    cond = np.asarray(comparison.conditions)[:M.shape[0]]
    s = int(np.argmax(np.where(np.isfinite(cond), cond, -1.0)))
    lam, vec = np.linalg.eigh(M[s])
    x = np.abs(vec[:, 0])
    coords = _coordinate_names(chain)
    joints = [coords[i] for i in np.argsort(-x) if x[i] >= 0.1 * x.max()]
    light = []
    for j in np.argsort(np.asarray(chain.masses)):
        m = float(chain.masses[j])
        c = np.asarray(chain.first_moments[j]) / m if m > 0 else np.zeros(3)
        Ic = np.asarray(chain.rotational_inertias[j]) - m * (c @ c * np.eye(3) - np.outer(c, c))
        light.append({"joint": chain.joint_names[j], "link": chain.link_names[j] if chain.link_names else "",
                      "mass": m, "min_inertia": float(np.min(np.linalg.eigvalsh(Ic)))})
        if len(light) == 3:
            break
    return {"state": s, "condition_number": float(cond[s]), "smallest_eigenvalue": float(lam[0]),
            "smallest_eigenvector_joints": joints, "lightest_bodies": light,
            "sentence": (f"M is ill-conditioned (cond {float(cond[s]):.2g} at state {s}): its smallest eigenvalue "
                         f"{float(lam[0]):.2g} moves {', '.join(joints[:6])}; the lightest bodies: "
                         + ", ".join(f"{b['link'] or b['joint']} ({b['mass']:.2g} kg, {b['min_inertia']:.2g} kg m^2)"
                                     for b in light))}


def _coordinate_names(chain: Chain) -> list[str]:
    out = []
    for j, name in enumerate(chain.joint_names):
        n = int(chain.joint_nv[j])
        out += [name] if n == 1 else [f"{name}[{i}]" for i in range(n)]
    return out


def vacuous_reason(chain: Chain, results: dict) -> str | None:
    """Why a pass says nothing: the robot has no mass, or every compared quantity is zero on both sides."""
    if not float(np.sum(chain.masses)) > 0.0:
        return "the robot has no mass: every dynamic quantity is zero on both sides, so the pass compares nothing"
    compared = [r for r in results.values() if r.status in (Status.PASSED, Status.FAILED)]
    if compared and all(r.vacuous for r in compared):
        return "every compared quantity is identically zero on both sides: the pass compares nothing"
    return None


def floating_base_hint(chain: Chain) -> str | None:
    """A note when a fixed-base validation's URDF has mass in its root link (no joint to a world link)."""
    if chain.floating_base or not chain.urdf_text:
        return None
    from ..model.urdf import parse_urdf
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            model = parse_urdf(chain.urdf_text)
        except Exception:  # noqa: BLE001 - a hint never breaks a report
            return None
    root = model.links.get(model.root)
    if root is None or not root.has_inertial or not root.mass > 0:
        return None
    return (f"the root link {model.root!r} carries mass ({root.mass:g} kg) and no joint attaches it to a world link: "
            "validated as fixed base, its mass plays no role; if the robot is free-floating (a legged robot, a "
            "humanoid), validate it with --floating-base (floating_base=True)")
