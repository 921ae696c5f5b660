"""The outcome of :func:`~phasescrew.validate`: typed per-quantity results and the :class:`Report` of one robot.

In memory every number is a float (``inf`` and ``nan`` included); only
:meth:`Report.to_dict` (the JSON report, schema ``phasescrew.validate/1``)
writes non-finite floats as the strings ``"inf"``, ``"-inf"``, ``"nan"``.
Results are read as attributes (``result.status``, ``result.max_rel_error``)
and serialised with ``to_dict()``; the renderers (:mod:`.render`) take them,
they never render themselves.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, TypedDict

import numpy as np

from .. import schemas
from .._io import jsonable
from ..reference.metrics import ERROR_MEASURE
from ..contract.quantities import BY_NAME
from .finding import Finding

__all__ = ["Status", "STATUS_MESSAGES", "WorstState", "SolveBound", "QuantityResult", "Report", "SCHEMA", "SYMBOLS",
           "EXTRA_BASE", "extra_base", "RobotSection", "SettingsSection", "VersionsSection", "DiagnosticsSection",
           "TimingsSection", "not_offered"]


def not_offered(name: str) -> str:
    """The reason a quantity the implementation does not give is ``skipped`` with (one wording, which the compact
    Markdown report groups by)."""
    return f"the implementation has no {name}"

#: How the reports write each quantity (its symbol in the paper's notation).
SYMBOLS = {"mass_matrix": "M", "gravity_torque": "g", "coriolis_matrix": "C", "inverse_dynamics": "tau",
           "bias_force": "h", "forward_dynamics": "ddq", "kinetic_energy": "E_k", "potential_energy": "E_p",
           "momentum": "p", "momentum_rate": "dp/dt", "dH_dq": "dH/dq", "dH_dp": "dH/dp", "hamiltonian": "H",
           "space_jacobian": "J", "dtau_dq": "dtau/dq", "dtau_dv": "dtau/dv", "dg_dq": "dg/dq", "dM_dq": "dM/dq",
           "dFD_dq": "dFD/dq", "dFD_dv": "dFD/dv", "M_inv": "M^-1", "dpdot_dq": "d(dp/dt)/dq", "dpdot_dp": "d(dp/dt)/dp",
           "frame_poses": "X_f", "center_of_mass": "c", "com_jacobian": "J_com", "centroidal_momentum_matrix": "A_G",
           "centroidal_momentum": "h_G", "centroidal_momentum_rate": "dh_G/dt", "dh_dq": "dh_G/dq",
           "dhdot_dq": "d(dh_G/dt)/dq", "dhdot_dv": "d(dh_G/dt)/dv", "dhdot_da": "d(dh_G/dt)/da",
           **{f"{stem}_{ref}": f"{sym}^{tag}" for stem, sym in (("frame_velocity", "V_f"), ("frame_jacobian", "J_f"),
                                                               ("frame_jacobian_dot_v", "dJ_f/dt v"),
                                                               ("frame_acceleration", "A_f"),
                                                               ("frame_classical_acceleration", "a_f"))
              for ref, tag in (("local", "L"), ("world", "W"), ("local_world_aligned", "LWA"))}}
_TWIST = ("w_x", "w_y", "w_z", "v_x", "v_y", "v_z")

SCHEMA = schemas.VALIDATE


class Status(str, Enum):
    """The outcome of one quantity (its JSON value is the string)."""

    PASSED = "passed"
    FAILED = "failed"
    ERROR = "error"
    SKIPPED = "skipped"

    def __str__(self) -> str:
        return self.value


#: What each status means, for reports and messages.
STATUS_MESSAGES = {
    Status.PASSED: "the largest relative error is within the tolerance",
    Status.FAILED: "the largest relative error exceeds the tolerance, or some output is not finite",
    Status.ERROR: "the implementation raised, or returned an array of the wrong shape",
    Status.SKIPPED: "not checked (not provided, not requested, or not defined for this robot)",
}


@dataclass(frozen=True)
class WorstState:
    """The state of the largest error: its index, the inputs there and both values (ours, the reference)."""

    index: int
    inputs: dict            # name -> (dof,) array, for every state array the check drew ("q", "v", "a", "tau", "p")
    ours: np.ndarray
    ref: np.ndarray

    def to_dict(self) -> dict:
        return {"index": self.index, **self.inputs, "ours": self.ours, "ref": self.ref}

    def entry(self, name: str, joint_names, frames=()) -> tuple[str, float, float]:
        """``(label, ours, ref)`` of the entry that deviates most at this state, e.g. ``("M[j2, j3]", ...)``.

        Rows and columns over the joints are named by ``joint_names`` (by
        their index ``#i`` when a joint has several velocity coordinates: a
        free base, a planar joint); the Jacobian's rows by the twist
        components ``w_x .. v_z``; a frame-level quantity's frame by ``frames``
        (the run's frame set); a NaN deviation counts as the largest.
        """
        ours, ref = np.asarray(self.ours, dtype=float), np.asarray(self.ref, dtype=float)
        dev = np.abs(ours - ref)
        at = np.unravel_index(int(np.argmax(np.where(np.isnan(dev), np.inf, dev))), dev.shape) if dev.ndim else ()
        shape = BY_NAME[name].layout
        frames = list(frames)
        joint_names = list(joint_names)
        dof = next((n for n, s in zip(dev.shape, shape) if s == "dof"), len(joint_names))

        def coordinate(i: int) -> str:      # a joint's name when each joint is one coordinate, else its index
            return str(joint_names[i]) if len(joint_names) == dof else f"#{i}"
        def axis_label(i: int, s) -> str:
            if s == "frame":
                return str(frames[i]) if i < len(frames) else f"frame #{i}"
            return coordinate(i) if s == "dof" else _TWIST[i] if int(s) == 6 else str(i)
        names = [axis_label(int(i), s) for i, s in zip(at, shape)]
        label = SYMBOLS.get(name, name) + (f"[{', '.join(names)}]" if names else "")
        return label, float(ours[at]), float(ref[at])


@dataclass(frozen=True)
class SolveBound:
    """The precision verdict of a quantity that solves with ``M`` (:mod:`phasescrew.reference.solve_bounds`).

    ``states_over_tolerance``: states whose error exceeds the flat tolerance; ``beyond_bound``: those of them
    whose error exceeds ``tolerance + bound`` as well (any makes the quantity fail); ``state``: the state nearest
    its limit (largest ``error / (tolerance + bound)``), with its ``error``, ``bound`` (relative to the scale)
    and ``condition_number`` (``cond_2(M_ref)``); ``condition_range``: ``[min, max]`` of ``cond_2(M_ref)`` over
    the states over the tolerance.
    """

    dtype: str
    states_over_tolerance: int
    beyond_bound: int
    state: int | None = None
    error: float | None = None
    bound: float | None = None
    condition_number: float | None = None
    condition_range: tuple = ()
    basis: str = "first-order componentwise bound of each state's solve (phasescrew.reference.solve_bounds)"

    def to_dict(self) -> dict:
        return {"dtype": self.dtype, "states_over_tolerance": self.states_over_tolerance,
                "beyond_bound": self.beyond_bound, "state": self.state, "error": self.error, "bound": self.bound,
                "condition_number": self.condition_number, "condition_range": list(self.condition_range),
                "basis": self.basis}


@dataclass(frozen=True)
class QuantityResult:
    """One quantity of one report. ``passed`` is ``None`` when skipped."""

    status: Status
    reason: str | None = None
    max_rel_error: float | None = None
    median_rel_error: float | None = None
    p99_rel_error: float | None = None
    scale: float | None = None
    worst_state: WorstState | None = None
    non_finite_states: int = 0
    #: the diagnosis of a failing quantity, best first (:class:`~.finding.Finding` entries; dicts of their JSON
    #: objects are read the same)
    diagnosis: tuple[Finding | Mapping[str, Any], ...] = ()
    method: str | None = None           # derivative quantities: "analytical", "autodiff" or "finite_difference"
    verdict_basis: str | None = None    # derivative quantities: which verdict was used (see harness.derivative_checks)
    tolerance: float | None = None      # derivative quantities: the tolerance of that verdict
    states: int | None = None           # derivative quantities: the states compared (the first ones of the draw)
    # The precision verdict (reference/precision.py): the dtype the implementation computed in, the band that
    # precision allows, and whether a failing result lies within it.
    dtype: str | None = None
    precision_tolerance: float | None = None
    agrees_at_precision: bool = False
    backend: str | None = None          # phasescrew's engine only: "compiled" or "numpy", the engine that computed it
    #: a quantity that solves with M: its per-state precision verdict (passed at precision when all the states over
    #: the tolerance are within their bound); ``arbiter``: where it is over the tolerance at some state (failing, or
    #: passing at precision), which side the extended-precision answer
    #: is closer to (:class:`phasescrew.reference.arbiter.ArbiterVerdict`, as its dict)
    solve_bound: SolveBound | None = None
    arbiter: dict | None = None
    #: passed with nothing to compare: the reference and the implementation are identically zero here
    vacuous: bool = False
    max_rotation_error: float | None = None     # frame poses: the largest rotation error, radians (compare.poses)

    @property
    def passed(self) -> bool | None:
        return None if self.status is Status.SKIPPED else self.status is Status.PASSED

    def to_dict(self) -> dict:
        """The JSON entry (numbers still floats; :func:`~phasescrew._io.jsonable` makes them JSON-safe)."""
        if self.status is Status.SKIPPED:
            return {"status": self.status.value, "passed": None, "reason": self.reason, **self._derivative_fields()}
        out = {"status": self.status.value, "passed": self.passed, "max_rel_error": self.max_rel_error,
               "median_rel_error": self.median_rel_error, "p99_rel_error": self.p99_rel_error,
               "scale": self.scale,
               "worst_state": self.worst_state.to_dict() if self.worst_state is not None else None,
               "non_finite_states": self.non_finite_states, "diagnosis": [dict(e) for e in self.diagnosis]}
        if self.reason is not None:
            out["reason"] = self.reason
        if self.max_rotation_error is not None:
            out["max_rotation_error_rad"] = self.max_rotation_error
        out.update(self._derivative_fields())
        if self.dtype is not None:
            out.update(dtype=self.dtype, precision_tolerance=self.precision_tolerance,
                       agrees_at_precision=bool(self.agrees_at_precision))
        if self.backend is not None:
            out["backend"] = self.backend
        if self.solve_bound is not None:
            out["solve_bound"] = self.solve_bound.to_dict()
        if self.arbiter is not None:
            out["arbiter"] = dict(self.arbiter)
        if self.vacuous:
            out["vacuous"] = True
        return out

    def _derivative_fields(self) -> dict:
        """``method``, ``verdict_basis``, ``tolerance``, ``states`` where set (derivative quantities only)."""
        fields = {"method": self.method, "verdict_basis": self.verdict_basis, "tolerance": self.tolerance,
                  "states": self.states}
        return {k: v for k, v in fields.items() if v is not None}


class RobotSection(TypedDict, total=False):
    """``Report.robot``: which model was validated (``base``; ``nq``, ``mimic``, ``format``, ``armature`` where they
    differ from a fixed-base URDF chain of independent 1-DoF joints)."""

    name: str
    source: str
    sha256: str
    dof: int
    joint_names: list[str]
    base: str
    nq: int
    mimic: list[str]
    format: str
    armature: str


class SettingsSection(TypedDict, total=False):
    """``Report.settings``: what was run (``backend`` for phasescrew's own engine; ``derivative_samples`` when
    derivatives are listed; ``frames`` when a frame-level quantity was compared)."""

    samples: int
    seed: int
    tolerance: float
    strict: bool
    implementation: str
    quantities: list[str]
    isolate: bool
    timeout: float | None
    backend: str
    derivative_samples: int
    frames: list[str]


class VersionsSection(TypedDict):
    """``Report.versions``: the packages that computed."""

    phasescrew: str
    pinocchio: str
    numpy: str
    python: str


class DiagnosticsSection(TypedDict, total=False):
    """``Report.diagnostics``: what the loader and the run said (``diagnosis``: what the search tried, ``None``
    when nothing was diagnosed; ``conditioning``: the precision verdict's account of ``M``)."""

    loader_warnings: list[str]
    pinocchio_notes: list[str]
    notes: list[str]
    max_condition_number: float
    singular_joints: list[str]
    diagnosis: dict | None
    conditioning: dict | None
    vacuous: str | None
    floating_base_hint: str | None


class TimingsSection(TypedDict, total=False):
    """``Report.timings`` (``timings_s`` in the JSON): seconds in the implementation, Pinocchio and the diagnosis."""

    implementation: float
    pinocchio: float
    diagnosis: float


@dataclass
class Report:
    """The outcome of :func:`validate` for one robot and one implementation.

    ``quantities`` maps every API name to its :class:`QuantityResult`;
    ``errors`` keeps the per-state errors ``(samples,)`` for the plots (not in
    :meth:`to_dict`). The sections ``robot``, ``settings``, ``versions``, ``diagnostics`` and ``timings`` are
    dicts of the JSON report, typed for the renderers (:class:`RobotSection`, :class:`SettingsSection`,
    :class:`VersionsSection`, :class:`DiagnosticsSection`, :class:`TimingsSection`).
    """

    robot: RobotSection
    settings: SettingsSection
    versions: VersionsSection
    quantities: dict[str, QuantityResult]
    diagnostics: DiagnosticsSection
    passed: bool
    timings: TimingsSection = field(default_factory=lambda: TimingsSection())
    errors: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    @property
    def name(self) -> str:
        return self.robot["name"]

    @property
    def failed(self) -> list[str]:
        """Quantities over the tolerance, with non-finite output, or in error."""
        return [k for k, e in self.quantities.items() if e.status in (Status.FAILED, Status.ERROR)]

    @property
    def skipped(self) -> list[str]:
        return [k for k, e in self.quantities.items() if e.status is Status.SKIPPED]

    @property
    def checked(self) -> list[str]:
        return [k for k, e in self.quantities.items() if e.status is not Status.SKIPPED]

    def worst(self, names=None) -> tuple[str | None, float | None]:
        """The compared quantity with the largest ``max_rel_error`` (among ``names``) and that error.

        Quantities in error have no error value and are never the worst
        (see :attr:`failed`); a NaN error counts as ``inf``.
        """
        best, err = None, None
        for k, e in self.quantities.items():
            if names is not None and k not in names:
                continue
            x = e.max_rel_error
            if e.status is Status.ERROR or x is None:
                continue
            x = math.inf if math.isnan(x) else x
            if err is None or x > err:
                best, err = k, x
        return best, err

    def to_dict(self) -> dict:
        """The JSON report (schema :data:`SCHEMA`); floats are JSON-safe (see :func:`jsonable`)."""
        return jsonable({
            "schema": SCHEMA,
            "robot": self.robot,
            "settings": self.settings,
            "versions": self.versions,
            "error_measure": ERROR_MEASURE,
            "quantities": {k: e.to_dict() for k, e in self.quantities.items()},
            "diagnostics": self.diagnostics,
            "passed": self.passed,
            "timings_s": self.timings,
        })

    def __str__(self) -> str:
        k, e = self.worst()
        verdict = "PASSED" if self.passed else "FAILED " + ", ".join(self.failed)
        worst = f"; worst {k} {e:.2e}" if k is not None else ""
        return f"{self.name} ({self.robot['dof']} dof): {verdict}{worst}"


#: The reason of a result whose implementation returned ``nv + 6`` coordinates (see :func:`extra_base`; the comparison
#: writes it, :func:`phasescrew.compare.comparison.run_comparison`).
EXTRA_BASE = "the implementation adds 6 free-base coordinates"


def extra_base(result: QuantityResult) -> str | None:
    """"first" or "last" when ``result`` compared the fixed-base block of ``nv + 6`` coordinates, else ``None``."""
    reason = result.reason or ""
    if EXTRA_BASE not in reason:
        return None
    return "last" if "(last in its order)" in reason else "first"
