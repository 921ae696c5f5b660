"""One comparison run's chunks: what each leaves behind, computed here or in ``jobs`` worker processes.

:func:`.comparison.run_comparison` walks the states chunk by chunk (:func:`.states.state_chunks`). Each chunk
is evaluated on its own (:func:`chunk_outcome`: Pinocchio's values, the implementation's, and per quantity
a :class:`Tally` of the chunk alone) and the outcomes are merged in chunk order (:meth:`Tally.merge`), so
that a run gives the same results, bit for bit, whether its chunks are evaluated one after the other in this
process or side by side in forked workers (:func:`outcomes`, ``jobs > 1``): the merge of a chunk's own tally
leaves what adding the chunk to the run's tally would (the per-state deviations, ``max|ref|``, the
non-finite states, and the states that can still be the worst: within a few ulps of the largest deviation so
far, one per distinct value, in index order).

Workers are forked (:class:`phasescrew._proc.child.Child`), ``jobs`` of them once per run: they inherit the
chain, Pinocchio's model and the bound implementation, draw the states of the chunks they are given from
their own pass over the state stream (:func:`.states.state_chunks`: no states cross a pipe), and send back
each chunk's outcome (8 bytes per state and quantity, a few worst states; the first chunk's arrays too, for
the diagnosis). Outcomes that arrive early wait for the chunks before them. Compiled kernels the run uses are loaded before
the first fork (:func:`.comparison.engine_backends`), and each worker runs them on ``cores // jobs`` threads.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._text import states_text
from ..reference.metrics import natural_floor, summarize
from ..reference.precision import SOLVES_M
from ..reference.quantities import BY_NAME, HAMILTONIAN, STATE_ARRAYS
from ..report.messages import capture_messages
from ..report.result import QuantityResult, Status, WorstState
from ..reference.solve_bounds import state_coefficients
from . import poses
from .values import ExtraBase, quantity_value

__all__ = ["Tally", "ChunkContext", "ChunkOutcome", "chunk_outcome", "outcomes", "fixed_block", "block_end",
           "conditions_of", "keep_bounds"]

_EPS = float(np.finfo(float).eps)


def fixed_block(name: str, value: np.ndarray, end: str) -> np.ndarray:
    """``value`` (``nv + 6`` coordinates on every joint axis) without the 6 base ones (``end``: "first" or "last")."""
    out = np.asarray(value, dtype=float)
    for ax in (i - len(BY_NAME[name].shape) for i, s in enumerate(BY_NAME[name].shape) if s == "dof"):
        n = out.shape[ax]
        out = np.take(out, np.arange(6, n) if end == "first" else np.arange(n - 6), axis=ax)
    return out


def block_end(name: str, value: np.ndarray, ref) -> str:
    """Which end of the peer's coordinates holds the base: the block that is closer to the reference."""
    dev = {}
    for end in ("first", "last"):
        d = np.abs(fixed_block(name, value, end) - np.asarray(ref, dtype=float))
        dev[end] = float(np.max(np.where(np.isnan(d), np.inf, d))) if d.size else 0.0
    return "last" if dev["last"] < dev["first"] else "first"


class Tally:
    """What one quantity's chunks leave behind: per-state deviations, ``max|ref|``, non-finite states, the worst.

    ``Tally(samples)`` is a run's tally (states ``0 .. samples - 1``); ``Tally(n, offset=start)`` one chunk's,
    filled by :meth:`add` and merged into the run's by :meth:`merge`, in chunk order.
    """

    def __init__(self, samples: int, offset: int = 0) -> None:
        self.offset = int(offset)
        self.deviation = np.empty(samples)
        self.ref_max = 0.0
        self.bad: list[np.ndarray] = []
        self.dev_max = -math.inf
        self.candidates: list[tuple[float, int, dict, np.ndarray, np.ndarray]] = []   # (dev, index, inputs, ours, ref)
        self.first_bad: tuple | None = None
        self.ref_nan = False
        self.first_nonzero: int | None = None     # the index of the first state with a non-zero deviation
        self.extra: dict[int, tuple] = {}     # state 0 and the first state with a non-zero deviation

    def add(self, start: int, ours: np.ndarray, ref: np.ndarray, inputs: dict, kept: tuple | None = None) -> None:
        """One chunk; ``kept``: the values to record for the worst state instead of ``(ours, ref)`` (a pose's part)."""
        n = ours.shape[0]
        o, r = ours.reshape(n, -1), np.asarray(ref, dtype=float).reshape(n, -1)
        if kept is not None:
            ours, ref = kept
        diff = np.abs(o - r)
        diff = np.where(np.isnan(diff), np.inf, diff)       # a NaN never passes (the error measure's rule)
        dev = np.max(diff, axis=1) if diff.shape[1] else np.zeros(n)
        self.deviation[start - self.offset:start - self.offset + n] = dev
        if r.size:
            top_ref = float(np.max(np.abs(r)))
            self.ref_nan |= math.isnan(top_ref)
            self.ref_max = max(self.ref_max, top_ref) if not math.isnan(top_ref) else self.ref_max
        record = lambda i: (float(dev[i]), start + int(i), {a: inputs[a][i].copy() for a in STATE_ARRAYS},  # noqa: E731
                            ours[i].copy(), np.array(ref[i], dtype=float))
        if start == 0 and n:
            self.extra[0] = record(0)
        nonzero = np.flatnonzero(dev != 0.0)
        if nonzero.size and self.first_nonzero is None:          # the worst when the denominator is 0
            self.first_nonzero = start + int(nonzero[0])
            self.extra[self.first_nonzero] = record(int(nonzero[0]))
        bad = ~np.isfinite(o).all(axis=1)
        if bad.any():
            idx = np.flatnonzero(bad) + start
            self.bad.append(idx)
            if self.first_bad is None:
                i = int(idx[0]) - start
                self.first_bad = (int(idx[0]), {a: inputs[a][i].copy() for a in STATE_ARRAYS}, ours[i].copy(),
                                  np.array(ref[i], dtype=float))
        # Keep the states that can be the first largest error once divided by the common denominator:
        # within a few ulps of the largest deviation so far, one state per distinct value.
        top = float(np.max(dev)) if n else -math.inf
        self._keep(top, [record(int(j)) for j in self._distinct(dev, top)])

    def _distinct(self, dev: np.ndarray, top: float) -> list[int]:
        """Indices (in order) of the first state of each distinct deviation that can join the candidates."""
        if not (top >= self.dev_max * (1 - 8 * _EPS) or math.isnan(top)):
            return []
        floor = max(self.dev_max, top) * (1 - 8 * _EPS)
        seen = {c[0] for c in self.candidates if c[0] >= floor}
        out = []
        for j in np.flatnonzero(dev >= floor):
            d = float(dev[j])
            if d not in seen:
                seen.add(d)
                out.append(int(j))
        return out

    def _keep(self, top: float, records: list) -> None:
        """``records`` (index order, one per distinct deviation) offered to the candidates after a chunk of
        largest deviation ``top``: the candidates left are those within a few ulps of the largest so far."""
        if not (top >= self.dev_max * (1 - 8 * _EPS) or math.isnan(top)):
            return
        self.dev_max = max(self.dev_max, top)
        floor = self.dev_max * (1 - 8 * _EPS)
        self.candidates = [c for c in self.candidates if c[0] >= floor]
        seen = {c[0] for c in self.candidates}
        for c in records:
            if c[0] >= floor and c[0] not in seen:
                seen.add(c[0])
                self.candidates.append(c)

    def merge(self, part: Tally) -> None:
        """Add a chunk's own tally (``Tally(n, offset=start)`` after its :meth:`add`), in chunk order."""
        n = part.deviation.shape[0]
        self.deviation[part.offset - self.offset:part.offset - self.offset + n] = part.deviation
        self.ref_nan |= part.ref_nan
        self.ref_max = max(self.ref_max, part.ref_max)
        self.extra.update({i: r for i, r in part.extra.items() if i == 0})
        if self.first_nonzero is None and part.first_nonzero is not None:
            self.first_nonzero = part.first_nonzero
            self.extra[part.first_nonzero] = part.extra[part.first_nonzero]
        self.bad.extend(part.bad)
        if self.first_bad is None:
            self.first_bad = part.first_bad
        self._keep(part.dev_max, part.candidates)

    def finish(self, name: str, mass_scale: float, tolerance: float, samples: int) -> tuple[QuantityResult,
                                                                                           np.ndarray]:
        # max(max|ref|, floor), NaN when some reference value is NaN (as the error measure computes it at once)
        denom = math.nan if self.ref_nan else max(self.ref_max, natural_floor(name, mass_scale))
        dev = self.deviation
        if denom == 0.0:
            err = np.where(dev == 0.0, 0.0, np.inf)
        else:
            err = dev / denom
        with np.errstate(invalid="ignore"):          # percentiles of inf errors (NaN output) are nan
            s = summarize(err, tolerance)
        bad = np.concatenate(self.bad) if self.bad else np.empty(0, dtype=int)
        non_finite = int(bad.size)
        if non_finite:
            assert self.first_bad is not None       # set with the first non-finite state
            w, inputs, ours, ref = self.first_bad
        else:
            w = s["worst_index"]
            kept = {c[1]: c for c in self.candidates} | self.extra
            if w not in kept:              # cannot happen: the largest error is among the states kept
                raise RuntimeError(f"internal error: the worst state {w} of {name} was not kept")
            _, _, inputs, ours, ref = kept[w]
        reason = None
        if non_finite:                       # which states, unless it is all of them
            which = f" ({states_text(bad)})" if non_finite < samples else ""
            reason = f"non-finite in {non_finite} of {samples} states{which}"
        passed = s["passed"] and non_finite == 0
        vacuous = bool(passed and self.ref_max == 0.0 and not self.ref_nan and not np.any(dev))   # 0 vs 0 everywhere
        return QuantityResult(Status.PASSED if passed else Status.FAILED, reason=reason,
                              max_rel_error=s["max_rel_error"], median_rel_error=s["median_rel_error"],
                              p99_rel_error=s["p99_rel_error"], scale=denom,
                              worst_state=WorstState(int(w), inputs, ours, ref), non_finite_states=non_finite,
                              vacuous=vacuous), err

    def over(self, start: int, n: int, name: str, tolerance: float, mass_scale: float) -> np.ndarray:
        """The states ``start .. start + n - 1`` whose deviation may exceed the tolerance at the scale this tally
        has seen (``max|ref|`` so far, the floor of ``mass_scale``; the final scale is no smaller): their indices
        within the chunk."""
        dev = self.deviation[start - self.offset:start - self.offset + n]
        scale = max(self.ref_max, natural_floor(name, mass_scale))
        return np.flatnonzero(np.isfinite(dev) & (dev > tolerance * scale))


def conditions_of(M_ref: np.ndarray) -> np.ndarray:
    """``cond_2(M_ref)`` per state of a chunk (``inf`` where M is singular)."""
    eig = np.abs(np.linalg.eigvalsh(M_ref))          # M is symmetric: cond_2 = max|lambda| / min|lambda|
    lo, hi = eig.min(axis=-1), eig.max(axis=-1)
    return np.where(lo > 0, hi / np.where(lo > 0, lo, 1.0), np.inf)


@dataclass
class ChunkContext:
    """What every chunk of one run is evaluated with (see :func:`.comparison.run_comparison`)."""

    chain: Any
    reference: Any
    implementation: Any
    bound: Any
    given: dict | None
    isolate: bool
    timeout: float | None
    deadline: float | None
    pinned: Callable            # pinned(names) -> a context manager: the engine pinned for those quantities
    tolerance: float = 0.0
    printed: list = field(default_factory=list)
    frames: tuple = ()          # the frames of the frame-level quantities (:func:`.frame_set.checked_frames`)


@dataclass
class ChunkOutcome:
    """What one chunk leaves behind (see the module docstring)."""

    start: int
    n: int
    retried: bool                   # Pinocchio's M was singular somewhere: evaluated without the Hamiltonian ones
    mass_max: float
    conditions: np.ndarray          # cond_2(M_ref) per state
    tallies: dict                   # quantity -> its Tally of this chunk
    early: dict                     # quantity -> the result that ends its comparison (an error, a skip)
    extra_base: dict                # quantity -> (this chunk's end, {end: Tally}, shape)
    #: solve quantity (or (quantity, end) of an extra-base one) -> (indices in the chunk, bound coefficients) at the
    #: states over the tolerance at this chunk's own scale: a superset of those the run keeps (:func:`keep_bounds`)
    bounds: dict
    messages: list
    t_ref: float
    t_ours: float
    first: tuple | None = None      # the first chunk's (inputs, reference, values)


def chunk_outcome(ctx: ChunkContext, start: int, st: dict, live: list) -> ChunkOutcome:
    """Evaluate one chunk of states ``st`` (the states ``start ..``) for the quantities ``live``."""
    chain, n = ctx.chain, int(st["q"].shape[0])
    t0 = time.perf_counter()
    retried = False
    try:
        ref = ctx.reference.evaluate(st["q"], st["v"], st["a"], st["tau"], quantities=live, frames=ctx.frames)
    except np.linalg.LinAlgError:
        retried = True
        live = [k for k in live if k not in HAMILTONIAN]
        ref = ctx.reference.evaluate(st["q"], st["v"], st["a"], st["tau"], quantities=live, frames=ctx.frames)
    t_ref = time.perf_counter() - t0
    M_ref = ref["mass_matrix"]
    inputs = {"q": st["q"], "v": st["v"], "a": st["a"], "tau": st["tau"], "p": ref["p"], "frames": ctx.frames}
    messages: list = []
    t1 = time.perf_counter()
    if ctx.given is not None:
        ours = {k: ctx.given[k] for k in live if k in ctx.given}
    elif ctx.isolate:
        from .isolate import isolated_values
        left = None if ctx.deadline is None or start == 0 else max(1e-3, ctx.deadline - time.monotonic())
        with ctx.pinned(live):
            ours = isolated_values(ctx.implementation, chain, live, inputs,
                                   timeout=ctx.timeout if start == 0 else left, printed=ctx.printed,
                                   limit=ctx.timeout)
    else:
        with capture_messages() as logged:     # what it logs (Drake's parser warnings): evidence
            ours = {}
            for k in live:
                with ctx.pinned((k,)):
                    ours[k] = quantity_value(ctx.bound, k, chain, inputs, extended=True)
        messages.extend(logged)
    t_ours = time.perf_counter() - t1
    tallies: dict = {}
    early: dict = {}
    extra_base: dict = {}
    bounds: dict = {}
    mass_max = float(np.max(np.abs(M_ref)))

    def bound(key, k, tally: Tally) -> None:
        if k in SOLVES_M:
            idx = tally.over(start, n, k, ctx.tolerance, mass_max)
            if idx.size:
                bounds[key] = (idx, state_coefficients(chain, ctx.reference, k, inputs, ref, idx))
    for k in live:
        if k not in ours:
            continue
        value = ours[k]
        if isinstance(value, QuantityResult):
            early[k] = value
            continue
        if isinstance(value, ExtraBase):             # both blocks: the run keeps the end its first such chunk chose
            full = value.value
            parts = {}
            for end in ("first", "last"):
                parts[end] = Tally(n, offset=start)
                parts[end].add(start, fixed_block(k, full, end), ref[k], inputs)
                bound((k, end), k, parts[end])
            end = block_end(k, full, ref[k])
            extra_base[k] = (end, parts, full.shape[1:])
            ours[k] = fixed_block(k, full, end)
            continue
        tallies[k] = Tally(n, offset=start)
        if BY_NAME[k].metric == "pose":               # its positions, and its rotation angles (:mod:`.poses`)
            tallies[k + poses.ROTATION] = Tally(n, offset=start)
            if poses.tallied(tallies, k, start, np.asarray(value, dtype=float), ref[k], inputs):
                continue
            del tallies[k + poses.ROTATION]
        tallies[k].add(start, np.asarray(value, dtype=float), ref[k], inputs)
        bound(k, k, tallies[k])
    return ChunkOutcome(start, n, retried, mass_max, conditions_of(M_ref), tallies, early, extra_base,
                        bounds, messages, t_ref, t_ours, (inputs, ref, ours) if start == 0 else None)


def keep_bounds(coefficients: np.ndarray, tally: Tally, found: tuple | None, start: int, n: int, name: str,
                tolerance: float, mass_scale: float) -> None:
    """Of a chunk's bound coefficients ``found`` (its superset, :attr:`ChunkOutcome.bounds`), write into the run's
    ``coefficients`` those at the states over the tolerance at the scale the run's ``tally`` has seen once this
    chunk is merged: the states a run adding its chunks one after the other computes them at."""
    if found is None:
        return
    idx, values = found
    keep = np.isin(idx, tally.over(start, n, name, tolerance, mass_scale))
    coefficients[start + idx[keep]] = values[keep]


def _cores() -> int:
    import os
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _serve(send, ctx: ChunkContext, source: Callable[[], Iterator[tuple[int, dict]]], tasks, threads: int) -> None:
    """A worker: evaluate the chunks the parent names (``(start, live)`` on ``tasks``, starts increasing), drawing
    the states itself from its own pass over ``source()``, until ``None``."""
    from .. import engine
    engine.set_num_threads(threads)
    chunks = source()
    current: tuple[int, dict] | None = None
    while True:
        task = tasks.recv()
        if task is None:
            return
        start, live = task
        while current is None or current[0] < start:
            current = next(chunks)
        send(("ok", chunk_outcome(ctx, current[0], current[1], live)))


def outcomes(ctx: ChunkContext, source: Callable[[], Iterator[tuple[int, dict]]], starts: list[int],
             live: Callable[[], list], jobs: int = 1) -> Iterator[ChunkOutcome]:
    """The outcome of every chunk, in order: ``source()`` yields ``(start, states)`` for the chunks beginning at
    ``starts``; evaluated here (``jobs=1``) or by ``jobs`` forked workers, each drawing the states of the chunks
    it is given from its own pass over ``source()`` (so no states cross a pipe) and keeping its process for
    every chunk it evaluates. ``live()`` gives the quantities still compared when a chunk is handed out (the
    caller merges each outcome before asking for the next). At most ``2 jobs`` chunks are handed out ahead of
    the first one not yet merged. An exception in a worker is raised here; on any exception or interrupt every
    worker is killed and reaped before it propagates."""
    if jobs <= 1 or len(starts) <= 1:
        for start, st in source():
            yield chunk_outcome(ctx, start, st, live())
        return
    import multiprocessing
    from multiprocessing.connection import wait

    from .._proc.child import Child, ChildExited
    from .._proc.jobs import WorkerDied
    jobs = min(jobs, len(starts))
    threads = max(1, _cores() // jobs)
    workers: dict = {}                   # result connection -> (child, task connection, its chunk or None)
    ready: dict[int, ChunkOutcome] = {}
    given, nxt = 0, 0                    # chunks handed out, chunks yielded
    try:
        for _ in range(jobs):
            ours, theirs = multiprocessing.Pipe()
            child = Child(_serve, (ctx, source, theirs, threads))
            theirs.close()
            workers[child.conn] = [child, ours, None]
        while nxt < len(starts):
            for entry in workers.values():            # idle workers take the next chunks, within the window
                if entry[2] is None and given < len(starts) and given - nxt < 2 * jobs:
                    entry[1].send((starts[given], live()))
                    entry[2] = starts[given]
                    given += 1
            while nxt < len(starts) and starts[nxt] in ready:
                yield ready.pop(starts[nxt])
                nxt += 1
            busy = [conn for conn, entry in workers.items() if entry[2] is not None]
            if not busy:
                continue
            for conn in wait(busy):
                child, _, start = workers[conn]
                try:
                    message = child.recv(0)
                except ChildExited as exc:
                    raise WorkerDied(f"the worker process of the states from {start} on was {exc.description}") \
                        from None
                if message[0] == "raise":
                    raised = message[1]
                    if hasattr(raised, "add_note"):
                        raised.add_note("raised in a worker process:\n" + str(message[2]).rstrip())
                    raise raised
                ready[start] = message[1]
                workers[conn][2] = None
        for _child, tasks, _ in workers.values():
            tasks.send(None)
    finally:
        for child, tasks, _ in workers.values():
            child.kill()
            child.close()
            tasks.close()
