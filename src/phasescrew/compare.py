"""The harness: check a dynamics implementation against Pinocchio on random states.

:func:`validate` draws ``samples`` states from ``seed``
(:func:`phasescrew.metrics.draw_states`: ``q`` uniform in ``[-pi, pi]``,
``v, a, tau`` standard normal, ``(samples, dof)``), evaluates every quantity
the implementation provides and Pinocchio's value of it
(:meth:`phasescrew.reference.PinocchioReference.evaluate`), and summarises
the error (:data:`ERROR_MEASURE`) in a :class:`Report`.

Implementation protocol
-----------------------
Any object (a module, a class instance, a ``types.SimpleNamespace``) whose
attributes carry some of the names of :data:`QUANTITIES`; each is called as
phasescrew's own function of that name, batched over the states::

    mass_matrix(chain, q)             -> (B, dof, dof)   M(q), eqs. 34-35
    gravity_torque(chain, q)          -> (B, dof)        g(q), eqs. 40-41
    coriolis_matrix(chain, q, v)      -> (B, dof, dof)   C with dM/dt = C + C^T
    inverse_dynamics(chain, q, v, a)  -> (B, dof)        tau, eq. 41
    kinetic_energy(chain, q, v)       -> (B,)            eq. 35
    potential_energy(chain, q)        -> (B,)            eq. 36, E_p = -sum m g.c (Pinocchio's zero)
    momentum(chain, q, v)             -> (B, dof)        p = M v, eq. A4
    momentum_rate(chain, q, p, tau)   -> (B, dof)        eq. 48
    dH_dq(chain, q, p)                -> (B, dof)        eq. 47
    dH_dp(chain, q, p)                -> (B, dof)        eqs. 43, 46
    hamiltonian(chain, q, p)          -> (B,)            eq. 42
    space_jacobian(chain, q)          -> (B, 6, dof)     (w; v) columns at the world origin

``chain`` is a :class:`~phasescrew.Chain` (``chain.urdf_text`` and
``chain.joint_names`` are what another library needs to build its own
model); every axis of size ``dof`` follows ``chain.joint_names``;
continuous joints take an angle. An implementation whose functions take
one state at a time sets the attribute ``batched = False``; they are then
called per state with ``(dof,)`` arrays. Missing names are reported as
skipped; a function that raises, or returns the wrong shape, fails with
the message.

The momentum-side inputs are ``p = M_ref v`` with Pinocchio's ``M``, so that
``dH_dp`` is compared with ``M_ref^-1 p``, ``dH_dq`` with
``g - C(q, v_p)^T v_p`` and ``hamiltonian`` with ``E_k(q, v_p) + E_p(q)``,
all Pinocchio's at ``v_p = M_ref^-1 p``. These four solve ``M v = p``, so
their error is bounded by about ``cond(M) eps`` for any implementation; each
report gives the largest ``cond(M)`` over its states.
"""

from __future__ import annotations

import importlib
import math
import os
import platform
import time
import types
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._io import atomic_write_text
from .chain import Chain, load_robot, load_urdf, robot_names
from .metrics import draw_states, natural_floor, relative_errors, summarize
from .reference import ALL_QUANTITIES, PinocchioReference, pinocchio_version

__all__ = ["validate", "Report", "resolve_robot", "load_implementation", "QUANTITIES", "HAMILTONIAN",
           "DEFAULT_ROBOTS", "SCHEMA", "ERROR_MEASURE", "jsonable"]

SCHEMA = "phasescrew.validate/1"

#: The API names compared, in report order.
QUANTITIES = ALL_QUANTITIES

#: The quantities that solve ``M v = p`` (skipped when M is singular).
HAMILTONIAN = ("momentum_rate", "dH_dq", "dH_dp", "hamiltonian")

#: Arguments of each quantity (see the module docstring).
ARGUMENTS = {
    "mass_matrix": ("q",), "gravity_torque": ("q",), "coriolis_matrix": ("q", "v"),
    "inverse_dynamics": ("q", "v", "a"), "kinetic_energy": ("q", "v"), "potential_energy": ("q",),
    "momentum": ("q", "v"), "momentum_rate": ("q", "p", "tau"), "dH_dq": ("q", "p"), "dH_dp": ("q", "p"),
    "hamiltonian": ("q", "p"), "space_jacobian": ("q",),
}

#: The robots ``phasescrew validate`` checks when given none: the paper's arms and the
#: fixed-base arms of example-robot-data (no humanoids, quadrupeds, hands or flying bases).
DEFAULT_ROBOTS = (
    "paper_1dof", "paper_2dof", "double_pendulum", "finger_edu", "kinova", "panda", "so100", "so101",
    "talos_left_arm", "ur3", "ur5", "ur10", "xarm7", "z1",
)

ERROR_MEASURE = (
    "per state s: e_s = max_k |ours_s,k - ref_s,k| / D with D = max(max_{s,k} |ref_s,k|, floor), "
    "the largest absolute deviation in that state divided by the largest |ref| of the quantity over all "
    "states; floor = max|M_ref| (kg m^2) for quantities in torque, momentum or energy units, 1 for dH_dp "
    "(velocity) and space_jacobian (only matters when a quantity vanishes by symmetry); per quantity: "
    "max, median and 99th percentile of e_s over the states; passed = max <= tolerance; "
    "ref = Pinocchio; non-finite floats are written as the strings \"inf\", \"-inf\", \"nan\""
)

_EPS = float(np.finfo(float).eps)


# --------------------------------------------------------------------------- inputs

def resolve_robot(robot, *, strict: bool = False) -> Chain:
    """A :class:`Chain` from a Chain, a robot name, a URDF path or URDF text.

    A string starting with ``<`` is URDF text; an existing file, or a string
    ending in ``.urdf``/``.xml`` that is not a robot name, is a path (a missing
    file raises :class:`~phasescrew.URDFError`); anything else is a name for
    :func:`~phasescrew.load_robot`. ``strict`` is passed to the loader
    (ignored for a Chain).
    """
    if isinstance(robot, Chain):
        return robot
    if isinstance(robot, os.PathLike):
        return load_urdf(Path(robot), strict=strict)
    if not isinstance(robot, str):
        raise TypeError(f"robot must be a Chain, a robot name, a URDF path or URDF text, got {type(robot).__name__}")
    text = robot.strip()
    if text.startswith("<"):
        return load_urdf(robot, strict=strict)
    if text in robot_names():
        return load_robot(text, strict=strict)
    if os.path.isfile(text) or text.lower().endswith((".urdf", ".xml")):
        return load_urdf(Path(text), strict=strict)
    return load_robot(text, strict=strict)


def load_implementation(spec: str):
    """Import ``"package.module"`` or ``"package.module:attribute"`` (a class is instantiated)."""
    module_name, _, attr = spec.partition(":")
    try:
        obj = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"implementation {spec!r}: cannot import {module_name!r}: {exc}") from None
    for part in filter(None, attr.split(".")):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ValueError(f"implementation {spec!r}: {module_name!r} has no attribute {attr!r}") from None
    if isinstance(obj, type):
        obj = obj()
    return obj


def _implementation_label(impl) -> str:
    if isinstance(impl, types.ModuleType):
        return impl.__name__
    cls = type(impl)
    return f"{cls.__module__}.{cls.__qualname__}"


# --------------------------------------------------------------------------- JSON safety

def jsonable(x):
    """``x`` with numpy arrays/scalars as lists/floats and non-finite floats as ``"inf"``, ``"-inf"``, ``"nan"``."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        f = float(x)
        if math.isfinite(f):
            return f
        return "nan" if math.isnan(f) else ("inf" if f > 0 else "-inf")
    return x


# --------------------------------------------------------------------------- the report

@dataclass
class Report:
    """The outcome of :func:`validate` for one robot and one implementation.

    ``quantities`` maps every API name to its entry: ``status`` (``"passed"``,
    ``"failed"``, ``"error"`` (the function raised or returned a wrong shape)
    or ``"skipped"``), ``passed`` (``None`` when skipped), ``max_rel_error``,
    ``median_rel_error``, ``p99_rel_error``, ``scale`` (the denominator D),
    ``worst_state`` (``index``, ``q, v, a, tau, p`` and the values ``ours``,
    ``ref`` there) and ``reason`` for skipped or erroneous ones.
    ``errors`` keeps the per-state errors ``(samples,)`` for the plots
    (not in :meth:`to_dict`).
    """

    robot: dict
    settings: dict
    versions: dict
    quantities: dict
    diagnostics: dict
    passed: bool
    timings: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict, repr=False)

    @property
    def name(self) -> str:
        return self.robot["name"]

    @property
    def failed(self) -> list[str]:
        """Quantities over the tolerance or in error."""
        return [k for k, e in self.quantities.items() if e["status"] in ("failed", "error")]

    @property
    def skipped(self) -> list[str]:
        return [k for k, e in self.quantities.items() if e["status"] == "skipped"]

    @property
    def checked(self) -> list[str]:
        return [k for k, e in self.quantities.items() if e["status"] != "skipped"]

    def worst(self, names=None) -> tuple[str | None, float | None]:
        """The quantity with the largest ``max_rel_error`` (among ``names``) and that error."""
        best, err = None, None
        for k, e in self.quantities.items():
            if names is not None and k not in names:
                continue
            if e["status"] == "error":
                return k, math.inf
            x = e.get("max_rel_error")
            if x is not None and (err is None or x > err):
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
            "quantities": self.quantities,
            "diagnostics": self.diagnostics,
            "passed": self.passed,
            "timings_s": self.timings,
        })

    def write(self, out_dir, stem: str | None = None) -> dict[str, Path]:
        """Write ``<stem>.json``, ``.md`` and ``.html`` into ``out_dir`` (atomically); return the paths.

        ``stem`` defaults to the robot name with ``/`` replaced by ``__``.
        """
        from . import report as _report
        stem = stem or file_stem(self.name)
        out = Path(out_dir)
        paths = {"json": out / f"{stem}.json", "md": out / f"{stem}.md", "html": out / f"{stem}.html"}
        texts = {"json": _report.to_json(self), "md": _report.to_markdown(self), "html": _report.to_html(self)}
        for key, path in paths.items():           # everything rendered before the first file is written
            atomic_write_text(path, texts[key])
        return paths

    def __str__(self) -> str:
        k, e = self.worst()
        verdict = "PASSED" if self.passed else "FAILED " + ", ".join(self.failed)
        worst = f"; worst {k} {e:.2e}" if k is not None else ""
        return f"{self.name} ({self.robot['dof']} dof): {verdict}{worst}"


def file_stem(name: str) -> str:
    """A file-safe stem for a robot name: ``/`` becomes ``__``, other unsafe characters ``_``."""
    name = name.replace("/", "__").replace("\\", "__")
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name).lstrip(".") or "robot"


# --------------------------------------------------------------------------- validation

def _call(fn, chain, args, batched: bool):
    if batched:
        return np.asarray(fn(chain, *args), dtype=float)
    rows = [np.asarray(fn(chain, *(x[s] for x in args)), dtype=float) for s in range(args[0].shape[0])]
    return np.stack(rows)


def _expected_shape(quantity: str, B: int, n: int) -> tuple[int, ...]:
    if quantity in ("mass_matrix", "coriolis_matrix"):
        return (B, n, n)
    if quantity in ("kinetic_energy", "potential_energy", "hamiltonian"):
        return (B,)
    if quantity == "space_jacobian":
        return (B, 6, n)
    return (B, n)


def _exception_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: " + " ".join(str(exc).split())


def _loader_notes(chain: Chain) -> list[str]:
    """What Pinocchio did with a file our loader warned about (``phasescrew.loader_notes``, if present)."""
    if not chain.diagnostics:
        return []
    try:
        from . import loader_notes
    except ImportError:
        return []
    try:
        return [str(n) for n in loader_notes.pinocchio_notes(chain.source, text=chain.urdf_text or None)]
    except Exception as exc:  # noqa: BLE001 - a note must never break a report
        return [f"could not tell what Pinocchio did with this file ({_exception_text(exc)})"]


def validate(robot, *, samples: int = 1000, seed: int = 0, tolerance: float = 1e-9, implementation=None,
             strict: bool = False, quantities=None) -> Report:
    """Compare ``implementation`` with Pinocchio on ``samples`` random states of ``robot``.

    ``robot``: a :class:`~phasescrew.Chain`, a robot name, a URDF path or URDF
    text (see :func:`resolve_robot`; ``strict`` goes to the loader).
    ``implementation``: an object following the protocol of this module's
    docstring; ``None`` is phasescrew's engine (:mod:`phasescrew.dynamics`).
    ``quantities``: restrict the check to these API names (default: all that
    the implementation provides). The error measure is :data:`ERROR_MEASURE`;
    a quantity passes when its largest per-state error is ``<= tolerance``.
    The same arguments give the same ``robot`` and ``quantities``, bit for bit.
    """
    samples, seed, tolerance = int(samples), int(seed), float(tolerance)
    if samples < 1:
        raise ValueError(f"samples must be at least 1, got {samples}")
    if not (tolerance >= 0.0 and math.isfinite(tolerance)):
        raise ValueError(f"tolerance must be a finite number >= 0, got {tolerance}")
    chain = resolve_robot(robot, strict=strict)
    if chain.dof == 0:
        raise ValueError(f"robot {chain.name!r} has no moving joint: nothing to validate")
    if implementation is None:
        from . import dynamics as implementation
    label = _implementation_label(implementation)
    wanted = QUANTITIES if quantities is None else tuple(quantities)
    unknown = [k for k in wanted if k not in QUANTITIES]
    if unknown:
        raise ValueError(f"unknown quantities {unknown}; known: {', '.join(QUANTITIES)}")
    provided = [k for k in wanted if callable(getattr(implementation, k, None))]
    if not provided:
        raise ValueError(f"implementation {label} provides none of {', '.join(wanted)}")
    batched = bool(getattr(implementation, "batched", True))

    skipped: dict[str, str] = {}
    for k in QUANTITIES:
        if k not in wanted:
            skipped[k] = "not requested"
        elif k not in provided:
            skipped[k] = f"the implementation has no {k}"
    notes: list[str] = []
    if chain.singular_joints:
        note = (f"the mass matrix is singular: the subtree of joint(s) {', '.join(chain.singular_joints)} "
                "carries no mass, so p = M v does not determine v; dH_dp, dH_dq, momentum_rate and "
                "hamiltonian are skipped")
        notes.append(note)
        for k in HAMILTONIAN:
            skipped.setdefault(k, "the mass matrix is singular (massless subtree of "
                                  f"{', '.join(chain.singular_joints)})")
    todo = [k for k in QUANTITIES if k not in skipped]

    st = draw_states(chain.dof, samples, seed)
    t0 = time.perf_counter()
    ref_model = PinocchioReference(chain)
    try:
        ref = ref_model.evaluate(st["q"], st["v"], st["a"], st["tau"], todo)
    except np.linalg.LinAlgError:
        for k in HAMILTONIAN:
            if k in todo:
                skipped[k] = "Pinocchio's mass matrix is numerically singular at some state"
        notes.append("Pinocchio's mass matrix is numerically singular at some state: the Hamiltonian "
                     "quantities are skipped")
        todo = [k for k in todo if k not in skipped]
        ref = ref_model.evaluate(st["q"], st["v"], st["a"], st["tau"], todo)
    t_ref = time.perf_counter() - t0
    M_ref = ref["mass_matrix"]
    mass_scale = float(np.max(np.abs(M_ref)))
    inputs = {"q": st["q"], "v": st["v"], "a": st["a"], "tau": st["tau"], "p": ref["p"]}

    eig = np.abs(np.linalg.eigvalsh(M_ref))          # M is symmetric: cond_2 = max|lambda| / min|lambda|
    lo, hi = eig.min(axis=-1), eig.max(axis=-1)
    cond = np.where(lo > 0, hi / np.where(lo > 0, lo, 1.0), np.inf)
    max_cond = float(np.max(cond))
    bound = max_cond * _EPS
    cond_note = (f"largest condition number of Pinocchio's M over the states: {max_cond:.3g}; dH_dp, dH_dq, "
                 f"momentum_rate and hamiltonian solve M v = p, so their errors are bounded by about "
                 f"cond(M) eps = {bound:.1e} for any implementation, Pinocchio's included")
    if chain.singular_joints:
        cond_note = f"largest condition number of Pinocchio's M over the states: {max_cond:.3g} (M is singular)"
    elif bound > tolerance:
        cond_note += (f"; this exceeds the tolerance {tolerance:g}, so those quantities may fail here "
                      "from the conditioning of M alone")
    notes.append(cond_note)

    results: dict[str, dict] = {}
    errors: dict[str, np.ndarray] = {}
    t_ours = 0.0
    for k in QUANTITIES:
        if k in skipped:
            results[k] = {"status": "skipped", "passed": None, "reason": skipped[k]}
            continue
        args = tuple(inputs[a] for a in ARGUMENTS[k])
        expected = _expected_shape(k, samples, chain.dof)
        t1 = time.perf_counter()
        try:
            ours = _call(getattr(implementation, k), chain, args, batched)
            if ours.shape != expected:
                raise ValueError(f"returned shape {ours.shape}, expected {expected}")
        except Exception as exc:  # noqa: BLE001 - the implementation's failure is a result, not a crash
            t_ours += time.perf_counter() - t1
            results[k] = {"status": "error", "passed": False, "reason": _exception_text(exc),
                          "max_rel_error": None, "median_rel_error": None, "p99_rel_error": None,
                          "scale": None, "worst_state": None}
            continue
        t_ours += time.perf_counter() - t1
        err, denom = relative_errors(ours, ref[k], natural_floor(k, mass_scale))
        with np.errstate(invalid="ignore"):          # percentiles of inf errors (NaN output) are nan
            s = summarize(err, tolerance)
        w = s["worst_index"]
        worst = {"index": w}
        worst.update({name: inputs[name][w] for name in ("q", "v", "a", "tau", "p")})
        worst["ours"] = ours[w]
        worst["ref"] = ref[k][w]
        results[k] = {"status": "passed" if s["passed"] else "failed", "passed": s["passed"],
                      "max_rel_error": s["max_rel_error"], "median_rel_error": s["median_rel_error"],
                      "p99_rel_error": s["p99_rel_error"], "scale": denom, "worst_state": worst}
        errors[k] = err

    checked = [e for e in results.values() if e["status"] != "skipped"]
    passed = all(e["passed"] for e in checked)
    from . import __version__
    return Report(
        robot={"name": chain.name, "source": str(chain.source), "sha256": chain.urdf_sha256,
               "dof": chain.dof, "joint_names": list(chain.joint_names)},
        settings={"samples": samples, "seed": seed, "tolerance": tolerance, "strict": bool(strict),
                  "implementation": label, "quantities": list(wanted)},
        versions={"phasescrew": __version__, "pinocchio": pinocchio_version(), "numpy": np.__version__,
                  "python": platform.python_version()},
        quantities=jsonable(results),
        diagnostics={"loader_warnings": list(chain.diagnostics), "pinocchio_notes": _loader_notes(chain),
                     "notes": notes, "max_condition_number": max_cond,
                     "singular_joints": list(chain.singular_joints)},
        passed=bool(passed),
        timings={"implementation": t_ours, "pinocchio": t_ref},
        errors=errors,
    )
