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
   once in process, :func:`.protocol.bind`, or in child processes, :mod:`.isolate`), per chunk;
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

The run's settings are one :class:`~.settings.RunSettings`; its steps are the methods of one :class:`_Run`
(plan, chunks, derivatives, results, own differences), each short enough to read.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..contract.implementation import Declared
from ..contract.quantities import ALL_NAMES, BY_NAME, DERIVATIVE_NAMES, HAMILTONIAN, NAMES, NEEDS_MASS, STATE_ARRAYS
from ..diagnosis.computed import DerivativeRun, StateArrays
from ..errors import ImplementationError, InvalidInputError
from ..model.record import Chain
from ..reference.metrics import natural_floor
from ..reference.pinocchio import PinocchioReference
from ..reference.precision import SOLVES_M, solve_weight
from ..report.result import EXTRA_BASE, QuantityResult, Status, extra_base
from . import derivative_checks, poses
from .bounds import solve_bound
from .frame_set import checked_frames
from .own_values import own_differences
from .protocol import implementation_label, provided
from .settings import FIELDS, RunSettings
from .sources import SINGULAR_REFERENCE, GivenValues, InProcess, reference_values, value_source
from .states import state_chunks
from .tally import Tally, compare_values
from .values import ExtraBase

__all__ = ["Comparison", "Timings", "run_comparison", "compare_values", "checked_settings", "checked_frames", "plan",
           "chunk_states", "check_memory", "memory_available", "CHUNK_BYTES", "SINGULAR_REFERENCE", "EXTRA_BASE",
           "extra_base", "fixed_block"]

#: About how many bytes of arrays one chunk of states may hold (states, reference, implementation values).
CHUNK_BYTES = 64 * 2 ** 20

_EPS = float(np.finfo(float).eps)


def fixed_block(name: str, value: np.ndarray, end: str) -> np.ndarray:
    """``value`` (``nv + 6`` coordinates on every joint axis) without the 6 base ones (``end``: "first" or "last")."""
    out = np.asarray(value, dtype=float)
    for ax in (i - len(BY_NAME[name].shape) for i, s in enumerate(BY_NAME[name].shape) if s == "dof"):
        n = out.shape[ax]
        out = np.take(out, np.arange(6, n) if end == "first" else np.arange(n - 6), axis=ax)
    return out


def _block_end(name: str, value: np.ndarray, ref) -> str:
    """Which end of the peer's coordinates holds the base: the block that is closer to the reference."""
    dev = {}
    for end in ("first", "last"):
        d = np.abs(fixed_block(name, value, end) - np.asarray(ref, dtype=float))
        dev[end] = float(np.max(np.where(np.isnan(d), np.inf, d))) if d.size else 0.0
    return "last" if dev["last"] < dev["first"] else "first"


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
    quantity that solves with ``M``, the amplification of its precision band (:mod:`phasescrew.reference.precision`).
    ``settings``: the run's :class:`~.settings.RunSettings`; ``declared``: what the implementation declares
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
    #: solve quantity -> the componentwise error bound of its solve relative to its scale
    #: (:func:`~phasescrew.reference.precision.solve_weight` / scale: the precision band's amplification)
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


def memory_available() -> int | None:
    """Bytes this process may still take: what its address-space limit leaves (``RLIMIT_AS`` minus what it
    maps now), else the machine's physical memory; ``None`` when neither is known."""
    import os
    import resource
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    try:
        if soft != resource.RLIM_INFINITY and soft > 0:
            with open("/proc/self/statm") as f:
                mapped = int(f.read().split()[0]) * int(os.sysconf("SC_PAGE_SIZE"))
            return int(soft) - mapped
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError, AttributeError):      # not Linux: no estimate
        return None


def check_memory(samples: int, names: Sequence[str]) -> None:
    """:class:`InvalidInputError` before any work when the run cannot fit in :func:`memory_available`: what
    stays per state (8 bytes per compared quantity, the per-state errors, and two such arrays for the
    percentiles) plus two chunks' worth of arrays."""
    available = memory_available()
    need = 8 * int(samples) * (len(names) + 2) + 2 * CHUNK_BYTES     # + the copies the percentiles make
    if available is not None and need > available:
        raise InvalidInputError(
            f"samples={samples} needs about {need / 2 ** 30:.3g} GiB (8 bytes per state for each of the "
            f"{len(names)} quantities compared, plus the arrays of one chunk of states); this process may take "
            f"{max(available, 0) / 2 ** 30:.3g} GiB more: use fewer samples, or fewer quantities")


def chunk_states(chain: Chain, names: Sequence[str], frames: int = 1) -> int:
    """States per chunk: about :data:`CHUNK_BYTES` of arrays for ``names`` (at least 1) on ``frames`` frames."""
    nv = chain.nv
    per_state = chain.nq + 5 * nv + 8 * nv * nv     # inputs, p, v_p; M_ref with Pinocchio's copy and temporaries
    for k in names:
        per_state += 3 * int(np.prod(BY_NAME[k].result_shape(1, nv, frames)))     # ours, ref, a temporary
    return max(1, CHUNK_BYTES // (8 * per_state))


def _amplification(weight: float, scale) -> float:
    """A solve's first-order error bound relative to the quantity's scale (``inf`` when undefined)."""
    if scale is None or not math.isfinite(weight) or not scale > 0:
        return math.inf if weight > 0 else 1.0
    return weight / float(scale)


def _condition(M_ref: np.ndarray) -> np.ndarray:
    """``cond_2(M_ref)`` per state of a chunk (``inf`` where M is singular)."""
    eig = np.abs(np.linalg.eigvalsh(M_ref))          # M is symmetric: cond_2 = max|lambda| / min|lambda|
    lo, hi = eig.min(axis=-1), eig.max(axis=-1)
    return np.where(lo > 0, hi / np.where(lo > 0, lo, 1.0), np.inf)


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
                   **keywords: Any) -> Comparison:
    """Compare ``implementation`` (the protocol of :mod:`.protocol`; ``None``: phasescrew's engine) with Pinocchio
    on ``settings.samples`` states of ``chain``.

    ``settings``: a :class:`~.settings.RunSettings` (its keywords, ``samples=``, ``quantities=``, ``isolate=``,
    ``timeout=``, ``derivative_samples=``, ``frames=``, ..., build or amend one). ``values``: the
    implementation's arrays on these states, given instead of calling it (quantity -> ``(samples, ...)``; the
    run is then one chunk); ``label`` names it in the results. ``chunk``: states per chunk (default
    :func:`chunk_states`). The derivative quantities are compared on the first ``derivative_samples`` states
    (default :data:`~.derivative_checks.DERIVATIVE_SAMPLES`; at most ``samples`` and the first chunk's states)
    with the verdict :func:`.derivative_checks.verdict` chooses for the implementation's declared
    ``derivative_method``. ``frames``: of the frame-level quantities (:func:`checked_frames`). The chain is
    compared as it is (``settings.armature`` is applied where a robot is loaded, :func:`~.validate.validate`).
    """
    unknown = set(keywords) - FIELDS
    if unknown:
        raise InvalidInputError(f"run_comparison: unknown setting(s) {', '.join(sorted(unknown))} (the chain is "
                                "already loaded; the settings are RunSettings' fields)")
    settings = RunSettings.of(settings, **keywords)
    if implementation is None and values is None:
        from .. import engine as implementation
    with _backend(settings, implementation):
        return _Run(chain, implementation, settings, values, label, chunk).comparison()


class _Run:
    """The state of one :func:`run_comparison`, its steps as methods (the module docstring's order)."""

    def __init__(self, chain: Chain, implementation: Any, settings: RunSettings, values: dict | None,
                 label: str | None, chunk: int | None) -> None:
        self.chain, self.implementation, self.settings = chain, implementation, settings
        self.samples, self.tolerance = settings.samples, settings.tolerance
        self._plan(values, label)
        self.frames = checked_frames(chain, settings.frames)
        check_memory(self.samples, self.todo)
        given = _given(values, self.todo, self.samples, chain, self.frames) if values is not None else None
        size = self.samples if given is not None else int(chunk or chunk_states(chain, self.todo, len(self.frames)))
        self.size = min(size, self.samples)
        self.reference = PinocchioReference(chain)
        self.source = GivenValues(given) if given is not None else value_source(
            implementation, chain, isolate=settings.isolate, timeout=settings.timeout)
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
        self.weights: dict[str, float] = {}  # solve quantity -> its largest first-order solve error (precision bands)
        self.ends: dict[str, str] = {}       # a quantity returned for nv + 6 coordinates: where the base's 6 are
        self.shapes: dict[str, tuple] = {}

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
        self.listed = NAMES + tuple(k for k in DERIVATIVE_NAMES if k in self.wanted or k in self.skipped)
        self.n_deriv: int | None = None
        if len(self.listed) > len(NAMES):
            n = self.settings.derivative_samples
            self.n_deriv = min(self.samples, derivative_checks.DERIVATIVE_SAMPLES if n is None else n)
        self.dtodo = [k for k in self.listed if BY_NAME[k].is_derivative and k not in self.skipped]
        self.todo = [k for k in NAMES if k not in self.skipped]

    def comparison(self) -> Comparison:
        """Steps 2-6, then the :class:`Comparison`."""
        for start, st in state_chunks(self.chain, self.samples, self.settings.seed, self.size):
            self._chunk(start, st)
        derivatives = self._derivatives() if self.dtodo else None
        results, errors = self._results(derivatives)
        if derivatives is not None and not isinstance(self.source, GivenValues):
            derivatives = self._own(derivatives, results)
        return self._finish(results, errors, derivatives)

    def _chunk(self, start: int, st: dict) -> None:
        """Steps 3-6 on one chunk of states: the reference, the inputs, the implementation's values, the tallies."""
        self.n_chunks += 1
        live = [k for k in self.todo if k not in self.early]
        t0 = time.perf_counter()
        ref, live = reference_values(
            lambda names: self.reference.evaluate(st["q"], st["v"], st["a"], st["tau"], quantities=names,
                                                  frames=self.frames),
            live, [k for k in HAMILTONIAN if k in self.todo and k not in self.skipped], skipped=self.skipped,
            notes=self.notes, said=HAMILTONIAN)
        self.todo = [k for k in self.todo if k not in self.skipped]
        self.t_ref += time.perf_counter() - t0
        self._conditioning(start, st, ref, live)
        inputs: StateArrays = {"q": st["q"], "v": st["v"], "a": st["a"], "tau": st["tau"], "p": ref["p"],
                               "frames": self.frames}
        t1 = time.perf_counter()
        ours = self.source.values(live, inputs, listen=True, extended=True)
        self.t_ours += time.perf_counter() - t1
        for k in live:
            if isinstance(ours.get(k), ExtraBase):
                full = ours[k].value
                self.shapes[k] = full.shape[1:]
                self.ends.setdefault(k, _block_end(k, full, ref[k]))
                ours[k] = fixed_block(k, full, self.ends[k])
        for k in live:
            if k in ours:
                self._tally(k, start, st, ours[k], ref, inputs)
        if self.first is None:
            self.first = (inputs, ref, ours)

    def _conditioning(self, start: int, st: dict, ref: dict, live: list[str]) -> None:
        """``max|M_ref|``, ``cond_2(M_ref)`` per state, and the solve quantities' first-order solve errors."""
        M_ref = ref["mass_matrix"]
        self.mass_scale = max(self.mass_scale, float(np.max(np.abs(M_ref))))
        cond = _condition(M_ref)
        self.conditions[start:start + cond.shape[0]] = cond
        self.max_cond = max(self.max_cond, float(np.max(cond)))
        for k in live:
            if k in SOLVES_M and k in ref:
                self.weights[k] = max(self.weights.get(k, 0.0), solve_weight(k, M_ref, ref[k], st["v"]))

    def _tally(self, k: str, start: int, st: dict, value: Any, ref: dict, inputs: StateArrays) -> None:
        """One quantity's values of one chunk: an early result, or the tally's deviations (and the solve bound
        where the error may exceed the tolerance: the final scale is at least the one now)."""
        if isinstance(value, QuantityResult):
            self.early[k] = value
            return
        ours = np.asarray(value, dtype=float)
        if poses.tallied(self.tallies, k, start, ours, ref[k], inputs):
            return                            # a pose: its positions, and its rotation angles
        t = self.tallies[k]
        t.add(start, ours, ref[k], inputs)
        if k in self.coefficients:
            dev = t.deviation[start:start + len(st["q"])]
            limit = self.tolerance * max(t.ref_max, natural_floor(k, self.mass_scale))
            over = np.flatnonzero(np.isfinite(dev) & (dev > limit))
            if over.size:
                self.coefficients[k][start + over] = solve_bound(self.chain, self.reference, k, inputs, ref, over)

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
            return QuantityResult(Status.SKIPPED, reason=f"the implementation has no {name}"), None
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
            self.coefficients[k][over] = solve_bound(self.chain, self.reference, k, derivatives.inputs, dref, over)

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
            tuple(printed + self.source.messages),
            {k: _amplification(w, results[k].scale) for k, w in self.weights.items() if k in results},
            {k: c for k, c in self.coefficients.items() if k in errors}, self.conditions, self.frames, s, self.declared)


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


