"""The conformance matrix as a library call: :func:`run` returns ``conformance.json``'s document, writing nothing.

:func:`run_matrix` imports each peer (:func:`.cells.peer_info`), runs every
cell -- each available implementation on each robot, in this process, in
``jobs`` worker processes or on a Dask scheduler
(:func:`phasescrew._proc.jobs.run_jobs`) -- and assembles the rows into the
document of schema ``phasescrew.conformance/1`` (:func:`.cells.document`).
It returns a :class:`Matrix`: the document and each cell's outcome (its
validate report and rendered report set), so that a caller may write them
(``phasescrew conformance`` does; :func:`run` keeps only the document).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .._proc.jobs import run_jobs
from ..engine import prepare_to_fork
from ..errors import InvalidInputError
from ..compare.frame_set import checked_frames
from ..compare.settings import RunSettings, run_settings
from ..compare.validate import load_robot_spec, report_stems
from ..model.options import LoadOptions
from ..peers import LEARNING_PEERS, MJCF_PEERS, PEERS
from .cells import (DEFAULT_ROBOTS, DEFAULT_SAMPLES, DEFAULT_TIMEOUT, ENGINE, PeerInfo, cell, document,
                    document_settings, known_peers, peer_info, rows_of)

__all__ = ["run", "run_matrix", "Matrix", "Cell", "selected_peers", "scratch_folder"]


@dataclass(frozen=True)
class Cell:
    """One implementation on one robot: the peer's name, the robot's file stem and :func:`.cells.cell`'s outcome."""

    peer: str
    stem: str
    outcome: dict


@dataclass(frozen=True)
class Matrix:
    """The result of :func:`run_matrix`: ``document`` (``conformance.json``), the ``peers`` imported and the
    ``cells`` in order (peer by peer, robots in the order given)."""

    document: dict
    peers: tuple
    cells: tuple

    def reports(self, peer: str) -> list[tuple]:
        """``[(report, stem), ...]`` of the cells of ``peer`` that have a report (Pinocchio accepted the robot)."""
        return [(c.outcome["report"], c.stem) for c in self.cells if c.peer == peer and c.outcome["report"]]


def selected_peers(peers) -> list[str]:
    """``"all"`` (the classical peers, :data:`phasescrew.peers.PEERS`), ``"learning"`` (the JAX/GPU-era ones,
    :data:`phasescrew.peers.LEARNING_PEERS`), ``"mjcf"`` (the MJCF readers, :data:`phasescrew.peers.MJCF_PEERS`),
    a comma-separated string or a list of peer names, checked
    (phasescrew's row is always added)."""
    names = [n.strip() for n in (str(peers).split(",") if isinstance(peers, str) else list(peers)) if n.strip()]
    if names == ["all"]:
        return list(PEERS)
    groups = {"learning": LEARNING_PEERS, "mjcf": MJCF_PEERS}
    names = [m for n in names for m in groups.get(n, (n,))]
    unknown = [n for n in names if n not in known_peers() and n != ENGINE]
    if unknown or (not names and isinstance(peers, str)):
        raise InvalidInputError(f"--peers {peers!r}: unknown peer(s) {', '.join(unknown) or '(none given)'}; "
                                f"known: all, learning, mjcf, {', '.join(known_peers())}")
    return [n for n in dict.fromkeys(names) if n != ENGINE]


@contextlib.contextmanager
def scratch_folder():
    """Run the peers in a temporary working folder (MuJoCo writes MUJOCO_LOG.TXT there, CasADi jit_tmp*.c)."""
    here = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="phasescrew-conformance-") as scratch:
        os.chdir(scratch)
        try:
            yield
        finally:
            os.chdir(here)


def run_matrix(robots=(), *, peers="all", settings: RunSettings | None = None, options: LoadOptions | None = None,
               jobs: int = 1, dask: str | None = None, dask_timeout: float | None = None,
               on_peer: Callable[[PeerInfo], None] | None = None,
               on_cells: Callable[[int], None] | None = None, on_cell: Callable[[Cell], None] | None = None,
               **keywords: Any) -> Matrix:
    """Every implementation of ``peers`` (and phasescrew's engine) against Pinocchio on every robot of ``robots``.

    ``robots``: names or URDF paths (default :data:`.cells.DEFAULT_ROBOTS`),
    loaded with ``options`` (:class:`~phasescrew.model.LoadOptions`: ``floating_base``, ``mimic``,
    ``package_paths``, ``xacro_args``, ...; bad input raises before any work). ``peers``: ``"all"``, names, or a
    comma-separated string. ``settings``: the :class:`~phasescrew.compare.RunSettings` of every cell (default
    :data:`.cells.DEFAULT_SAMPLES` states, isolated, :data:`.cells.DEFAULT_TIMEOUT` seconds per cell, the zero
    armature); the keywords of either build or amend them. ``isolate`` (default on): each cell's implementation
    in a child process, ``timeout`` seconds per cell. ``frames``: the frames of the frame-level quantities on
    every robot (link names; default each robot's root link and leaf links).
    ``jobs``/``dask``: where the cells run (``dask_timeout``: seconds to reach the scheduler and a first
    worker, :func:`phasescrew._proc.jobs.run_jobs`). Callbacks: ``on_peer`` with each
    imported peer, ``on_cells`` with the number of cells before they start,
    ``on_cell`` with each finished cell (in completion order), e.g. to write
    its report set or advance a progress bar.
    """
    names = selected_peers(peers)
    settings, options = _matrix_settings(settings, options, keywords)
    specs = [str(r) for r in robots] or list(DEFAULT_ROBOTS)
    chains = [load_robot_spec(spec, options=options, armature=settings.armature or "zero")
              for spec in specs]                                                        # bad input: raise first
    if settings.frames is not None:
        for chain in chains:
            checked_frames(chain, settings.frames)                                      # an unknown frame: raise
    stems = report_stems(specs)
    with scratch_folder():
        infos = []
        for name in [ENGINE] + names:
            infos.append(peer_info(name))
            if on_peer is not None:
                on_peer(infos[-1])
        tasks = [(p.name, p.module, chain, stem, settings) for p in infos if p.available
                 for chain, stem in zip(chains, stems)]
        outcomes: list = [None] * len(tasks)
        if on_cells is not None:
            on_cells(len(tasks))
        if settings.isolate or jobs > 1:
            import matplotlib.figure  # noqa: F401 - imported once here, inherited by forked children
        if jobs > 1 and not dask and len(tasks) > 1:
            prepare_to_fork()                                # the kernels, loaded once here for every worker

        def done(i, outcome):
            outcomes[i] = outcome
            if on_cell is not None:
                on_cell(Cell(tasks[i][0], tasks[i][3], outcome))
        run_jobs(cell, tasks, done, jobs=jobs, dask=dask, dask_timeout=dask_timeout,
                 describe=lambda i: f"{tasks[i][0]} on robot {tasks[i][3]!r}")
    rows: list = []
    timings: dict = {}
    reports: dict = {}
    for (peer, _, _, stem, _), outcome in zip(tasks, outcomes):
        rows += rows_of(peer, stem, outcome)
        if outcome["report"] is not None:
            timings.setdefault(peer, {})[stem] = float(outcome["report"].timings["implementation"])
            reports.setdefault(peer, {})[stem] = stem
    doc = document(dict(document_settings(settings, options), robots=stems, sources=specs, peers=[ENGINE] + names),
                   infos, rows, timings, reports)
    return Matrix(doc, tuple(infos), tuple(Cell(t[0], t[3], o) for t, o in zip(tasks, outcomes)))


def _matrix_settings(settings: RunSettings | None, options: LoadOptions | None,
                     keywords: dict) -> tuple[RunSettings, LoadOptions]:
    """The matrix's settings: :data:`.cells.DEFAULT_SAMPLES` states, isolated, :data:`.cells.DEFAULT_TIMEOUT` s per
    cell and the zero armature unless said otherwise; a time limit needs isolation."""
    isolate = keywords.get("isolate", settings.isolate if settings is not None else True)
    if keywords.get("timeout") is not None and not isolate:
        raise InvalidInputError("--timeout needs the implementations isolated (drop --no-isolate)")
    defaults = {"samples": DEFAULT_SAMPLES, "isolate": True, "armature": "zero"}
    settings, options = run_settings(settings, options, keywords, defaults=defaults)
    if settings.isolate and settings.timeout is None:
        settings = settings.replaced(timeout=DEFAULT_TIMEOUT)
    elif not settings.isolate and settings.timeout is not None:
        settings = settings.replaced(timeout=None)
    return settings, options


def run(robots=(), *, peers="all", settings: RunSettings | None = None, options: LoadOptions | None = None,
        jobs: int = 1, dask: str | None = None, **keywords: Any) -> dict:
    """The conformance matrix's document (schema ``phasescrew.conformance/1``, what ``conformance.json`` holds).

    The arguments are :func:`run_matrix`'s; nothing is written. Example::

        doc = phasescrew.conformance.run(["ur5"], peers=["mujoco"], samples=10)
        [(r["peer"], r["quantity"], r["status"]) for r in doc["rows"]]
    """
    return run_matrix(robots, peers=peers, settings=settings, options=options, jobs=jobs, dask=dask,
                      **keywords).document
