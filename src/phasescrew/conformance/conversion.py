"""Conversion fidelity: does a URDF -> MJCF conversion keep the dynamics, and what did it change, body by body?

:func:`check_conversion` reads the URDF and the converted MJCF with phasescrew's two readers (the URDF as
Pinocchio reads it, :func:`phasescrew.load_urdf`; the MJCF as MuJoCo's compiler does, :func:`phasescrew.load_mjcf`)
and compares them:

* **dynamics**: the mass matrix, gravity torque and inverse dynamics of both chains (phasescrew's engine,
  checked against Pinocchio on each reading separately by ``validate``/``conformance``) on the same random
  states (:func:`phasescrew.reference.draw_states` of the URDF chain, joints matched by name), with the error
  measure of :data:`phasescrew.reference.metrics.ERROR_MEASURE`: the conversion keeps the dynamics when every error is
  at most ``tolerance``;
* **per body** (each moving joint's body, at the home pose, world frame): mass, centre of mass, rotational
  inertia; a body whose MJCF inertia is its URDF inertia with the products of inertia set to zero (in the
  URDF's ``<inertial>`` frame) is named *off-diagonal inertia dropped*;
* **per file**: the precision the MJCF writes its numbers with (*numbers rounded*: ``mj_saveLastXML`` prints 6
  significant digits, a body whose changes are within what that rounding allows is named so), URDF links joined
  by fixed joints that are not MJCF bodies (*fused fixed bodies*: the same
  dynamics when their inertias are added), ``<mimic>`` joints with no ``<equality><joint>`` in the MJCF
  (*mimic coupling lost*), MJCF joints with an ``armature`` or ``damping`` the URDF does not have (*armature
  added*, *damping added*), joints only in one file.

:func:`mujoco_conversion` converts a URDF the way MuJoCo's users do: ``MjModel.from_xml_string`` (MuJoCo's URDF
compiler, mesh elements removed as the ``mujoco`` adapter does) then ``mj_saveLastXML``. ``phasescrew conformance
robot.urdf --mjcf converted.xml`` (or ``--mjcf mujoco``) runs both and writes ``conversion.json``/``.md``.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidInputError
from ..model.frames import rpy_matrix
from ..model.load import load_urdf
from ..model.record import Chain
from ..model.mjcf import read_mjcf
from ..model.mjcf_build import load_mjcf
from ..model.urdf import parse_urdf
from ..peers.mujoco_mjcf import mujoco_conversion
from ..reference.metrics import draw_states, relative_errors

__all__ = ["BodyChange", "ConversionReport", "check_conversion", "mujoco_conversion", "conversion_markdown"]


@dataclass(frozen=True)
class BodyChange:
    """One moving body: the URDF's and the MJCF's mass, and what the conversion changed."""

    joint: str
    body: str
    mass_urdf: float
    mass_mjcf: float
    mass_error: float
    com_error: float
    inertia_error: float
    changes: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"joint": self.joint, "body": self.body, "mass_urdf": self.mass_urdf, "mass_mjcf": self.mass_mjcf,
                "mass_error": self.mass_error, "com_error": self.com_error, "inertia_error": self.inertia_error,
                "changes": list(self.changes)}


@dataclass(frozen=True)
class ConversionReport:
    """The comparison of a URDF with its MJCF conversion (module docstring)."""

    urdf: str
    mjcf: str
    dynamics: dict[str, float]             # quantity -> largest relative error over the states
    tolerance: float
    bodies: tuple[BodyChange, ...]
    changes: tuple[str, ...]               # per file: fused bodies, mimic couplings lost, armature added, ...
    samples: int = 0
    notes: tuple[str, ...] = field(default=())

    @property
    def keeps_dynamics(self) -> bool:
        return all(e <= self.tolerance for e in self.dynamics.values())

    def to_dict(self) -> dict:
        return {"urdf": self.urdf, "mjcf": self.mjcf, "samples": self.samples, "tolerance": self.tolerance,
                "keeps_dynamics": self.keeps_dynamics, "dynamics": dict(self.dynamics),
                "changes": list(self.changes), "bodies": [b.to_dict() for b in self.bodies], "notes": list(self.notes)}


def _body_world(chain: Chain, j: int):
    m = float(chain.masses[j])
    c = chain.first_moments[j] / m if m > 0 else np.zeros(3)
    I_c = chain.rotational_inertias[j] - m * (float(c @ c) * np.eye(3) - np.outer(c, c))
    return m, c, I_c


def _urdf_inertials(urdf_chain: Chain) -> dict[str, np.ndarray]:
    """Each link's URDF inertia about its centre of mass in the ``<inertial>`` frame (what a converter sees)."""
    model = parse_urdf(urdf_chain.urdf_text)
    return {name: np.asarray(link.inertia, float) for name, link in model.links.items() if link.has_inertial}


def _home_frames(chain: Chain) -> dict[str, np.ndarray]:
    return {chain.link_names[j]: np.asarray(chain.joint_frames[j], float) for j in range(chain.n_joints)}


def _map_q(src: Chain, dst: Chain, q: np.ndarray) -> np.ndarray:
    out = np.zeros(q.shape[:-1] + (dst.nq,))
    for j, name in enumerate(src.joint_names):
        k = dst.index(name)
        out[..., dst.q_index[k]] = q[..., src.q_index[j]]
    return out


_DECIMAL = re.compile(r"(?<![\w.])[+-]?(\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?(?![\w.])")


def _digits(text: str) -> int:
    """The most significant digits of the decimal numbers in the attributes of an XML text."""
    best = 0
    for value in re.findall(r'="([^"]*)"', text):
        for m in _DECIMAL.finditer(value):
            mantissa = m.group(1).replace(".", "").lstrip("0")
            best = max(best, len(mantissa.rstrip("0")) if "." in m.group(1) else len(mantissa))
    return best


def check_conversion(urdf, mjcf, *, samples: int = 50, seed: int = 0, tolerance: float = 1e-9) -> ConversionReport:
    """Compare a URDF (a path, text or a :class:`~phasescrew.Chain` loaded from URDF) with its MJCF conversion
    (a path) (module docstring). Raises :class:`~phasescrew.errors.InvalidInputError` when the URDF has joints
    other than revolute, continuous and prismatic (a free base or planar joint has no counterpart to match).
    The steps: what the conversion changed in the structure (:func:`_structure`), body by body
    (:func:`_bodies`), and in the dynamics (:func:`_dynamics`)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        u = urdf if isinstance(urdf, Chain) else load_urdf(urdf)
        m = load_mjcf(mjcf)
    if not u.is_one_dof:
        raise InvalidInputError(f"robot {u.name!r}: the conversion check matches 1-DoF joints by name only")
    reading, model = read_mjcf(mjcf), parse_urdf(u.urdf_text)
    changes: list[str] = []
    notes: list[str] = []
    digits_m = _structure(u, m, model, reading, changes, notes)
    body_rows = _bodies(u, m, model, float(tolerance), digits_m)
    dynamics: dict[str, float] = {}
    if set(u.joint_names) <= set(m.joint_names) and set(m.joint_names) <= set(u.joint_names):
        dynamics = _dynamics(u, m, samples, seed)
    else:
        notes.append("no dynamics compared: the joints differ")
    return ConversionReport(str(u.source), str(mjcf), dynamics, float(tolerance), tuple(body_rows), tuple(changes),
                            int(samples), tuple(notes))


def _structure(u: Chain, m: Chain, model, reading, changes: list[str], notes: list[str]) -> int:
    """What the conversion changed in the structure (joints, mimic coupling, fused bodies, rounded numbers, added
    armature and damping), appended to ``changes`` and ``notes``; returns the MJCF's significant digits."""
    only_u = [n for n in u.joint_names if n not in m.joint_names]
    only_m = [n for n in m.joint_names if n not in u.joint_names]
    if only_u:
        changes.append(f"joints not in the MJCF: {', '.join(only_u)}")
    if only_m:
        changes.append(f"joints only in the MJCF: {', '.join(only_m)}")
    mimics = [j.name for j in model.joints.values() if j.mimic and j.mimic in model.joints]
    coupled = {e.joint1 for e in reading.equalities if e.active and e.joint2}
    lost = [n for n in mimics if n not in coupled]
    if lost:
        changes.append(f"mimic coupling lost: {', '.join(lost)} (no <equality><joint> in the MJCF)")
    kept = [n for n in mimics if n in coupled]
    if kept:
        notes.append(f"mimic joints as MJCF joint equalities (constraints; both joints stay degrees of freedom): "
                     f"{', '.join(kept)}")
    bodies_m = {b.name for b in reading.bodies}
    fused = [name for name in model.links if name not in bodies_m and name != model.root]
    if fused:
        changes.append(f"fused fixed bodies (URDF links that are no MJCF body): {', '.join(fused)}")
    digits_m, digits_u = _digits(reading.document.text), _digits(u.urdf_text)
    if digits_m < 17:          # fewer digits than a double needs: the derived numbers (principal axes and moments a
        changes.append(        # converter computes) are rounded too
            f"numbers rounded: the MJCF writes at most {digits_m} significant digits (the URDF up to "
            f"{digits_u}; mj_saveLastXML prints 6, also for the principal axes and moments it derives): "
            f"masses, inertias and frames change by up to {0.5 * 10.0 ** (1 - digits_m):.0e} relative")
    for what, arr in (("armature", m.model_armature), ("damping", m.damping)):
        added = [f"{n} {a:g}" for n, a in zip(m.joint_names, arr) if a > 0]
        if added:
            changes.append(f"{what} added: {', '.join(added)}")
    return digits_m


def _bodies(u: Chain, m: Chain, model, tolerance: float, digits_m: int) -> list[BodyChange]:
    """Each moving body both files have: its mass, centre of mass and inertia, and why they differ."""
    rounded = digits_m < 17
    inertials = _urdf_inertials(u)
    frames = _home_frames(u)
    urdf_links = {j.child: j for j in model.joints.values()}
    body_rows = []
    extent = max([1e-3] + [float(np.linalg.norm(f[:3, 3])) for f in frames.values()])
    for name in (n for n in u.joint_names if n in m.joint_names):
        ju, jm = u.index(name), m.index(name)
        mu, cu, Iu = _body_world(u, ju)
        mm, cm, Im = _body_world(m, jm)
        scale = max(float(np.max(np.abs(Iu))), 1e-300)
        e_m = abs(mm - mu) / mu if mu > 0 else float(mm != 0)
        e_c, e_I = float(np.max(np.abs(cm - cu))) / extent, float(np.max(np.abs(Im - Iu))) / scale
        why = []
        link = u.link_names[ju]
        if e_I > tolerance and link in inertials and link in urdf_links:
            lk = model.links[link]
            R = frames[link][:3, :3] @ rpy_matrix(lk.com_rpy)
            I = inertials[link]
            if np.any(np.abs(I - np.diag(np.diag(I))) > 0):
                dropped = R @ np.diag(np.diag(I)) @ R.T
                if float(np.max(np.abs(Im - dropped))) / scale <= max(1e3 * tolerance, 1e-6):
                    why.append("off-diagonal inertia dropped")
        bound = 10.0 ** (1 - digits_m) * 10          # what rounding to that many digits can do, with margin
        if rounded and max(e_m, e_c, e_I) <= bound and not why:
            if max(e_m, e_c, e_I) > tolerance:
                why.append("rounding of the written numbers")
        else:
            if e_m > tolerance:
                why.append(f"mass {mu:.9g} -> {mm:.9g}")
            if e_c > tolerance:
                why.append(f"centre of mass moved by {e_c * extent:.2e} m")
            if e_I > tolerance and not why:
                why.append(f"inertia changed by {e_I:.1e} (relative)")
        body_rows.append(BodyChange(name, link, mu, mm, e_m, e_c, e_I, tuple(why)))
    return body_rows


def _dynamics(u: Chain, m: Chain, samples: int, seed: int) -> dict[str, float]:
    """The largest relative errors of M, g and tau between the two, by the engine, on ``samples`` states."""
    from .. import engine
    dynamics: dict[str, float] = {}
    st = draw_states(u, samples, seed)
    qm = _map_q(u, m, st["q"])
    perm = [m.index(n) for n in u.joint_names]
    Mu, Mm = engine.mass_matrix(u, st["q"]), engine.mass_matrix(m, qm)[..., perm, :][..., :, perm]
    floor = float(np.max(np.abs(Mu)))
    dynamics["mass_matrix"] = float(np.max(relative_errors(Mm, Mu)[0]))
    gu, gm = engine.gravity_torque(u, st["q"]), engine.gravity_torque(m, qm)[..., perm]
    dynamics["gravity_torque"] = float(np.max(relative_errors(gm, gu, floor)[0]))
    vm, am = st["v"][..., np.argsort(perm)], st["a"][..., np.argsort(perm)]
    tu = engine.inverse_dynamics(u, st["q"], st["v"], st["a"])
    tm = engine.inverse_dynamics(m, qm, vm, am)[..., perm]
    dynamics["inverse_dynamics"] = float(np.max(relative_errors(tm, tu, floor)[0]))
    return dynamics


def conversion_markdown(r: ConversionReport) -> str:
    """The report as Markdown: the verdict, the per-file changes, the per-body table."""
    verdict = "keeps the dynamics" if r.keeps_dynamics else "changes the dynamics"
    dyn = ", ".join(f"{k} {v:.1e}" for k, v in r.dynamics.items()) or "not compared"
    lines = [f"## Conversion `{r.urdf}` -> `{r.mjcf}`: {verdict}", "",
             f"Largest relative errors over {r.samples} states (tolerance {r.tolerance:g}): {dyn}.", ""]
    if r.changes:
        lines += ["What the conversion changed:", ""] + [f"- {c}" for c in r.changes] + [""]
    lines += ["| joint | body | mass URDF | mass MJCF | mass | COM | inertia | changed |", "|---|---|---|---|---|---|---|---|"]
    for b in r.bodies:
        lines.append(f"| `{b.joint}` | `{b.body}` | {b.mass_urdf:.6g} | {b.mass_mjcf:.6g} | {b.mass_error:.1e} | "
                     f"{b.com_error:.1e} | {b.inertia_error:.1e} | {'; '.join(b.changes) or '-'} |")
    lines += [""] + [f"Note: {n}" for n in r.notes]
    return "\n".join(lines) + "\n"
