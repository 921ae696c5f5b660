"""One comparison run's chunks: what each leaves behind, computed here or in ``jobs`` worker processes.

:func:`.comparison.run_comparison` walks the states chunk by chunk (:func:`.states.state_chunks`). Each chunk
is evaluated on its own (:func:`chunk_outcome`: Pinocchio's values with the reference's one retry,
:func:`.sources.reference_values`; the implementation's from the run's :class:`~.sources.ValueSource`; and per
quantity a :class:`~.tally.Tally` of the chunk alone) and the outcomes are merged in chunk order
(:meth:`~.tally.Tally.merge`), so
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

import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..contract.quantities import BY_NAME, HAMILTONIAN
from ..model.record import Chain
from ..reference.pinocchio import PinocchioReference
from ..reference.precision import SOLVES_M
from ..reference.solve_bounds import state_coefficients
from ..report.result import QuantityResult
from . import poses
from .sources import ValueSource, reference_values
from .tally import Tally
from .values import ExtraBase

__all__ = ["Tally", "ChunkContext", "ChunkOutcome", "chunk_outcome", "outcomes", "fixed_block", "block_end",
           "conditions_of", "keep_bounds"]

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


def conditions_of(M_ref: np.ndarray) -> np.ndarray:
    """``cond_2(M_ref)`` per state of a chunk (``inf`` where M is singular)."""
    eig = np.abs(np.linalg.eigvalsh(M_ref))          # M is symmetric: cond_2 = max|lambda| / min|lambda|
    lo, hi = eig.min(axis=-1), eig.max(axis=-1)
    return np.where(lo > 0, hi / np.where(lo > 0, lo, 1.0), np.inf)


@dataclass
class ChunkContext:
    """What every chunk of one run is evaluated with (see :func:`.comparison.run_comparison`): the chain, Pinocchio's
    reference, the run's :class:`~.sources.ValueSource` (which pins phasescrew's engine per quantity,
    :func:`.comparison.engine_backends`), the tolerance (the solve bounds are computed where it is exceeded) and the
    frames of the frame-level quantities (:func:`.frame_set.checked_frames`)."""

    chain: Chain
    reference: PinocchioReference
    source: ValueSource
    tolerance: float = 0.0
    frames: tuple[str, ...] = ()


@dataclass
class ChunkOutcome:
    """What one chunk leaves behind (see the module docstring)."""

    start: int
    n: int
    #: quantity -> why it is skipped from this chunk on (Pinocchio's M singular at some state: the Hamiltonian ones)
    skipped: dict[str, str]
    notes: list[str]                # what the reference's retry says (:func:`.sources.reference_values`)
    mass_max: float
    conditions: np.ndarray          # cond_2(M_ref) per state
    tallies: dict[str, Tally]       # quantity -> its Tally of this chunk
    early: dict[str, QuantityResult]    # quantity -> the result that ends its comparison (an error, a skip)
    extra_base: dict[str, tuple[str, dict[str, Tally], tuple]]     # quantity -> (this chunk's end, {end: Tally}, shape)
    #: solve quantity (or (quantity, end) of an extra-base one) -> (indices in the chunk, bound coefficients) at the
    #: states over the tolerance at this chunk's own scale: a superset of those the run keeps (:func:`keep_bounds`)
    bounds: dict[Any, tuple[np.ndarray, np.ndarray]]
    messages: list[str]             # what an implementation in process logged on this chunk (evidence)
    t_ref: float
    t_ours: float
    first: tuple | None = None      # the first chunk's (inputs, reference, values)


def chunk_outcome(ctx: ChunkContext, start: int, st: dict, live: list[str]) -> ChunkOutcome:
    """Evaluate one chunk of states ``st`` (the states ``start ..``) for the quantities ``live``."""
    n = int(st["q"].shape[0])
    t0 = time.perf_counter()
    skipped: dict[str, str] = {}
    notes: list[str] = []
    ref, live = reference_values(
        lambda names: ctx.reference.evaluate(st["q"], st["v"], st["a"], st["tau"], quantities=names,
                                             frames=ctx.frames),
        live, [k for k in HAMILTONIAN if k in live], skipped=skipped, notes=notes, said=HAMILTONIAN)
    t_ref = time.perf_counter() - t0
    M_ref = ref["mass_matrix"]
    inputs = {"q": st["q"], "v": st["v"], "a": st["a"], "tau": st["tau"], "p": ref["p"], "frames": ctx.frames}
    t1 = time.perf_counter()
    heard = len(ctx.source.messages)
    ours = ctx.source.values(live, inputs, listen=True, extended=True)
    messages = ctx.source.messages[heard:]       # this chunk's (a worker's source never sends its list back)
    del ctx.source.messages[heard:]
    t_ours = time.perf_counter() - t1
    out = ChunkOutcome(start, n, skipped, notes, float(np.max(np.abs(M_ref))), conditions_of(M_ref), {}, {}, {}, {},
                       messages, t_ref, t_ours)
    for k in live:
        if k in ours:
            _tally(ctx, out, k, ours, ref, inputs)
    if start == 0:
        out.first = (inputs, ref, ours)
    return out


def _tally(ctx: ChunkContext, out: ChunkOutcome, k: str, ours: dict, ref: dict, inputs: dict) -> None:
    """One quantity's values of a chunk into ``out``: its early result, or its tallies (a quantity returned for
    ``nv + 6`` coordinates: both blocks; a pose: positions and angles) and its solve bounds."""
    start, n = out.start, out.n
    value = ours[k]

    def bound(key: Any, tally: Tally) -> None:
        if k in SOLVES_M:
            idx = tally.over(start, n, k, ctx.tolerance, out.mass_max)
            if idx.size:
                out.bounds[key] = (idx, state_coefficients(ctx.chain, ctx.reference, k, inputs, ref, idx))
    if isinstance(value, QuantityResult):
        out.early[k] = value
        return
    if isinstance(value, ExtraBase):             # both blocks: the run keeps the end its first such chunk chose
        full = value.value
        parts = {}
        for end in ("first", "last"):
            parts[end] = Tally(n, offset=start)
            parts[end].add(start, fixed_block(k, full, end), ref[k], inputs)
            bound((k, end), parts[end])
        end = block_end(k, full, ref[k])
        out.extra_base[k] = (end, parts, full.shape[1:])
        ours[k] = fixed_block(k, full, end)
        return
    out.tallies[k] = Tally(n, offset=start)
    if BY_NAME[k].metric == "pose":               # its positions, and its rotation angles (:mod:`.poses`)
        out.tallies[k + poses.ROTATION] = Tally(n, offset=start)
        if poses.tallied(out.tallies, k, start, np.asarray(value, dtype=float), ref[k], inputs):
            return
        del out.tallies[k + poses.ROTATION]
    out.tallies[k].add(start, np.asarray(value, dtype=float), ref[k], inputs)
    bound(k, out.tallies[k])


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


def _quietly(work: Callable[[], object]) -> None:
    try:
        work()
    except Exception:  # noqa: BLE001 - optional work ahead of time: whoever needs it does it again and sees the error
        pass


def outcomes(ctx: ChunkContext, source: Callable[[], Iterator[tuple[int, dict]]], starts: list[int],
             live: Callable[[], list], jobs: int = 1,
             meanwhile: Callable[[], object] | None = None) -> Iterator[ChunkOutcome]:
    """The outcome of every chunk, in order: ``source()`` yields ``(start, states)`` for the chunks beginning at
    ``starts``; evaluated here (``jobs=1``) or by ``jobs`` forked workers, each drawing the states of the chunks
    it is given from its own pass over ``source()`` (so no states cross a pipe) and keeping its process for
    every chunk it evaluates. ``live()`` gives the quantities still compared when a chunk is handed out (the
    caller merges each outcome before asking for the next). At most ``2 jobs`` chunks are handed out ahead of
    the first one not yet merged. An exception in a worker is raised here; on any exception or interrupt every
    worker is killed and reaped before it propagates.

    ``meanwhile``: work of this process's own that the run's results do not depend on (the imports its report
    will need, :func:`phasescrew.report.plots.preload`), done in a thread once the workers are forked, while
    this process would only wait for them, and joined before the last outcome is yielded (so no later fork
    sees it running); an exception it raises is dropped (the work is done again where it is needed); with one
    process it is not called (nothing would overlap it)."""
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
    side: threading.Thread | None = None
    ready: dict[int, ChunkOutcome] = {}
    given, nxt = 0, 0                    # chunks handed out, chunks yielded
    try:
        for _ in range(jobs):
            ours, theirs = multiprocessing.Pipe()
            child = Child(_serve, (ctx, source, theirs, threads))
            theirs.close()
            workers[child.conn] = [child, ours, None]
        if meanwhile is not None:
            side = threading.Thread(target=_quietly, args=(meanwhile,), name="phasescrew-meanwhile", daemon=True)
            side.start()
        while nxt < len(starts):
            for entry in workers.values():            # idle workers take the next chunks, within the window
                if entry[2] is None and given < len(starts) and given - nxt < 2 * jobs:
                    entry[1].send((starts[given], live()))
                    entry[2] = starts[given]
                    given += 1
            while nxt < len(starts) and starts[nxt] in ready:
                if nxt == len(starts) - 1 and side is not None:
                    side.join()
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
        if side is not None:
            side.join()
