"""The harness: check a dynamics implementation against Pinocchio on random states.

:func:`validate` draws ``samples`` states from ``seed``
(:func:`phasescrew.reference.draw_states`: ``q`` uniform in ``[-pi, pi]``,
``v, a, tau`` standard normal, ``(samples, dof)``), evaluates every quantity
the implementation provides (the protocol of :mod:`.protocol`) and
Pinocchio's value of it (:meth:`phasescrew.reference.PinocchioReference.evaluate`),
and summarises the error (:data:`phasescrew.reference.ERROR_MEASURE`) in a
:class:`~.result.Report`.
"""

from __future__ import annotations

import dataclasses
import math
import platform
import time

import numpy as np

from .._version import __version__
from ..errors import ImplementationError, InvalidInputError
from ..model.chain import Chain
from ..model.registry import resolve_robot
from ..reference import loader_notes
from ..reference.metrics import draw_states, natural_floor, relative_errors, summarize
from ..reference.pinocchio import PinocchioReference, pinocchio_version
from ..reference.precision import DEFAULT_DTYPE, agrees_at_precision, precision_band
from .diagnose.api import diagnose_values, unsupported
from .protocol import HAMILTONIAN, QUANTITIES, _exception_text, bind, implementation_label, provided
from .result import QuantityResult, Report, Status, WorstState
from .values import quantity_value

__all__ = ["validate", "DEFAULT_ROBOTS"]

#: fixed-base arms of example-robot-data (no humanoids, quadrupeds, hands or flying bases).
DEFAULT_ROBOTS = (
    "paper_1dof", "paper_2dof", "double_pendulum", "finger_edu", "kinova", "panda", "so100", "so101",
    "talos_left_arm", "ur3", "ur5", "ur10", "xarm7", "z1",
)

_EPS = float(np.finfo(float).eps)


def _loader_notes(chain: Chain) -> list[str]:
    """What Pinocchio did with a file our loader warned about (``phasescrew.loader_notes``, if present)."""
    if not chain.diagnostics:
        return []
    try:
        return [str(n) for n in loader_notes.pinocchio_notes(chain.source, text=chain.urdf_text or None)]
    except Exception as exc:  # noqa: BLE001 - a note must never break a report
        return [f"could not tell what Pinocchio did with this file ({_exception_text(exc)})"]


def validate(robot, *, samples: int = 1000, seed: int = 0, tolerance: float = 1e-9, implementation=None,
             strict: bool = False, quantities=None, isolate: bool = False, timeout: float | None = None,
             floating_base: bool = False, mimic: bool = False, diagnose: bool = True) -> Report:
    """Compare ``implementation`` with Pinocchio on ``samples`` random states of ``robot``.

    ``robot``: a :class:`~phasescrew.Chain`, a robot name, a URDF path or URDF
    text (see :func:`~phasescrew.model.resolve_robot`; ``strict``,
    ``floating_base`` and ``mimic`` go to the loader: a free joint
    ``root_joint`` at the root, checked against Pinocchio's free-flyer model,
    and mimic joints coupled to their masters; the report's ``robot`` says
    which base and mimic model was validated). ``implementation``: anything following the protocol of
    :mod:`phasescrew.harness.protocol` (a module, an object, an object with
    ``prepare(chain)``, or a class constructed with the chain); ``None`` is
    phasescrew's engine (:mod:`phasescrew.engine`). ``quantities``: restrict
    the check to these API names (default: all that the implementation
    provides). The error measure is :data:`~phasescrew.reference.ERROR_MEASURE`;
    a quantity passes when its largest per-state error is ``<= tolerance``
    and every output is finite. The same arguments give the same ``robot``
    and ``quantities``, bit for bit. ``isolate``: run the implementation in a
    child process (:mod:`.isolate`; Pinocchio stays here), so that a crash or
    a hang becomes the ``error`` of the quantity it happened in; ``timeout``
    (seconds for the whole robot, isolated runs only) ends a hang.

    ``diagnose`` (default on): when a quantity fails, say why -- each failing
    quantity's ``diagnosis`` lists the causes found by
    :func:`phasescrew.diagnose` on the values already computed (the
    implementation is not run again; a passing robot costs nothing, a
    failing one at most :data:`~phasescrew.harness.diagnose.TIME_BUDGET`
    seconds); ``diagnostics["diagnosis"]`` says what was searched.
    """
    samples, seed, tolerance = checked_settings(samples, seed, tolerance)
    if timeout is not None and not (isolate and float(timeout) > 0):
        raise InvalidInputError(f"timeout must be a positive number of seconds, with isolate=True; got {timeout}")
    chain = resolve_robot(robot, strict=strict, floating_base=floating_base, mimic=mimic)
    if chain.dof == 0:
        raise InvalidInputError(f"robot {chain.name!r} has no moving joint: nothing to validate")
    if implementation is None:
        from .. import engine as implementation
    label = implementation_label(implementation)
    wanted = QUANTITIES if quantities is None else tuple(quantities)
    unknown = [k for k in wanted if k not in QUANTITIES]
    if unknown:
        raise InvalidInputError(f"unknown quantities {unknown}; known: {', '.join(QUANTITIES)}")
    offered = [k for k in wanted if k in provided(implementation)]
    if not offered:
        raise ImplementationError(f"implementation {label} provides none of {', '.join(wanted)}")

    skipped: dict[str, str] = {}
    for k in QUANTITIES:
        if k not in wanted:
            skipped[k] = "not requested"
        elif k not in offered:
            skipped[k] = f"the implementation has no {k}"
    notes: list[str] = []
    if chain.singular_joints:
        notes.append(f"the mass matrix is singular: the subtree of joint(s) {', '.join(chain.singular_joints)} "
                     "carries no mass, so p = M v does not determine v; " + ", ".join(HAMILTONIAN) + " are skipped")
        for k in HAMILTONIAN:
            skipped.setdefault(k, "the mass matrix is singular (massless subtree of "
                                  f"{', '.join(chain.singular_joints)})")
    todo = [k for k in QUANTITIES if k not in skipped]

    st = draw_states(chain, samples, seed)
    t0 = time.perf_counter()
    ref_model = PinocchioReference(chain)
    try:
        ref = ref_model.evaluate(st["q"], st["v"], st["a"], st["tau"], quantities=todo)
    except np.linalg.LinAlgError:
        for k in HAMILTONIAN:
            if k in todo:
                skipped[k] = "Pinocchio's mass matrix is numerically singular at some state"
        notes.append("Pinocchio's mass matrix is numerically singular at some state: " + ", ".join(HAMILTONIAN)
                     + " are skipped")
        todo = [k for k in todo if k not in skipped]
        ref = ref_model.evaluate(st["q"], st["v"], st["a"], st["tau"], quantities=todo)
    t_ref = time.perf_counter() - t0
    M_ref = ref["mass_matrix"]
    mass_scale = float(np.max(np.abs(M_ref)))
    inputs = {"q": st["q"], "v": st["v"], "a": st["a"], "tau": st["tau"], "p": ref["p"]}
    max_cond = _condition_note(chain, M_ref, tolerance, notes)

    t1 = time.perf_counter()
    if isolate:
        from .isolate import isolated_values
        printed: list[str] = []
        ours = isolated_values(implementation, chain, todo, inputs, timeout=timeout, printed=printed)
        if printed:
            notes.append(f"the implementation printed {len(printed)} line(s) on stdout/stderr; the first: "
                         + " | ".join(printed[:5]))
    else:
        ours = implementation_values(implementation, chain, todo, inputs)
    t_ours = time.perf_counter() - t1

    results: dict[str, QuantityResult] = {}
    errors: dict[str, np.ndarray] = {}
    for k in QUANTITIES:
        if k in skipped:
            results[k] = QuantityResult(Status.SKIPPED, reason=skipped[k])
            continue
        results[k], err = compare(k, ours[k], ref[k], inputs, mass_scale, tolerance)
        if err is not None:
            errors[k] = err

    results = precision_verdicts(results, getattr(implementation, "DTYPE", DEFAULT_DTYPE), chain.nv, max_cond)
    t2 = time.perf_counter()
    searched = None
    if diagnose and any(e.status is Status.FAILED for e in results.values()) and unsupported(chain):
        notes.append(f"no diagnosis of the failing quantities: {unsupported(chain)}")
    elif diagnose and any(e.status is Status.FAILED for e in results.values()):
        found = diagnose_values(chain, ours, ref, inputs, results, tolerance, implementation=label)
        for k, entries in found.findings.items():
            results[k] = dataclasses.replace(results[k], diagnosis=entries)
        searched = {"states": found.states, **found.search,
                    "localization": {k: v["sentence"] for k, v in found.localization.items()}, "parts": found.parts}
    t_diag = time.perf_counter() - t2

    passed = all(e.passed for e in results.values() if e.status is not Status.SKIPPED)
    return Report(
        robot={"name": chain.name, "source": str(chain.source), "sha256": chain.urdf_sha256,
               "dof": chain.dof, "joint_names": list(chain.joint_names), **_model_description(chain)},
        settings={"samples": samples, "seed": seed, "tolerance": tolerance, "strict": bool(strict),
                  "implementation": label, "quantities": list(wanted), "isolate": bool(isolate),
                  "timeout": None if timeout is None else float(timeout), **_backend_setting(implementation)},
        versions={"phasescrew": __version__, "pinocchio": pinocchio_version(), "numpy": np.__version__,
                  "python": platform.python_version()},
        quantities=results,
        diagnostics={"loader_warnings": list(chain.diagnostics), "pinocchio_notes": _loader_notes(chain),
                     "notes": notes, "max_condition_number": max_cond,
                     "singular_joints": list(chain.singular_joints), "diagnosis": searched},
        passed=bool(passed),
        timings={"implementation": t_ours, "pinocchio": t_ref, "diagnosis": t_diag},
        errors=errors,
    )


def precision_verdicts(results: dict, dtype, dof: int, condition: float) -> dict:
    """``results`` with the precision verdict of :mod:`phasescrew.reference.precision` on every compared one.

    Each passed or failed result records ``dtype`` and its band ``precision_tolerance``; a failed one with
    finite output and ``max_rel_error`` within the band gets ``agrees_at_precision`` (it stays failed).
    """
    dtype = str(np.dtype(dtype))
    out = dict(results)
    for k, r in results.items():
        if r.status not in (Status.PASSED, Status.FAILED):
            continue
        band = precision_band(dtype, k, dof, condition)
        within = r.status is Status.FAILED and r.non_finite_states == 0 and agrees_at_precision(r.max_rel_error, band)
        out[k] = dataclasses.replace(r, dtype=dtype, precision_tolerance=band, agrees_at_precision=within)
    return out


def _backend_setting(implementation) -> dict:
    """``{"backend": ...}`` when phasescrew's own engine was validated (which of its backends computed)."""
    from .. import engine
    return {"backend": engine.get_backend()} if implementation is engine else {}


def _model_description(chain: Chain) -> dict:
    """Which model was validated: ``base`` ("fixed" or "floating"), ``mimic`` (coupled joints) and, when
    they differ from ``dof``, ``nq``/``nv``; nothing new for a fixed-base chain of independent 1-DoF joints."""
    out: dict = {"base": "floating" if chain.floating_base else "fixed"}
    if chain.nq != chain.dof:
        out["nq"] = chain.nq
    coupled = [chain.joint_names[j] for j, m in enumerate(chain.mimic_master) if m >= 0]
    if coupled:
        out["mimic"] = coupled
    return out


def checked_settings(samples, seed, tolerance) -> tuple[int, int, float]:
    """``(samples, seed, tolerance)`` as numbers; :class:`InvalidInputError` unless ``samples >= 1`` and
    ``tolerance`` is finite and ``>= 0``."""
    samples, seed, tolerance = int(samples), int(seed), float(tolerance)
    if samples < 1:
        raise InvalidInputError(f"samples must be at least 1, got {samples}")
    if not (tolerance >= 0.0 and math.isfinite(tolerance)):
        raise InvalidInputError(f"tolerance must be a finite number >= 0, got {tolerance}")
    return samples, seed, tolerance


def _condition_note(chain: Chain, M_ref: np.ndarray, tolerance: float, notes: list[str]) -> float:
    """The largest ``cond(M_ref)`` over the states, with a note on what it bounds; appended to ``notes``."""
    eig = np.abs(np.linalg.eigvalsh(M_ref))          # M is symmetric: cond_2 = max|lambda| / min|lambda|
    lo, hi = eig.min(axis=-1), eig.max(axis=-1)
    cond = np.where(lo > 0, hi / np.where(lo > 0, lo, 1.0), np.inf)
    max_cond = float(np.max(cond))
    bound = max_cond * _EPS
    note = (f"largest condition number of Pinocchio's M over the states: {max_cond:.3g}; "
            f"{', '.join(HAMILTONIAN)} solve M v = p, so their errors are bounded by about "
            f"cond(M) eps = {bound:.1e} for any implementation, Pinocchio's included")
    if chain.singular_joints:
        note = f"largest condition number of Pinocchio's M over the states: {max_cond:.3g} (M is singular)"
    elif bound > tolerance:
        note += (f"; this exceeds the tolerance {tolerance:g}, so those quantities may fail here "
                 "from the conditioning of M alone")
    notes.append(note)
    return max_cond


def implementation_values(implementation, chain: Chain, names, inputs: dict) -> dict:
    """Each quantity of ``names`` computed by the implementation on the states ``inputs``.

    The value is an array of the registry's shape, or a :class:`QuantityResult`
    (``error`` or ``skipped``) saying why there is none: the implementation's
    failures are results, never crashes. Binding the implementation to the
    chain (its constructor or ``prepare``) happens here, once.
    """
    bound = bind(implementation, chain)
    return {k: quantity_value(bound, k, chain, inputs) for k in names}


def compare(name: str, ours, ref: np.ndarray, inputs: dict, mass_scale: float,
            tolerance: float) -> tuple[QuantityResult, np.ndarray | None]:
    """The result of one quantity: ``ours`` (an array, or a ready result) against Pinocchio's ``ref``.

    Returns the :class:`QuantityResult` and the per-state errors (``None``
    when nothing was compared). Output that is not finite fails, with the
    count of such states in the reason and in ``non_finite_states``.
    """
    if isinstance(ours, QuantityResult):
        return ours, None
    ours = np.asarray(ours, dtype=float)
    err, denom = relative_errors(ours, ref, natural_floor(name, mass_scale))
    with np.errstate(invalid="ignore"):          # percentiles of inf errors (NaN output) are nan
        s = summarize(err, tolerance)
    bad = ~np.isfinite(ours.reshape(ours.shape[0], -1)).all(axis=1)
    non_finite = int(np.count_nonzero(bad))
    w = int(np.flatnonzero(bad)[0]) if non_finite else s["worst_index"]
    passed = s["passed"] and non_finite == 0
    worst = WorstState(w, {a: inputs[a][w] for a in ("q", "v", "a", "tau", "p")}, ours[w], np.asarray(ref[w]))
    reason = None
    if non_finite:                       # which states, unless it is all of them
        which = f" ({_states(bad)})" if non_finite < ours.shape[0] else ""
        reason = f"non-finite in {non_finite} of {ours.shape[0]} states{which}"
    return QuantityResult(Status.PASSED if passed else Status.FAILED, reason=reason,
                          max_rel_error=s["max_rel_error"], median_rel_error=s["median_rel_error"],
                          p99_rel_error=s["p99_rel_error"], scale=denom, worst_state=worst,
                          non_finite_states=non_finite), err


def _states(bad: np.ndarray, shown: int = 5) -> str:
    """``states 3, 17 and 40`` / ``states 0, 1, 2, 3, 4 and 12 more``: which states (indices into the draws)."""
    idx = [int(i) for i in np.flatnonzero(bad)]
    words = ", ".join(map(str, idx[:shown]))
    if len(idx) > shown:
        return f"states {words} and {len(idx) - shown} more"
    return f"state {words}" if len(idx) == 1 else f"states {words.rsplit(', ', 1)[0]} and {idx[-1]}"
