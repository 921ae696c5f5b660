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
   ``M`` is numerically singular at some state (``LinAlgError``, :func:`.sources.reference_values`);
4. **inputs**: ``q, v, a, tau`` and ``p = M_ref v``;
5. **implementation values**: from one :class:`~.sources.ValueSource` (given values, bound to the chain
   once in process, :func:`.protocol.bind`, or in child processes, :mod:`.isolate`), per chunk; phasescrew's
   engine pinned per quantity for the whole run (:func:`engine_backends`);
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

The chunks are evaluated by :mod:`.chunks` (one :class:`~.chunks.ChunkOutcome` each, in this process or in
``settings.jobs`` forked workers) and merged in chunk order: the results are those of one process, bit for bit.
The chunks begin where :func:`.states.balanced_starts` says, whatever ``jobs``: an even number of chunks of the
size asked for, then the rest in four about equal ones, so that two workers finish together.
Memory is checked before any work (:mod:`.memory`). The run's settings are one :class:`~.settings.RunSettings`;
its steps are the methods of one :class:`_Run` (plan, chunks, derivatives, results, own differences), each short
enough to read.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..contract.implementation import Declared
from ..contract.quantities import ALL_NAMES, BY_NAME, DERIVATIVE_NAMES, HAMILTONIAN, NAMES, NEEDS_MASS, STATE_ARRAYS
from ..diagnosis.computed import DerivativeRun, StateArrays
from ..errors import ImplementationError, InvalidInputError
from ..model.record import Chain
from ..reference.pinocchio import PinocchioReference
from ..reference.precision import SOLVES_M
from ..reference.solve_bounds import state_coefficients
from ..report.result import EXTRA_BASE, QuantityResult, Status, extra_base, not_offered
from . import derivative_checks, poses
from .chunks import ChunkContext, ChunkOutcome, fixed_block, keep_bounds, outcomes
from .frame_set import checked_frames
from .memory import CHUNK_BYTES, check_memory, chunk_states, memory_available, memory_need
from .own_values import own_differences
from .protocol import implementation_label, provided
from .settings import FIELDS, RunSettings
from .sources import SINGULAR_REFERENCE, GivenValues, InProcess, reference_values, value_source
from .states import balanced_starts, state_chunks
from .tally import Tally, compare_values

__all__ = ["Comparison", "Timings", "run_comparison", "compare_values", "checked_settings", "checked_frames", "plan",
           "chunk_states", "check_memory", "check_fits", "memory_available", "memory_need", "CHUNK_BYTES",
           "SINGULAR_REFERENCE", "EXTRA_BASE", "extra_base", "fixed_block", "engine_backends"]

_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class Timings:
    """Seconds a run spent in the implementation and in Pinocchio (the report's ``timings_s``, with the diagnosis)."""

    implementation: float = 0.0
    pinocchio: float = 0.0

    def to_dict(self) -> dict[str, float]:
        return {"implementation": self.implementation, "pinocchio": self.pinocchio}


@dataclass(frozen=True)
class Comparison:
    """One implementation against Pinocchio on ``samples`` states of ``chain``.

    ``results``: every registry quantity -> :class:`~phasescrew.report.result.QuantityResult`
    (report order); ``errors``: compared quantity -> per-state errors
    ``(samples,)``; ``inputs`` (``q, v, a, tau, p`` and the ``frames``, :data:`~phasescrew.diagnosis.computed.StateArrays`),
    ``reference`` (Pinocchio's values, as :meth:`~phasescrew.reference.PinocchioReference.evaluate`
    returns them) and ``values`` (the implementation's arrays, or the result
    saying why there is none) on the first ``retained`` states (all of them
    unless the run needed several chunks); ``notes``: sentences for the
    report (singular M, conditioning, what the implementation printed);
    ``max_condition_number``: of Pinocchio's M over all states;
    ``timings``: seconds in the implementation and in Pinocchio (:class:`Timings`).
    ``derivative_samples``: on how many states (the first ones of the draw) the derivative quantities
    were compared (``None`` when none is listed); ``derivatives``: their inputs, reference and values on those
    states and the differences of the implementation's own values (:class:`~phasescrew.diagnosis.computed.DerivativeRun`,
    what the derivatives' diagnosis works on; ``None`` when none is compared). ``messages``: what the
    implementation printed (isolated runs) or logged at WARNING and above (in-process runs) while it
    computed: evidence for the diagnosis (:mod:`phasescrew.diagnosis.evidence`). ``solve_amplification``: per compared
    quantity that solves with ``M`` and is over the tolerance at some state, the largest ``c_s / scale`` over those
    states (``solve_bounds`` relative to the scale: the verdict's per-state bound over
    :func:`~phasescrew.reference.precision.solve_factor`). ``backends``: phasescrew's engine only, compared
    quantity -> the engine that computed it (``"compiled"`` or ``"numpy"``, chosen once per run,
    :func:`engine_backends`). ``settings``: the run's :class:`~.settings.RunSettings`; ``declared``: what the implementation declares
    (:class:`~phasescrew.contract.Declared`, read once for the run).
    """

    chain: Chain
    implementation: str
    samples: int
    seed: int
    tolerance: float
    requested: tuple[str, ...]
    results: dict[str, QuantityResult]
    errors: dict[str, np.ndarray] = field(repr=False)
    inputs: StateArrays = field(repr=False)
    reference: dict[str, np.ndarray] = field(repr=False)
    values: dict[str, Any] = field(repr=False)
    notes: tuple[str, ...] = ()
    max_condition_number: float = math.nan
    timings: Timings = field(default_factory=Timings)
    chunks: int = 1
    derivative_samples: int | None = None
    derivatives: DerivativeRun | None = field(default=None, repr=False)
    messages: tuple[str, ...] = ()
    #: solve quantity over the tolerance somewhere -> ``max_s c_s / scale`` over those states: the largest per-state
    #: bound of the verdict (:mod:`phasescrew.compare.verdicts`) over ``solve_factor(chain, dtype)``
    solve_amplification: dict[str, float] = field(default_factory=dict)
    #: solve quantity -> per state (``(samples,)``; derivatives ``(derivative_samples,)``) the coefficient ``c_s`` of
    #: its first-order error bound (:func:`~phasescrew.reference.solve_bounds.bound_coefficients`, the quantity's
    #: units), computed where the error exceeds the tolerance and 0 elsewhere
    solve_bounds: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    #: ``cond_2(M_ref)`` per state ``(samples,)``
    conditions: np.ndarray | None = field(default=None, repr=False)
    frames: tuple[str, ...] = ()        # the frames of the frame-level quantities (the chain's default ones unless asked)
    settings: RunSettings = field(default_factory=RunSettings, repr=False)
    declared: Declared = field(default_factory=Declared, repr=False)
    #: phasescrew's engine only: compared quantity -> the engine that computed it ("compiled" or "numpy")
    backends: dict[str, str] = field(default_factory=dict)

    @property
    def retained(self) -> int:
        return int(self.inputs["q"].shape[0])

    @property
    def failing(self) -> tuple[str, ...]:
        """The quantities over the tolerance or with non-finite output (registry order)."""
        return tuple(k for k, r in self.results.items() if r.status is Status.FAILED)

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results.values() if r.status is not Status.SKIPPED)


def checked_settings(samples, seed, tolerance) -> tuple[int, int, float]:
    """``(samples, seed, tolerance)`` checked as :class:`~.settings.RunSettings` checks them."""
    s = RunSettings(samples=samples, seed=seed, tolerance=tolerance)
    return s.samples, s.seed, s.tolerance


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
            skipped[k] = not_offered(k)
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


def _engine_function(engine: Any, name: str) -> str:
    """The public engine function that computes a registry quantity (its bundle for ``dtau_dq`` and the like,
    :data:`phasescrew.engine.DERIVATIVE_BUNDLES`)."""
    bundle = engine.DERIVATIVE_BUNDLES.get(name)
    return bundle[0] if bundle is not None else name


def engine_backends(chain: Chain, implementation: Any, todo: Sequence[str], dtodo: Sequence[str], samples: int,
                    n_deriv: int | None) -> dict[str, str]:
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
        functions = {k: _engine_function(engine, k) for k in names}
        work = sum(engine.backend.numpy_seconds(f, chain, states) for f in set(functions.values()))
        for k, f in functions.items():
            out[k] = engine.backend.resolve(f, chain, states, work_seconds=work)
    engine.backend.prepare(sorted({_engine_function(engine, k) for k, b in out.items() if b == "compiled"}))
    return out


@contextlib.contextmanager
def _pinned(pins: dict[str, str], names: Sequence[str]) -> Iterator[None]:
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


def _listed(wanted: Sequence[str], skipped: dict[str, str], samples: int, derivative_samples: int | None
            ) -> tuple[tuple[str, ...], list[str], list[str], int | None]:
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


@contextlib.contextmanager
def _backend(settings: RunSettings, implementation: Any) -> Iterator[None]:
    """``settings.backend`` for the run when phasescrew's own engine is compared (else nothing changes)."""
    from .. import engine
    if settings.backend is None or implementation is not engine:
        yield
        return
    with engine.use_backend(settings.backend):
        yield


def run_comparison(chain: Chain, implementation: Any = None, *, settings: RunSettings | None = None,
                   values: dict | None = None, label: str | None = None, chunk: int | None = None,
                   meanwhile: Callable[[], object] | None = None, **keywords: Any) -> Comparison:
    """Compare ``implementation`` (the protocol of :mod:`.protocol`; ``None``: phasescrew's engine) with Pinocchio
    on ``settings.samples`` states of ``chain``.

    ``settings``: a :class:`~.settings.RunSettings` (its keywords, ``samples=``, ``quantities=``, ``isolate=``,
    ``timeout=``, ``derivative_samples=``, ``frames=``, ..., build or amend one). ``values``: the
    implementation's arrays on these states, given instead of calling it (quantity -> ``(samples, ...)``; the
    run is then one chunk); ``label`` names it in the results. ``chunk``: states per chunk (default
    :func:`chunk_states`; the last four share the rest, :func:`.states.balanced_starts`). The derivative
    quantities are compared on the first ``derivative_samples`` states (default :data:`~.derivative_checks.DERIVATIVE_SAMPLES`; at most ``samples`` and the first chunk's states)
    with the verdict :func:`.derivative_checks.verdict` chooses for the implementation's declared
    ``derivative_method``; more than ``samples`` is an :class:`InvalidInputError`, and the first chunk holds at
    least that many states. ``frames``: of the frame-level quantities (:func:`checked_frames`). ``jobs``: the
    chunks in up to that many forked worker processes, reference and implementation alike (:mod:`.chunks`; the
    results are those of ``jobs=1``, bit for bit; a run of one chunk, given ``values`` and ``isolate`` runs use
    this process). ``backend``: phasescrew's engine is pinned per quantity for the whole run
    (:func:`engine_backends`; ``Comparison.backends`` says which). The chain is compared as it is
    (``settings.armature`` is applied where a robot is loaded, :func:`~.validate.validate`). ``meanwhile``:
    work the results do not depend on, done by this process in a thread while ``jobs`` workers evaluate the
    chunks (:func:`.chunks.outcomes`; not called when the run stays in one process).
    """
    unknown = set(keywords) - FIELDS
    if unknown:
        raise InvalidInputError(f"run_comparison: unknown setting(s) {', '.join(sorted(unknown))} (the chain is "
                                "already loaded; the settings are RunSettings' fields)")
    settings = RunSettings.of(settings, **keywords)
    if implementation is None and values is None:
        from .. import engine as implementation
    with _backend(settings, implementation):
        return _Run(chain, implementation, settings, values, label, chunk, meanwhile).comparison()


class _Run:
    """The state of one :func:`run_comparison`, its steps as methods (the module docstring's order)."""

    def __init__(self, chain: Chain, implementation: Any, settings: RunSettings, values: dict | None,
                 label: str | None, chunk: int | None, meanwhile: Callable[[], object] | None = None) -> None:
        self.chain, self.implementation, self.settings = chain, implementation, settings
        self.samples, self.tolerance = settings.samples, settings.tolerance
        self._plan(values, label)
        self.frames = checked_frames(chain, settings.frames)
        check_memory(self.samples, self.todo, chain, self.dtodo, self.n_deriv or 0, frames=len(self.frames))
        given = _given(values, self.todo, self.samples, chain, self.frames) if values is not None else None
        size = self.samples if given is not None else int(chunk or chunk_states(chain, self.todo, len(self.frames)))
        self.size = min(max(size, self.n_deriv or 0), self.samples)   # the derivatives are on the first chunk's states
        self.reference = PinocchioReference(chain)
        self.pins = self._pins() if given is None else {}
        self.source = GivenValues(given) if given is not None else value_source(
            implementation, chain, isolate=settings.isolate, timeout=settings.timeout,
            pin=lambda names: _pinned(self.pins, names))
        self.declared = self.source.bound.declared if isinstance(self.source, InProcess) else (
            Declared.of(implementation) if implementation is not None else Declared())
        self.tallies = {k: Tally(self.samples) for k in self.todo} | {
            k + poses.ROTATION: Tally(self.samples) for k in poses.among(self.todo)}
        self.early: dict[str, QuantityResult] = {}
        self.mass_scale, self.max_cond = 0.0, -math.inf
        self.conditions = np.empty(self.samples)
        self.coefficients = {k: np.zeros(self.samples) for k in self.todo if k in SOLVES_M}
        self.t_ref = self.t_ours = 0.0
        self.first: tuple | None = None
        self.n_chunks = 0
        self.messages: list[str] = []        # what an in-process implementation logged on the chunks (evidence)
        self.ends: dict[str, str] = {}       # a quantity returned for nv + 6 coordinates: where the base's 6 are
        self.shapes: dict[str, tuple] = {}
        self.meanwhile = meanwhile           # this process's own work while the workers run (:func:`.chunks.outcomes`)

    def _plan(self, values: dict | None, label: str | None) -> None:
        """Step 1: what is compared, what is skipped and why; the derivatives' states."""
        chain, quantities = self.chain, self.settings.quantities
        if values is not None:
            offered = type("GivenValues", (), {k: staticmethod(lambda *a: None) for k in values})
            self.wanted, self.skipped = plan(chain, offered, quantities)
            self.label = label or "given values"
        else:
            self.wanted, self.skipped = plan(chain, self.implementation, quantities)
            self.label = label or implementation_label(self.implementation)
        self.notes: list[str] = []
        if chain.singular_joints:
            self.notes.append(f"the mass matrix is singular: the subtree of joint(s) {', '.join(chain.singular_joints)} "
                              "carries no mass, so p = M v does not determine v; " + ", ".join(HAMILTONIAN)
                              + " are skipped")
        self.listed, self.todo, self.dtodo, self.n_deriv = _listed(self.wanted, self.skipped, self.samples,
                                                                   self.settings.derivative_samples)

    def _pins(self) -> dict[str, str]:
        """Quantity -> the engine of phasescrew's that computes it (:func:`engine_backends`); isolated: one engine
        for each call of the child (the values' quantities, the derivatives'), numpy where they would differ."""
        pins = engine_backends(self.chain, self.implementation, self.todo, self.dtodo, self.samples, self.n_deriv)
        for group in ((self.todo, self.dtodo) if self.settings.isolate else ()):
            if len({pins[k] for k in group if k in pins}) > 1:
                pins.update(dict.fromkeys([k for k in group if k in pins], "numpy"))
        return pins

    def comparison(self) -> Comparison:
        """Steps 2-6, then the :class:`Comparison`."""
        self._chunks()
        derivatives = self._derivatives() if self.dtodo else None
        results, errors = self._results(derivatives)
        if derivatives is not None and not isinstance(self.source, GivenValues):
            derivatives = self._own(derivatives, results)
        return self._finish(results, errors, derivatives)

    def _chunks(self) -> None:
        """Steps 2-6 on every chunk of states (:func:`.chunks.outcomes`: here, or in ``settings.jobs`` forked
        workers for an in-process run of several chunks), each outcome merged in chunk order."""
        chain, samples, seed, size = self.chain, self.samples, self.settings.seed, self.size
        ctx = ChunkContext(chain, self.reference, self.source, self.tolerance, self.frames)
        workers = self.settings.jobs if isinstance(self.source, InProcess) else 1
        starts = balanced_starts(samples, size)
        stream = lambda: state_chunks(chain, samples, seed, size, starts)   # noqa: E731 - each worker's own pass
        for out in outcomes(ctx, stream, starts,
                            lambda: [k for k in self.todo if k not in self.early], workers, self.meanwhile):
            self._merge(out)

    def _merge(self, out: ChunkOutcome) -> None:
        """One chunk's outcome into the run: the reference's retry, the scales and conditions, the tallies and the
        solve bounds kept where the run's scale puts them (:func:`.chunks.keep_bounds`)."""
        self.n_chunks += 1
        if out.skipped and not all(self.skipped.get(k) == SINGULAR_REFERENCE for k in HAMILTONIAN if k in self.todo):
            for k in HAMILTONIAN:
                if k in self.todo and k not in self.skipped:
                    self.skipped[k] = SINGULAR_REFERENCE
            self.notes.extend(out.notes)
            self.todo[:] = [k for k in self.todo if k not in self.skipped]     # in place: live() reads it
        self.t_ref += out.t_ref
        self.t_ours += out.t_ours
        self.mass_scale = max(self.mass_scale, out.mass_max)
        self.conditions[out.start:out.start + out.n] = out.conditions
        self.max_cond = max(self.max_cond, float(np.max(out.conditions)))
        self.messages.extend(out.messages)
        for k, (end, parts, shape) in out.extra_base.items():
            if k in self.early:
                continue
            self.shapes[k] = shape
            end = self.ends.setdefault(k, end)
            self.tallies[k].merge(parts[end])
            self._keep(k, out, out.bounds.get((k, end)))
        for k, part in out.tallies.items():
            if k.removesuffix(poses.ROTATION) in self.early:
                continue
            self.tallies[k].merge(part)
            self._keep(k, out, out.bounds.get(k))
        for k, result in out.early.items():
            self.early.setdefault(k, result)
        if self.first is None:
            self.first = out.first

    def _keep(self, k: str, out: ChunkOutcome, found: tuple | None) -> None:
        """The solve bound where the error may exceed the tolerance (the final scale is at least the one now)."""
        if k in self.coefficients:
            keep_bounds(self.coefficients[k], self.tallies[k], found, out.start, out.n, k, self.tolerance,
                        self.mass_scale)

    def _derivatives(self) -> DerivativeRun:
        """The derivative quantities on the first ``n_deriv`` states; those that solve with ``M`` are skipped, with a
        note, where Pinocchio's ``M`` is numerically singular at one of these states."""
        assert self.first is not None
        assert self.n_deriv is not None
        first = self.first[0]
        self.n_deriv = n = min(self.n_deriv, int(first["q"].shape[0]))
        t0 = time.perf_counter()
        inputs: StateArrays = {a: first[a][:n] for a in STATE_ARRAYS} | {"frames": first["frames"]}
        ref, names = reference_values(
            lambda names: self.reference.evaluate(inputs["q"], inputs["v"], inputs["a"], inputs["tau"], p=inputs["p"],
                                                  quantities=names),
            self.dtodo, [k for k in self.dtodo if BY_NAME[k].needs_regular_mass], skipped=self.skipped,
            notes=self.notes)
        t1 = time.perf_counter()
        ours = self.source.values(names, inputs)
        seconds = time.perf_counter() - t1
        self.t_ours += seconds
        self.t_ref += time.perf_counter() - t0
        return DerivativeRun(inputs, {k: ref[k] for k in names}, ours)

    def _results(self, derivatives: DerivativeRun | None) -> tuple[dict[str, QuantityResult], dict[str, np.ndarray]]:
        """Step 6: one result per listed quantity; a solve derivative's bound where it exceeds its tolerance."""
        results: dict[str, QuantityResult] = {}
        errors: dict[str, np.ndarray] = {}
        for k in self.listed:
            if k in self.skipped:
                results[k] = QuantityResult(Status.SKIPPED, reason=self.skipped[k])
            elif k in self.early:
                results[k] = self.early[k]
            elif k in self.tallies:
                results[k], errors[k] = poses.finish(self.tallies, k, self.mass_scale, self.tolerance, self.samples)
            elif k in self.dtodo:
                assert derivatives is not None
                results[k], err = self._derivative_result(k, derivatives)
                if err is not None:
                    errors[k] = err
                    self._derivative_bound(k, results[k], err, derivatives)
        return results, errors

    def _derivative_result(self, name: str, derivatives: DerivativeRun) -> tuple[QuantityResult, np.ndarray | None]:
        """One derivative quantity's result on its states, with the verdict of :func:`.derivative_checks.verdict`
        (``method``, ``verdict_basis``, the ``tolerance`` used)."""
        assert self.n_deriv is not None
        ours = derivatives.values.get(name)
        if ours is None:
            return QuantityResult(Status.SKIPPED, reason=not_offered(name)), None
        if isinstance(ours, QuantityResult):
            return ours, None
        method, used, basis = derivative_checks.verdict(self.declared, name, self.tolerance)
        result, err = compare_values(name, ours, derivatives.reference[name], derivatives.inputs, self.mass_scale, used)
        return replace(result, method=method, verdict_basis=basis, tolerance=used, states=self.n_deriv), err

    def _derivative_bound(self, k: str, result: QuantityResult, err: np.ndarray, derivatives: DerivativeRun) -> None:
        used = result.tolerance if result.tolerance is not None else self.tolerance
        over = np.flatnonzero(np.isfinite(err) & (err > used))
        if k in SOLVES_M and over.size and self.first is not None:
            assert self.n_deriv is not None
            self.coefficients[k] = np.zeros(self.n_deriv)
            ref0 = self.first[1]
            dref = dict(derivatives.reference, mass_matrix=ref0["mass_matrix"][:self.n_deriv],
                        **({"v_p": ref0["v_p"][:self.n_deriv]} if "v_p" in ref0 else {}))
            self.coefficients[k][over] = state_coefficients(self.chain, self.reference, k, derivatives.inputs, dref,
                                                            over)

    def _own(self, derivatives: DerivativeRun, results: dict[str, QuantityResult]) -> DerivativeRun:
        """A failing derivative against the differences of the implementation's own values (:mod:`.own_values`)."""
        t1 = time.perf_counter()
        compared = {k for k in self.todo if k in results and results[k].status in (Status.PASSED, Status.FAILED)}
        own = own_differences(self.chain, self.source, derivatives, results, compared)
        self.t_ours += time.perf_counter() - t1
        return replace(derivatives, own=own)

    def _finish(self, results: dict[str, QuantityResult], errors: dict[str, np.ndarray],
                derivatives: DerivativeRun | None) -> Comparison:
        chain, notes, printed = self.chain, self.notes, self.source.printed
        if self.ends:
            _extra_base_results(chain, results, self.ends, self.shapes, self.tallies, notes)
        if printed:
            notes.append(f"the implementation printed {len(printed)} line(s) on stdout/stderr; the first: "
                         + " | ".join(printed[:5]))
        notes.insert(len(notes) - (1 if printed else 0), _condition_note(chain, self.max_cond, self.tolerance))
        assert self.first is not None
        inputs, ref, ours = self.first
        s = self.settings
        return Comparison(
            chain, self.label, s.samples, s.seed, s.tolerance, tuple(self.wanted), results, errors, inputs, ref,
            {k: v for k, v in ours.items() if k in results}, tuple(notes), self.max_cond,
            Timings(self.t_ours, self.t_ref), self.n_chunks, self.n_deriv, derivatives,
            tuple(printed + self.messages + self.source.messages),
            {k: _amplification(float(np.max(c)), results[k].scale) for k, c in self.coefficients.items()
             if k in errors and np.any(c > 0)},
            {k: c for k, c in self.coefficients.items() if k in errors}, self.conditions, self.frames, s, self.declared,
            {k: b for k, b in self.pins.items() if k in results and results[k].status is not Status.SKIPPED})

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


