"""One comparison run: an implementation against Pinocchio on random states of one chain, built in one place.

:func:`run_comparison` is the centre of the harness: :func:`~phasescrew.validate`,
:func:`~phasescrew.diagnose`, the conformance matrix's cells and
:func:`phasescrew.testing.assert_matches_pinocchio` all start from the
:class:`Comparison` it returns. The steps, each written once here:

1. **plan**: which quantities are compared and why the others are skipped
   (not requested; not provided; a singular mass matrix for the four that
   solve ``M v = p``; undefined for this robot -- the total momentum's
   centre of mass of a massless robot);
2. **states** ``seed`` -> ``samples`` states (:func:`phasescrew.reference.draw_states`,
   streamed chunk by chunk by :func:`.states.state_chunks`, the same numbers);
3. **reference**: Pinocchio's values (:meth:`~phasescrew.reference.PinocchioReference.evaluate`),
   with one retry without the four Hamiltonian quantities when Pinocchio's
   ``M`` is numerically singular at some state (``LinAlgError``);
4. **inputs**: ``q, v, a, tau`` and ``p = M_ref v``;
5. **implementation values**: bound to the chain once (:func:`.protocol.bind`)
   and called per chunk, in process or in a child process (:mod:`.isolate`);
6. **scaling and results**: the error measure
   (:data:`~phasescrew.reference.ERROR_MEASURE`, denominators over *all*
   states, floors from ``max|M_ref|``), one :class:`~phasescrew.report.result.QuantityResult`
   per registry quantity.

Memory is bounded for any ``samples``: the states, the reference and the
implementation's values exist one chunk at a time (:func:`chunk_states`
states, about :data:`CHUNK_BYTES` of arrays); what stays is 8 bytes per
state and compared quantity (the per-state errors, for the percentiles and
the plots), the worst state of each quantity and the first chunk
(``Comparison.inputs``, ``reference``, ``values``: what the diagnosis
works on). The results do not depend on the chunk size, bit for bit.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import ImplementationError, InvalidInputError
from ..model.record import Chain
from ..reference.pinocchio import PinocchioReference
from ..reference.precision import SOLVES_M
from ..reference.quantities import ALL_NAMES, BY_NAME, DERIVATIVE_NAMES, HAMILTONIAN, NAMES, NEEDS_MASS, STATE_ARRAYS
from . import derivative_checks, poses
from .frame_set import checked_frames
from .own_values import own_differences
from .protocol import bind, implementation_label, provided
from ..report.result import EXTRA_BASE, QuantityResult, Status, extra_base
from ..reference.solve_bounds import state_coefficients
from .memory import CHUNK_BYTES, check_memory, chunk_states, memory_available, memory_need
from .chunks import ChunkContext, Tally, fixed_block, keep_bounds, outcomes
from .states import state_chunks
from .values import quantity_value

__all__ = ["Comparison", "run_comparison", "compare_values", "checked_settings", "checked_frames", "plan", "chunk_states",
           "check_memory", "check_fits", "memory_available", "memory_need", "CHUNK_BYTES", "SINGULAR_REFERENCE", "EXTRA_BASE",
           "extra_base", "fixed_block", "engine_backends"]

#: Why the Hamiltonian quantities are skipped when Pinocchio's solve of ``M v = p`` fails.
SINGULAR_REFERENCE = "Pinocchio's mass matrix is numerically singular at some state"

_EPS = float(np.finfo(float).eps)

@dataclass(frozen=True)
class Comparison:
    """One implementation against Pinocchio on ``samples`` states of ``chain``.

    ``results``: every registry quantity -> :class:`~phasescrew.report.result.QuantityResult`
    (report order); ``errors``: compared quantity -> per-state errors
    ``(samples,)``; ``inputs`` (``q, v, a, tau, p``), ``reference``
    (Pinocchio's values, as :meth:`~phasescrew.reference.PinocchioReference.evaluate`
    returns them) and ``values`` (the implementation's arrays, or the result
    saying why there is none) on the first ``retained`` states (all of them
    unless the run needed several chunks); ``notes``: sentences for the
    report (singular M, conditioning, what the implementation printed);
    ``max_condition_number``: of Pinocchio's M over all states;
    ``timings``: seconds in the implementation and in Pinocchio.
    ``derivative_samples``: on how many states (the first ones of the draw) the derivative quantities
    were compared (``None`` when none is listed); ``derivatives``: their ``inputs``, ``reference`` and
    ``values`` on those states (what the derivatives' diagnosis works on). ``messages``: what the
    implementation printed (isolated runs) or logged at WARNING and above (in-process runs) while it
    computed: evidence for the diagnosis (:mod:`phasescrew.diagnosis.evidence`). ``solve_amplification``: per compared
    quantity that solves with ``M`` and is over the tolerance at some state, the largest ``c_s / scale`` over those
    states (``solve_bounds`` relative to the scale: the verdict's per-state bound over
    :func:`~phasescrew.reference.precision.solve_factor`).
    """

    chain: Chain
    implementation: str
    samples: int
    seed: int
    tolerance: float
    requested: tuple
    results: dict
    errors: dict = field(repr=False)
    inputs: dict = field(repr=False)
    reference: dict = field(repr=False)
    values: dict = field(repr=False)
    notes: tuple = ()
    max_condition_number: float = math.nan
    timings: dict = field(default_factory=dict)
    chunks: int = 1
    derivative_samples: int | None = None
    derivatives: dict = field(default_factory=dict, repr=False)
    messages: tuple = ()
    #: solve quantity over the tolerance somewhere -> ``max_s c_s / scale`` over those states: the largest per-state
    #: bound of the verdict (:mod:`phasescrew.compare.verdicts`) over ``solve_factor(chain, dtype)``
    solve_amplification: dict = field(default_factory=dict)
    #: solve quantity -> per state (``(samples,)``; derivatives ``(derivative_samples,)``) the coefficient ``c_s`` of
    #: its first-order error bound (:func:`~phasescrew.reference.solve_bounds.bound_coefficients`, the quantity's
    #: units), computed where the error exceeds the tolerance and 0 elsewhere
    solve_bounds: dict = field(default_factory=dict, repr=False)
    #: ``cond_2(M_ref)`` per state ``(samples,)``
    conditions: np.ndarray | None = field(default=None, repr=False)
    frames: tuple = ()              # the frames of the frame-level quantities (the chain's default ones unless asked)
    #: phasescrew's engine only: compared quantity -> the engine that computed it ("compiled" or "numpy",
    #: chosen once per run, :func:`engine_backends`)
    backends: dict = field(default_factory=dict)

    @property
    def retained(self) -> int:
        return int(self.inputs["q"].shape[0])

    @property
    def failing(self) -> tuple:
        """The quantities over the tolerance or with non-finite output (registry order)."""
        return tuple(k for k, r in self.results.items() if r.status is Status.FAILED)

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results.values() if r.status is not Status.SKIPPED)


def checked_settings(samples, seed, tolerance) -> tuple[int, int, float]:
    """``(samples, seed, tolerance)`` as numbers; :class:`InvalidInputError` unless ``samples >= 1`` and
    ``tolerance`` is finite and ``>= 0``."""
    samples, seed, tolerance = int(samples), int(seed), float(tolerance)
    if samples < 1:
        raise InvalidInputError(f"samples must be at least 1, got {samples}")
    if not (tolerance >= 0.0 and math.isfinite(tolerance)):
        raise InvalidInputError(f"tolerance must be a finite number >= 0, got {tolerance}")
    return samples, seed, tolerance


def plan(chain: Chain, implementation: Any, quantities: Sequence[str] | None = None) -> tuple[tuple, dict]:
    """``(requested, skipped)``: the quantities asked for, and ``name -> reason`` of each one not compared.

    With ``quantities=None`` the request is every value quantity and every derivative quantity the
    implementation provides.

    Raises :class:`InvalidInputError` for an unknown name and
    :class:`ImplementationError` when the implementation provides none of
    the requested quantities.
    """
    wanted = ALL_NAMES if quantities is None else tuple(quantities)
    unknown = [k for k in wanted if k not in ALL_NAMES]
    if unknown:
        raise InvalidInputError(f"unknown quantities {unknown}; known: {', '.join(ALL_NAMES)}")
    offered = set(provided(implementation))
    if not offered & set(wanted):
        raise ImplementationError(f"implementation {implementation_label(implementation)} provides none of "
                                  f"{', '.join(wanted)}")
    # The results list every value quantity, and the derivative ones that are offered or asked for by name.
    listed = NAMES + tuple(k for k in DERIVATIVE_NAMES if k in offered or quantities is not None and k in wanted)
    skipped: dict[str, str] = {}
    for k in listed:
        if k not in wanted:
            skipped[k] = "not requested"
        elif k not in offered:
            skipped[k] = f"the implementation has no {k}"
    if chain.singular_joints:
        for k in HAMILTONIAN + tuple(k for k in listed if BY_NAME[k].is_derivative and BY_NAME[k].needs_regular_mass):
            skipped.setdefault(k, "the mass matrix is singular (massless subtree of "
                                  f"{', '.join(chain.singular_joints)})")
    if not float(np.sum(chain.masses)) > 0.0:
        for k in (k for k in NEEDS_MASS if k in listed):
            skipped.setdefault(k, "undefined for a robot without mass: Pinocchio's centre of mass is 0/0 (NaN), so "
                                  f"its {k} has no value to compare with")
    return (listed if quantities is None else wanted), skipped




def _amplification(weight: float, scale) -> float:
    """A solve's first-order error coefficient relative to the quantity's scale (``inf`` when undefined)."""
    if scale is None or not math.isfinite(weight) or not scale > 0:
        return math.inf if weight > 0 else 1.0
    return weight / float(scale)


def _condition_note(chain: Chain, max_cond: float, tolerance: float) -> str:
    bound = max_cond * _EPS
    if chain.singular_joints:
        return f"largest condition number of Pinocchio's M over the states: {max_cond:.3g} (M is singular)"
    note = (f"largest condition number of Pinocchio's M over the states: {max_cond:.3g}; "
            f"{', '.join(HAMILTONIAN)} solve M v = p, so their errors are bounded by about "
            f"cond(M) eps = {bound:.1e} for any implementation, Pinocchio's included")
    if bound > tolerance:
        note += (f"; this exceeds the tolerance {tolerance:g}, so those quantities may fail here "
                 "from the conditioning of M alone")
    return note


def _engine_function(name: str) -> str:
    """The public engine function behind a registry quantity (its tuple function for ``dtau_dq`` and the like)."""
    source = BY_NAME[name].tuple_function
    return source[0] if source is not None else name


def engine_backends(chain: Chain, implementation: Any, todo, dtodo, samples: int, n_deriv: int | None) -> dict:
    """Quantity -> the engine that computes it in this run, when ``implementation`` is phasescrew's engine
    (else empty): chosen once per run (:func:`phasescrew.engine.backend.resolve`), so that every chunk of a
    quantity, in this process or in a ``jobs`` worker, is computed by the same engine, and the report can say
    which. Under ``"auto"`` the values and the derivatives are each weighed as a whole (the numpy seconds of
    all their quantities on ``samples``, resp. ``n_deriv``, states); the kernels the run pins are loaded here
    (those the cache lacks compiled side by side in worker processes, :func:`phasescrew.engine.backend.prepare`)."""
    from .. import engine
    if implementation is not engine:
        return {}
    out: dict[str, str] = {}
    for names, states in ((todo, samples), (dtodo, n_deriv or 0)):
        functions = {k: _engine_function(k) for k in names}
        work = sum(engine.backend.numpy_seconds(f, chain, states) for f in set(functions.values()))
        for k, f in functions.items():
            out[k] = engine.backend.resolve(f, chain, states, work_seconds=work)
    engine.backend.prepare(sorted({_engine_function(k) for k, b in out.items() if b == "compiled"}))
    return out


@contextlib.contextmanager
def _pinned(pins: dict, names):
    """Within the block phasescrew's engine computes ``names`` with the engine pinned for them (:func:`engine_backends`;
    one engine for all of them), else as it would."""
    which = {pins[k] for k in names if k in pins}
    if len(which) != 1:
        yield
        return
    from .. import engine
    with engine.use_backend(which.pop()):
        yield


def _given(values: dict, todo, samples: int, chain: Chain, frames: tuple) -> dict:
    """``values`` (quantity -> ``(samples, ...)`` arrays, e.g. computed elsewhere) checked against the registry."""
    out = {}
    for k, v in values.items():
        if k not in todo or BY_NAME[k].is_derivative:
            continue
        out[k] = np.asarray(v, dtype=float)
        expected = BY_NAME[k].result_shape(samples, chain.dof, len(frames))
        if out[k].shape != expected:
            raise InvalidInputError(f"values[{k!r}] has shape {out[k].shape}, expected {expected} "
                                    f"({samples} states of {chain.dof} joints)")
    return out


def _listed(wanted, skipped: dict, samples: int, derivative_samples: int | None):
    """``(listed, todo, dtodo, n_deriv)``: the results' quantities, the value and derivative quantities compared,
    and on how many states the derivatives are (``None`` when none is listed)."""
    listed = NAMES + tuple(k for k in DERIVATIVE_NAMES if k in wanted or k in skipped)
    n_deriv = None
    if len(listed) > len(NAMES):
        n_deriv = min(samples, derivative_checks.DERIVATIVE_SAMPLES if derivative_samples is None
                      else int(derivative_samples))
        if n_deriv < 1:
            raise InvalidInputError(f"derivative_samples must be at least 1, got {derivative_samples}")
        if derivative_samples is not None and int(derivative_samples) > samples:
            raise InvalidInputError(f"derivative_samples={derivative_samples} is more than samples={samples}: the "
                                    "derivatives are compared on the first derivative_samples of the states drawn")
    dtodo = [k for k in listed if BY_NAME[k].is_derivative and k not in skipped]
    todo = [k for k in NAMES if k not in skipped]
    return listed, todo, dtodo, n_deriv


def check_fits(chain: Chain, implementation: Any, *, samples: int, quantities: Sequence[str] | None = None,
               derivative_samples: int | None = None, frames: Sequence[str] | None = None) -> None:
    """The memory check of :func:`run_comparison` with these arguments, done alone (before any work: a command
    line refuses a robot that cannot fit before it validates the others): :class:`InvalidInputError`."""
    wanted, skipped = plan(chain, implementation, quantities)
    _, todo, dtodo, n_deriv = _listed(wanted, skipped, int(samples), derivative_samples)
    check_memory(int(samples), todo, chain, dtodo, n_deriv or 0, frames=len(checked_frames(chain, frames)))


def run_comparison(chain: Chain, implementation: Any = None, *, quantities: Sequence[str] | None = None,
                   samples: int = 1000, seed: int = 0,
                   tolerance: float = 1e-9, isolate: bool = False, timeout: float | None = None,
                   values: dict | None = None, label: str | None = None, chunk: int | None = None,
                   derivative_samples: int | None = None, frames: Sequence[str] | None = None,
                   jobs: int = 1) -> Comparison:
    """Compare ``implementation`` (the protocol of :mod:`.protocol`) with Pinocchio on ``samples`` states of ``chain``.

    ``quantities``: registry names to compare (default all the
    implementation provides). ``isolate``/``timeout``: run the
    implementation in child processes (:func:`.isolate.isolated_values`;
    ``timeout`` seconds for the whole run). ``values``: the implementation's
    arrays on these states, given instead of calling it (quantity ->
    ``(samples, ...)``; the run is then one chunk); ``label`` names it in
    the results. ``chunk``: states per chunk (default :func:`chunk_states`).
    ``derivative_samples``: the derivative quantities are compared on the first this many states
    (default :data:`~.derivative_checks.DERIVATIVE_SAMPLES` or ``samples`` if fewer; more than ``samples`` is an
    :class:`InvalidInputError`; the first chunk holds at least that many states) with the verdict
    :func:`.derivative_checks.verdict` chooses for the implementation's declared ``derivative_method``.
    ``frames``: of the frame-level quantities (:func:`checked_frames`). ``jobs``: evaluate the chunks in up to
    that many forked worker processes, reference and implementation alike (:mod:`.chunks`; the results are
    those of ``jobs=1``, bit for bit; a run of one chunk, given ``values`` and ``isolate`` runs use this
    process). Settings are taken as checked (:func:`checked_settings`).
    """
    if values is not None:
        source = type("GivenValues", (), {k: staticmethod(lambda *a: None) for k in values})
        wanted, skipped = plan(chain, source, quantities)
        label = label or "given values"
    else:
        wanted, skipped = plan(chain, implementation, quantities)
        label = label or implementation_label(implementation)
    notes: list[str] = []
    if chain.singular_joints:
        notes.append(f"the mass matrix is singular: the subtree of joint(s) {', '.join(chain.singular_joints)} "
                     "carries no mass, so p = M v does not determine v; " + ", ".join(HAMILTONIAN) + " are skipped")
    listed, todo, dtodo, n_deriv = _listed(wanted, skipped, samples, derivative_samples)
    frames = checked_frames(chain, frames)
    check_memory(samples, todo, chain, dtodo, n_deriv or 0, frames=len(frames))
    given = _given(values, todo, samples, chain, frames) if values is not None else None
    size = samples if given is not None else int(chunk or chunk_states(chain, todo, len(frames)))
    size = min(max(size, n_deriv or 0), samples)      # the derivatives are compared on the first chunk's states
    reference = PinocchioReference(chain)
    pins = engine_backends(chain, implementation, todo, dtodo, samples, n_deriv) if given is None else {}
    for group in ((todo, dtodo) if isolate else ()):     # one engine for each call of the child
        if len({pins[k] for k in group if k in pins}) > 1:
            pins.update(dict.fromkeys([k for k in group if k in pins], "numpy"))
    bound = None
    if given is None and not isolate:
        bound = bind(implementation, chain)
    tallies = {k: Tally(samples) for k in todo} | {k + poses.ROTATION: Tally(samples) for k in poses.among(todo)}
    early: dict[str, QuantityResult] = {}
    mass_scale, max_cond = 0.0, -math.inf
    conditions = np.empty(samples)
    coefficients = {k: np.zeros(samples) for k in todo if k in SOLVES_M}
    t_ref = t_ours = 0.0
    deadline = None if timeout is None else time.monotonic() + float(timeout)
    printed: list[str] = []       # what an isolated implementation printed (a note, and evidence)
    messages: list[str] = []      # what an in-process one logged (evidence only)
    first: tuple | None = None
    n_chunks = 0
    ends: dict[str, str] = {}       # a quantity returned for nv + 6 coordinates: where the base's 6 are
    shapes: dict[str, tuple] = {}
    ctx = ChunkContext(chain, reference, implementation, bound, given, isolate, timeout, deadline,
                       lambda names: _pinned(pins, names), tolerance, printed, frames)
    workers = 1 if (given is not None or isolate) else max(1, int(jobs))
    stream = lambda: state_chunks(chain, samples, seed, size)       # noqa: E731 - each worker's own pass
    for out in outcomes(ctx, stream, list(range(0, samples, size)), lambda: [k for k in todo if k not in early],
                        workers):
        n_chunks += 1
        if out.retried and not all(skipped.get(k) == SINGULAR_REFERENCE for k in HAMILTONIAN if k in todo):
            for k in HAMILTONIAN:
                if k in todo and k not in skipped:
                    skipped[k] = SINGULAR_REFERENCE
            notes.append(SINGULAR_REFERENCE + ": " + ", ".join(HAMILTONIAN) + " are skipped")
            todo[:] = [k for k in todo if k not in skipped]        # in place: live() reads it
        t_ref += out.t_ref
        t_ours += out.t_ours
        mass_scale = max(mass_scale, out.mass_max)
        conditions[out.start:out.start + out.n] = out.conditions
        max_cond = max(max_cond, float(np.max(out.conditions)))
        messages.extend(out.messages)
        for k, (end, parts, shape) in out.extra_base.items():
            if k in early:
                continue
            shapes[k] = shape
            end = ends.setdefault(k, end)
            tallies[k].merge(parts[end])
            if k in coefficients:
                keep_bounds(coefficients[k], tallies[k], out.bounds.get((k, end)), out.start, out.n, k, tolerance,
                            mass_scale)
        for k, part in out.tallies.items():
            if k.removesuffix(poses.ROTATION) in early:
                continue
            tallies[k].merge(part)
            if k in coefficients:             # the bound where the error may exceed the tolerance (final scale >= now)
                keep_bounds(coefficients[k], tallies[k], out.bounds.get(k), out.start, out.n, k, tolerance, mass_scale)
        for k, result in out.early.items():
            early.setdefault(k, result)
        if first is None:
            first = out.first
    results: dict[str, QuantityResult] = {}
    errors: dict[str, np.ndarray] = {}
    derivatives: dict = {}
    if dtodo:
        assert first is not None
        assert n_deriv is not None
        n_deriv = min(n_deriv, int(first[0]["q"].shape[0]))
        t0 = time.perf_counter()
        derivatives = _derivatives(chain, implementation, dtodo, first[0], n_deriv, reference, given, bound,
                                   isolate, deadline, printed, skipped, notes, pins)
        t_ours += derivatives.pop("seconds")
        t_ref += time.perf_counter() - t0
    for k in listed:
        if k in skipped:
            results[k] = QuantityResult(Status.SKIPPED, reason=skipped[k])
        elif k in early:
            results[k] = early[k]
        elif k in tallies:
            results[k], errors[k] = poses.finish(tallies, k, mass_scale, tolerance, samples)
        elif k in dtodo:
            assert n_deriv is not None
            results[k], err = _derivative_result(k, implementation, derivatives, mass_scale, tolerance, n_deriv)
            if err is not None:
                errors[k] = err
                used = results[k].tolerance if results[k].tolerance is not None else tolerance
                over = np.flatnonzero(np.isfinite(err) & (err > used))
                if k in SOLVES_M and over.size and first is not None:
                    coefficients[k] = np.zeros(n_deriv)
                    ref0 = first[1]
                    dref = dict(derivatives["reference"], mass_matrix=ref0["mass_matrix"][:n_deriv],
                                **({"v_p": ref0["v_p"][:n_deriv]} if "v_p" in ref0 else {}))
                    coefficients[k][over] = state_coefficients(chain, reference, k, derivatives["inputs"], dref, over)
    if dtodo and given is None:             # a failing derivative against the differences of its own values
        t1 = time.perf_counter()
        compared = {k for k in todo if k in results and results[k].status in (Status.PASSED, Status.FAILED)}
        derivatives["own"] = own_differences(chain, implementation, bound, derivatives, results, compared,
                                             isolate=isolate, deadline=deadline, printed=printed)
        t_ours += time.perf_counter() - t1
    if ends:
        _extra_base_results(chain, results, ends, shapes, tallies, notes)
    if printed:
        notes.append(f"the implementation printed {len(printed)} line(s) on stdout/stderr; the first: "
                     + " | ".join(printed[:5]))
    notes.insert(len(notes) - (1 if printed else 0), _condition_note(chain, max_cond, tolerance))
    assert first is not None
    inputs, ref, ours = first
    return Comparison(chain, label, samples, seed, tolerance, tuple(wanted), results, errors, inputs, ref,
                      {k: v for k, v in ours.items() if k in results}, tuple(notes), max_cond,
                      {"implementation": t_ours, "pinocchio": t_ref}, n_chunks, n_deriv, derivatives, tuple(printed + messages),
                      {k: _amplification(float(np.max(c)), results[k].scale) for k, c in coefficients.items()
                       if k in errors and np.any(c > 0)},
                      {k: c for k, c in coefficients.items() if k in errors}, conditions, frames,
                      {k: b for k, b in pins.items() if k in results and results[k].status is not Status.SKIPPED})


def _extra_base_results(chain: Chain, results: dict, ends: dict, shapes: dict, tallies: dict, notes: list) -> None:
    """The quantities returned for ``nv + 6`` coordinates: failed (the model differs from the URDF), their
    fixed-base block compared -- when every output with a joint axis has that shape; else a shape error each."""
    with_axes = [k for k in tallies if k in results and "dof" in BY_NAME[k].shape
                 and results[k].status in (Status.PASSED, Status.FAILED)]
    every = all(k in ends for k in with_axes)
    for k, end in ends.items():
        expected = BY_NAME[k].result_shape(1, chain.dof)[1:]
        if not every:
            results[k] = QuantityResult(Status.ERROR, reason=f"returned shape {shapes[k]}, expected {expected} "
                                        "(other quantities have the robot's shape)")
            continue
        r = results[k]
        results[k] = replace(r, status=Status.FAILED, reason=(
            f"{EXTRA_BASE} ({end} in its order): returned shape {shapes[k]} for {chain.dof} velocity coordinates; "
            f"its fixed-base block (the 6 base rows/columns dropped) compared, largest relative error "
            f"{r.max_rel_error:.1e}" + (f"; {r.reason}" if r.reason else "")))
    if every:
        notes.append(f"{EXTRA_BASE} to the robot's {chain.dof} ({', '.join(ends)}): their fixed-base blocks "
                     "are compared and fail as a model that differs from the URDF")


def _derivatives(chain: Chain, implementation: Any, names: list, first_inputs: dict, n: int, reference,
                 given, bound, isolate: bool, deadline, printed: list, skipped: dict, notes: list,
                 pins: dict) -> dict:
    """The derivative quantities ``names`` on the first ``n`` states: ``{"inputs", "reference", "values",
    "seconds"}`` (the implementation's seconds). Those that solve with ``M`` are skipped, with a note, where
    Pinocchio's ``M`` is numerically singular at one of these states."""
    inputs = {a: first_inputs[a][:n] for a in STATE_ARRAYS} | {"frames": first_inputs["frames"]}
    try:
        ref = reference.evaluate(inputs["q"], inputs["v"], inputs["a"], inputs["tau"], p=inputs["p"], quantities=names)
    except np.linalg.LinAlgError:
        solving = [k for k in names if BY_NAME[k].needs_regular_mass]
        for k in solving:
            skipped[k] = SINGULAR_REFERENCE
        notes.append(SINGULAR_REFERENCE + ": " + ", ".join(solving) + " are skipped")
        names = [k for k in names if k not in solving]
        ref = reference.evaluate(inputs["q"], inputs["v"], inputs["a"], inputs["tau"], p=inputs["p"], quantities=names)
    t1 = time.perf_counter()
    if given is not None:
        ours = {k: np.asarray(given[k], dtype=float)[:n] for k in names if k in given}
    elif isolate:
        from .isolate import isolated_values
        left = None if deadline is None else max(1e-3, deadline - time.monotonic())
        with _pinned(pins, names):
            ours = isolated_values(implementation, chain, names, inputs, timeout=left, printed=printed, limit=left)
    else:
        how = derivative_checks.coordinates(implementation)
        ours = {}
        for k in names:
            with _pinned(pins, (k,)):
                ours[k] = quantity_value(bound, k, chain, inputs, coordinates=how)
    return {"inputs": inputs, "reference": {k: ref[k] for k in names}, "values": ours,
            "seconds": time.perf_counter() - t1}


def _derivative_result(name: str, implementation: Any, derivatives: dict, mass_scale: float, tolerance: float,
                       n: int) -> tuple[QuantityResult, np.ndarray | None]:
    """One derivative quantity's result on its ``n`` states, with the verdict of
    :func:`.derivative_checks.verdict` (``method``, ``verdict_basis``, the ``tolerance`` used)."""
    ours = derivatives["values"].get(name)
    if ours is None:
        return QuantityResult(Status.SKIPPED, reason=f"the implementation has no {name}"), None
    if isinstance(ours, QuantityResult):
        return ours, None
    method, used, basis = derivative_checks.verdict(implementation, name, tolerance)
    result, err = compare_values(name, ours, derivatives["reference"][name], derivatives["inputs"], mass_scale, used)
    return replace(result, method=method, verdict_basis=basis, tolerance=used, states=n), err


def compare_values(name: str, ours, ref, inputs: dict, mass_scale: float,
                   tolerance: float) -> tuple[QuantityResult, np.ndarray]:
    """One quantity's result on one batch of states, with the error measure of every comparison run.

    For reference values that do not come from a run (frozen ones, :mod:`phasescrew.corpus`): ``ours`` and
    ``ref`` are ``(B, ...)`` arrays on the states ``inputs`` (``q, v, a, tau, p``), ``mass_scale`` is
    ``max|M_ref|`` (the floors of the denominators). Returns the result and the per-state errors ``(B,)``.
    """
    ours = np.asarray(ours, dtype=float)
    n = int(ours.shape[0])
    tally = Tally(n)
    tally.add(0, ours, ref, inputs)
    return tally.finish(name, mass_scale, tolerance, n)
