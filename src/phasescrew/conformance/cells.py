"""The cells of the conformance matrix: one implementation on one robot, its report and its rows.

One *cell* is one implementation on one robot: :func:`cell` runs one
comparison (:func:`phasescrew.compare.run_comparison`, then its report) with the peer's adapter
(``phasescrew.peers.<name>``) or, for the row :data:`ENGINE`, phasescrew's
engine, with the same states, seed and tolerance for every cell, the
implementation in a child process by default (``isolate``: a crash or hang
is that quantity's ``error``, see :mod:`phasescrew.compare.isolate`). A cell
gives the robot's validate report set and one *row* per quantity the
implementation offers (:func:`rows_of`); :func:`document` is
``conformance.json`` (schema :data:`SCHEMA`); :func:`phasescrew.conformance.run`
(:mod:`.matrix`) runs every cell.

How a peer's failures are counted (the adapter never repairs the peer's
reading of the URDF):

* not installed, or failing at import: the peer is ``available: false``
  with the reason and has no rows; the run goes on;
* cannot represent the robot (``PeerUnsupported``, a ``NotImplementedError``), or cannot read its file
  (an adapter reads the formats its ``formats`` names, URDF by default: an MJCF robot skips the URDF-only
  peers): every row ``skipped`` with the reason;
* refuses the robot (``prepare`` raises anything else: the peer's own
  parser or compiler error): every row ``error`` with the peer's message
  (``PeerRefused: prepare(chain) raised ValueError: ...``) — a result of the
  matrix, where ``validate`` of a user's implementation would stop;
* raises in one quantity, returns the wrong shape, crashes or hangs: that
  row ``error``;
* disagrees (``failed``): over the tolerance or not finite.

A robot that Pinocchio itself refuses has every row ``error`` saying so
(there is nothing to compare with) and no report.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import platform
from dataclasses import dataclass

import numpy as np

from .. import schemas
from .._io import jsonable
from .._version import __version__
from ..errors import ImplementationError, PinocchioError
from ..compare.comparison import run_comparison
from ..compare.isolate import DEFAULT_TIMEOUT as ISOLATED_TIMEOUT
from ..compare.protocol import ARGUMENTS, Declared, implementation_label, provided
from ..compare.settings import RunSettings
from ..model.options import LoadOptions
from ..report.shown import CLOSEST_SHOWN, LOCALIZATION, UNEXPLAINED
from ..compare.validate import DEFAULT_ROBOTS as VALIDATE_ROBOTS
from ..compare.validate import report_of
from ..peers import LEARNING_PEERS, MJCF_PEERS, PEERS, PeerUnsupported, module_name
from ..reference import captured_output
from ..reference.metrics import ERROR_MEASURE
from ..contract.quantities import ALL_NAMES, BY_NAME, FRAME_QUANTITIES
from ..reference.pinocchio import pinocchio_version

__all__ = ["ENGINE", "DEFAULT_ROBOTS", "DEFAULT_SAMPLES", "DEFAULT_TIMEOUT", "SCHEMA", "PeerInfo", "PeerRefused",
           "Guarded", "peer_info", "cell", "rows_of", "rows_worst_state", "rows_diagnosis", "rows_precision",
           "bundled_report", "document", "model_settings", "document_settings", "base_model", "known_peers"]

SCHEMA = schemas.CONFORMANCE

#: The row of phasescrew's own engine.
ENGINE = "phasescrew"

#: validate's default robots, a quadruped, a humanoid and a two-armed robot (all with the root fixed).
DEFAULT_ROBOTS = tuple(VALIDATE_ROBOTS) + ("solo12", "talos_reduced", "baxter")

#: Fewer states than validate's 1000: several peers take milliseconds per state (pure Python).
DEFAULT_SAMPLES = 100

#: Seconds per cell (one implementation on one robot) before a hang is ended (the isolation's default).
DEFAULT_TIMEOUT = ISOLATED_TIMEOUT


@dataclass(frozen=True)
class PeerInfo:
    """A row of the matrix: ``name``, the installed ``version``, ``available`` and, if not, the ``reason``."""

    name: str
    version: str | None
    available: bool
    reason: str | None
    module: str | None          # the implementation's module (None: phasescrew's engine)

    def to_dict(self) -> dict:
        return {"name": self.name, "version": self.version, "available": self.available, "reason": self.reason}


def peer_info(name: str) -> PeerInfo:
    """Import the adapter and its peer (what the peer prints while importing is captured, not shown)."""
    if name == ENGINE:
        return PeerInfo(ENGINE, __version__, True, None, None)
    module = f"phasescrew.peers.{module_name(name)}"
    try:
        with captured_output():
            version = importlib.import_module(module).peer_version()
    except Exception as exc:  # noqa: BLE001 - a peer that fails to import is a row of the report, never a crash
        return PeerInfo(name, None, False, " ".join(f"{type(exc).__name__}: {exc}".split()), module)
    return PeerInfo(name, str(version), True, None, module)


class PeerRefused(Exception):
    """The peer's ``prepare(chain)`` raised: it refuses the robot (its own message follows)."""


#: The functions the frame-level quantities are computed by (``frame_jacobian`` for ``frame_jacobian_local``, ...).
_FRAME_FUNCTIONS = frozenset(q.frame_call[0] for q in FRAME_QUANTITIES if q.frame_call)


class Guarded:
    """A peer's adapter whose ``prepare`` failures are per-quantity errors, not the end of the run.

    ``prepare(chain)`` that raises anything but ``NotImplementedError``
    (the peer's own parser or compiler refusing the robot) returns a
    refusal instead, and every quantity function then raises
    :class:`PeerRefused` with the peer's message, so that each quantity
    is reported as ``error``. Everything else is the adapter's own:
    its quantity functions (the protocol of :mod:`phasescrew.compare.protocol`),
    its declarations (``DECLARED``: the adapter's :class:`~phasescrew.contract.Declared`, read once, with
    this ``prepare``) and its label (``label``, the adapter module's name).
    """

    def __init__(self, adapter) -> None:
        self.adapter = adapter
        self.label = implementation_label(adapter)
        declared = Declared.of(adapter)
        self.DECLARED = dataclasses.replace(declared, prepare=self.prepare)
        self.batched = declared.batched
        self.quantities = provided(adapter)

    def prepare(self, chain):
        formats = self.DECLARED.formats
        if chain.source_format not in formats:
            raise PeerUnsupported(f"the {self.label} adapter reads {' and '.join(f.upper() for f in formats)} "
                                  f"files; robot {chain.name!r} is read from {chain.source_format.upper()}")
        try:
            return self.adapter.prepare(chain)
        except NotImplementedError:
            raise
        except Exception as exc:  # noqa: BLE001 - the peer's refusal is what the matrix reports
            return PeerRefused(f"prepare(chain) raised {' '.join(f'{type(exc).__name__}: {exc}'.split())}")

    def __getattr__(self, name: str):
        offered = self.__dict__.get("quantities", ())
        # a quantity the adapter offers, or the function a frame-level one is computed by (frame_jacobian, ...)
        if not (name in ALL_NAMES and name in offered or name in _FRAME_FUNCTIONS and "adapter" in self.__dict__
                and any((BY_NAME[k].frame_call or ("",))[0] == name for k in offered)):
            raise AttributeError(name)
        fn = getattr(self.adapter, name)

        def guarded(state, *args, **options):
            if isinstance(state, PeerRefused):
                raise state
            return fn(state, *args, **options)
        guarded.__name__ = name
        return guarded


def _implementation(info_module: str | None):
    if info_module is None:
        from .. import engine
        return engine
    return Guarded(importlib.import_module(info_module))


def model_settings(floating_base: bool = False, mimic: bool = False, armature: str = "zero") -> dict:
    """The loader options of a run, as the document's ``settings`` entries; ``armature`` only when it is the
    model's (the documents of earlier runs have no such entry)."""
    return {"floating_base": bool(floating_base), "mimic": bool(mimic),
            **({"armature": armature} if armature != "zero" else {})}


def document_settings(settings: RunSettings, options: LoadOptions) -> dict:
    """The document's ``settings`` of a matrix run with ``settings`` and ``options`` (the robots, sources and peers
    are added by :func:`phasescrew.conformance.run_matrix`)."""
    return {"samples": settings.samples, "seed": settings.seed, "tolerance": settings.tolerance,
            "isolate": settings.isolate, "timeout": settings.timeout,
            **model_settings(options.floating_base, options.mimic, settings.armature or "zero"),
            **({"frames": list(settings.frames)} if settings.frames is not None else {})}


def base_model(settings: dict) -> str:
    """Which model a run compares: ``"fixed base"`` or ``"floating base"``, and ``", mimic joints coupled"``."""
    return ("floating base" if settings.get("floating_base") else "fixed base") + \
        (", mimic joints coupled" if settings.get("mimic") else "") + \
        (", the model's armature" if settings.get("armature") == "model" else "")


def cell(peer: str, module: str | None, chain, stem: str, settings: RunSettings,
         options: LoadOptions | None = None) -> dict:
    """One implementation on one robot: ``{"report", "error", "offered"}`` (runs in a worker).

    ``settings``: the run's :class:`~phasescrew.compare.RunSettings` (the same for every cell: samples, seed,
    tolerance, isolation and time limit, armature, frames); ``chain`` is the robot as loaded with ``options``
    (a Chain, or a name or path loaded with them here). The report is rendered by the caller, as the
    matrix's files keep it (:func:`bundled_report`, the compact Markdown); ``error`` is set (and ``report``
    is ``None``) when there is nothing to compare with (Pinocchio refuses
    the robot).
    """
    from ..compare.validate import loaded_chain
    impl = _implementation(module)
    offered = provided(impl)
    label = impl.label if isinstance(impl, Guarded) else None
    quiet = contextlib.nullcontext() if settings.isolate else captured_output()   # isolated: the child's is captured
    try:
        with warnings_ignored(), quiet:
            chain = loaded_chain(chain, LoadOptions.of(options), settings, "validate")
            comparison = run_comparison(chain, impl, settings=settings, label=label)
            report = report_of(comparison, impl)
    except (PinocchioError, ImplementationError) as exc:
        return {"report": None, "error": " ".join(str(exc).split()), "offered": offered}
    return {"report": report, "error": None, "offered": offered}


@contextlib.contextmanager
def warnings_ignored():
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # the loader's warnings are in each report's diagnostics
        yield


def _worst_state(result, quantity: str):
    w = result.worst_state
    if w is None:
        return None
    return {"index": w.index, **{a: w.inputs[a] for a in ARGUMENTS[quantity] if a in w.inputs}}


def rows_worst_state(result, quantity: str):
    """A row's ``worst_state``: ``{index, <the quantity's inputs>}`` for a quantity that failed, ``None`` for one
    that passed (its worst state, within the tolerance, is in the robot's report in ``<peer>/reports.json.xz``:
    :func:`bundled_report`; a passing row's state took half of ``conformance.json``)."""
    return None if result.status.value == "passed" else _worst_state(result, quantity)


def rows_diagnosis(entries) -> list[dict]:
    """A row's ``diagnosis``: the entries of the quantity's diagnosis that a reader is shown
    (:func:`phasescrew.report.shown`, which gives the same on them as on the whole list): every entry that explains,
    the ``unexplained`` and ``localization`` entries, and the first :data:`~phasescrew.report.shown.CLOSEST_SHOWN`
    of the others, in their order. The whole list (up to five entries) is in the robot's report in
    ``<peer>/reports.json.xz``; the readings after those were a fifteenth of ``conformance.json``."""
    kept, others = [], 0
    for e in entries:
        e = dict(e)
        if e.get("explains") or e.get("hypothesis") in (UNEXPLAINED, LOCALIZATION):
            kept.append(e)
        elif others < CLOSEST_SHOWN:
            kept.append(e)
            others += 1
    return kept


def bundled_report(report) -> dict:
    """The robot's report as ``<peer>/reports.json.xz`` keeps it: the validate report (``report.to_dict()``),
    except that a **passing** quantity's ``worst_state`` is ``{index, <the quantity's inputs>}``, without the
    values there (``ours``, ``ref``: within the tolerance of each other, and computed again by ``phasescrew
    validate`` with the run's seed and samples). A failing quantity's worst state keeps its values. The values
    of the passing states were half of the bundles (1.35 MB of them on the default matrix, 0.48 MB without)."""
    d = report.to_dict()
    for k, r in report.quantities.items():
        if r.status.value == "passed" and r.worst_state is not None:
            d["quantities"][k]["worst_state"] = jsonable(_worst_state(r, k))
    return d


def rows_of(peer: str, stem: str, outcome: dict) -> list[dict]:
    """The rows of one cell: one per quantity the implementation offers, in registry order."""
    rows = []
    report = outcome["report"]
    for k in ALL_NAMES:                  # the values, then the derivative quantities (issue 19)
        if k not in outcome["offered"]:
            continue
        if report is None:
            rows.append({"peer": peer, "robot": stem, "quantity": k, "status": "error", "max_rel_error": None,
                         "median_rel_error": None, "reason": outcome["error"], "worst_state": None, "diagnosis": []})
            continue
        r = report.quantities[k]
        rows.append({"peer": peer, "robot": stem, "quantity": k, "status": r.status.value,
                     "max_rel_error": r.max_rel_error, "median_rel_error": r.median_rel_error, "reason": r.reason,
                     "worst_state": rows_worst_state(r, k), "diagnosis": rows_diagnosis(r.diagnosis),
                     **{f: getattr(r, f) for f in ("method", "verdict_basis", "tolerance", "states")
                        if getattr(r, f) is not None},
                     **rows_precision(r)})
    return rows


def rows_precision(result) -> dict:
    """A row's precision fields: ``dtype`` (the precision the implementation computes in) whenever it has one, and
    the band's ``precision_tolerance`` and ``agrees_at_precision`` when the band had something to judge -- the
    row failed at the tolerance, or passed at its precision (a solve quantity within its per-state bound). A row
    that passed at the tolerance has nothing for the band to excuse; its band is in the robot's report
    (``<peer>/reports.json.xz``). (Those two fields were a tenth of ``conformance.json`` on its passing rows.)"""
    if result.dtype is None:
        return {}
    if result.status.value == "passed" and not result.agrees_at_precision:
        return {"dtype": result.dtype}
    return {"dtype": result.dtype, "precision_tolerance": result.precision_tolerance,
            "agrees_at_precision": bool(result.agrees_at_precision)}


def document(settings: dict, peers, rows, timings: dict, reports: dict) -> dict:
    """``conformance.json``: ``settings``, ``versions``, ``peers``, ``rows``, per-cell ``timings_s`` and
    ``reports`` (``peer -> robot -> file stem``, the cells that have a report set under ``<peer>/``)."""
    return jsonable({
        "schema": SCHEMA,
        "settings": settings,
        "versions": {"phasescrew": __version__, "pinocchio": pinocchio_version(), "numpy": np.__version__,
                     "python": platform.python_version()},
        "error_measure": ERROR_MEASURE,
        "peers": [p.to_dict() for p in peers],
        "rows": list(rows),
        "timings_s": timings,
        "reports": reports,
    })


def known_peers() -> tuple[str, ...]:
    """Every adapter's name: the classical engines (``all``), the learning engines (``learning``), then the MJCF
    readers (``mjcf``) not already named."""
    return PEERS + LEARNING_PEERS + tuple(p for p in MJCF_PEERS if p not in PEERS + LEARNING_PEERS)
