"""Masses and inertias of an MJCF model's bodies, as MuJoCo's compiler computes them.

:func:`compile_inertias` fills each :class:`~.mjcf.MJCFBody`'s ``mass``, ``com`` and ``inertia`` (about the
centre of mass, body frame), following ``mjCGeom::Compile``, ``GetVolume``, ``SetInertia``,
``mjCBody::Compile``, ``InertiaFromGeom``, ``mjCModel::CheckBodyMassInertia`` (``src/user/user_objects.cc``,
``user_model.cc``) and ``mj_setTotalmass`` (``src/engine/engine_support.c``):

Geoms (when a body infers its inertia from them)
    ``fromto`` sets the frame (the midpoint; z along ``from - to``, MuJoCo's ``mjuu_z2quat`` of that vector)
    and the length (``size[1]``, for boxes and ellipsoids ``size = (size[0], size[0], half length)``). Mass:
    ``mass`` if given (``0`` gives a massless geom, and a shape of volume below ``mjEPS`` keeps zero),
    else ``density`` (1000) times the volume, or the area with ``shellinertia``. Principal moments
    (geom frame) of the solid or shell sphere, capsule (a cylinder and two hemispheres), cylinder (with
    two disks for the shell), ellipsoid (the shell from two ellipsoids ``1e-6`` apart, MuJoCo's
    approximation, as its Thomsen area) and box (six plates for the shell); a ``mesh`` geom's from
    :mod:`.mjcf_mesh`. Sizes that the type needs must be positive; a plane in a moving body is an error.
Bodies (``inertiafromgeom``)
    ``true``: from the geoms whatever ``<inertial>`` says; ``auto`` (default): from the geoms when there is
    no ``<inertial>``; ``false``: never. Only geoms whose ``group`` is in ``inertiagrouprange`` (``0 5``)
    and whose mass exceeds ``mjEPS`` count: one geom gives its own frame and moments, several their total
    mass, centre of mass and summed inertia (parallel-axis), whose principal decomposition must have
    moments of at least ``mjEPS``. A body with neither keeps MuJoCo's placeholder frame (its ``pos``,
    expressed in its own frame: the compiler's quirk, which matters only with ``boundmass``).
Bounds and checks
    ``mass = max(mass, boundmass)``, each principal moment ``max(., boundinertia)``; negative values are an
    error; moments that break ``A + B >= C`` (exactly, no tolerance) are averaged with ``balanceinertia``,
    else an error. A body with joints needs mass and every moment of at least ``mjMINVAL`` (``1e-15``), or a
    body welded below it that has them (``mass and inertia of moving bodies must be larger than mjMINVAL``).
``settotalmass``
    Last, every body's mass and inertia are scaled by ``max(mjMINVAL, M / max(mjMINVAL, total))``, the total
    over the compiled bodies (with ``fusestatic``, bodies welded to the world are dropped from the model and
    from the total).
``alignfree``
    A body with only a free joint and no child bodies, under ``alignfree="true"`` (or its joint's
    ``align="true"``), gets its frame moved to its inertial frame (``aligned``): the free joint's ``q`` is
    then the pose of the centre of mass and the principal axes, as in MuJoCo.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ..errors import MJCFError, MJCFUnsupportedError
from .mjcf import MJCFBody, MJCFGeom, MJCFModel
from .mjcf_frames import MJ_EPS, MJ_MINVAL, accumulate, frame_to_quat, normalized, quat_mul, quat_to_matrix, z_to_quat
from .mjcf_mesh import mesh_inertia, read_mesh_file

__all__ = ["compile_inertias", "geom_volume", "geom_moments", "SIZES_NEEDED", "ReadingVariant", "MUJOCO"]

#: How many size numbers each geom type needs (MuJoCo's ``mjGEOMINFO``).
SIZES_NEEDED = {"plane": 3, "hfield": 0, "sphere": 1, "capsule": 2, "ellipsoid": 3, "cylinder": 2, "box": 3,
                "mesh": 0, "sdf": 0}


def geom_volume(gtype: str, size: np.ndarray, shell: bool) -> float:
    """The volume (``shell``: the area) of a primitive geom (``mjCGeom::GetVolume``)."""
    pi = math.pi
    if gtype == "sphere":
        r = size[0]
        return 4 * pi * r * r if shell else 4 * pi * r * r * r / 3
    if gtype == "capsule":
        h, r = 2 * size[1], size[0]
        return 4 * pi * r * r + 2 * pi * r * h if shell else pi * (r * r * h + 4 * r * r * r / 3)
    if gtype == "cylinder":
        h, r = 2 * size[1], size[0]
        return 2 * pi * r * r + 2 * pi * r * h if shell else pi * r * r * h
    if gtype == "ellipsoid":
        if shell:
            p = 1.6075
            t = (size[0] * size[1]) ** p + (size[1] * size[2]) ** p + (size[2] * size[0]) ** p
            return 4 * pi * (t / 3) ** (1 / p)
        return 4 * pi * size[0] * size[1] * size[2] / 3
    if gtype in ("box", "hfield"):
        if shell:
            return 8 * (size[0] * size[1] + size[1] * size[2] + size[2] * size[0])
        return size[0] * size[1] * size[2] * 8
    return 0.0


def geom_moments(gtype: str, size: np.ndarray, shell: bool, mass: float) -> np.ndarray:
    """The principal moments of inertia ``(3,)`` of a primitive geom of ``mass`` (``mjCGeom::SetInertia``)."""
    m = mass
    if gtype == "sphere":
        return np.full(3, 2 * m * size[0] ** 2 / (3 if shell else 5))
    if gtype == "capsule":
        hh, h, r = size[1], 2 * size[1], size[0]
        if not shell:
            ms = m * 4 * r / (4 * r + 3 * h)
            mc = m - ms
            ix = mc * (3 * r * r + h * h) / 12
            iz = mc * r * r / 2
            si = 2 * ms * r * r / 5
            ix += si + ms * h * (3 * r + 2 * h) / 8
            return np.array([ix, ix, iz + si])
        a_s, a_c = 4 * math.pi * r * r, 2 * math.pi * r * h
        ms = m * a_s / (a_s + a_c)
        mc = m - ms
        ix = mc * (6 * r * r + h * h) / 12
        iz = mc * r * r
        si = 2 * ms * r * r / 3
        hs_com = r / 2
        hs_pos = hh + hs_com
        ix += si + ms * (hs_pos * hs_pos - hs_com * hs_com)
        return np.array([ix, ix, iz + si])
    if gtype == "cylinder":
        hh, h, r = size[1], 2 * size[1], size[0]
        if not shell:
            ix = m * (3 * r * r + h * h) / 12
            return np.array([ix, ix, m * r * r / 2])
        a_d, a_c = math.pi * r * r, 2 * math.pi * r * h
        md = m * a_d / (2 * a_d + a_c)
        mc = m - 2 * md
        ix = mc * (6 * r * r + h * h) / 12
        iz = mc * r * r
        idx = md * r * r / 4 + md * hh * hh
        idz = md * r * r / 2
        return np.array([ix + 2 * idx, ix + 2 * idx, iz + 2 * idz])
    if gtype == "ellipsoid":
        s0, s1, s2 = size[0] ** 2, size[1] ** 2, size[2] ** 2
        if not shell:
            return np.array([m * (s1 + s2) / 5, m * (s0 + s2) / 5, m * (s0 + s1) / 5])
        eps = 1e-6
        va = 4 * math.pi * size[0] * size[1] * size[2] / 3
        ae, be, ce = size[0] + eps, size[1] + eps, size[2] + eps
        vb = 4 * math.pi * ae * be * ce / 3
        density = m / (vb - va)
        ma, mb = va * density, vb * density
        ia = np.array([ma * (s1 + s2) / 5, ma * (s0 + s2) / 5, ma * (s0 + s1) / 5])
        ib = np.array([mb * (be * be + ce * ce) / 5, mb * (ae * ae + ce * ce) / 5, mb * (ae * ae + be * be) / 5])
        return ib - ia
    if gtype in ("box", "hfield"):
        s0, s1, s2 = size[0] ** 2, size[1] ** 2, size[2] ** 2
        if not shell:
            return np.array([m * (s1 + s2) / 3, m * (s0 + s2) / 3, m * (s0 + s1) / 3])
        lx, ly, lz = 2 * size[0], 2 * size[1], 2 * size[2]
        a0, a1, a2 = lx * ly, ly * lz, lz * lx
        at = 2 * (a0 + a1 + a2)
        m0, m1, m2 = m * a0 / at, m * a1 / at, m * a2 / at
        ix0, iy0, iz0 = m0 * ly * ly / 12, m0 * lx * lx / 12, m0 * (lx * lx + ly * ly) / 12
        ix1, iy1, iz1 = m1 * (ly * ly + lz * lz) / 12, m1 * lz * lz / 12, m1 * ly * ly / 12
        ix2, iy2, iz2 = m2 * lz * lz / 12, m2 * (lx * lx + lz * lz) / 12, m2 * lx * lx / 12
        return np.array([2 * (m0 * s2 + m2 * s1 + ix0 + ix1 + ix2), 2 * (m0 * s2 + m1 * s0 + iy0 + iy1 + iy2),
                         2 * (m1 * s0 + m2 * s1 + iz0 + iz1 + iz2)])
    return np.zeros(3)


@dataclass(frozen=True)
class ReadingVariant:
    """Choices another MJCF reader makes where MuJoCo's compiler does otherwise (all ``True``: MuJoCo's reading).

    Not MJCF semantics: the hypotheses by which the diagnosis explains another reader's masses
    (:mod:`phasescrew.peers.pinocchio_mjcf`). ``settotalmass``: the compiler's total mass is applied;
    ``class_geom_mass``: a geom's ``mass`` set by its default class counts (else its density does);
    ``visual_geom_mass``: geoms with ``contype = conaffinity = 0`` carry mass; ``mesh_inertia``: a mesh geom
    has its mesh's mass and inertia (else 1 kg and a unit inertia at its frame, whatever its ``mass``).
    """

    settotalmass: bool = True
    class_geom_mass: bool = True
    visual_geom_mass: bool = True
    mesh_inertia: bool = True

    def changed(self) -> tuple[str, ...]:
        """The names of the choices that differ from MuJoCo's."""
        return tuple(f.name for f in fields(self) if not getattr(self, f.name))


MUJOCO = ReadingVariant()


class _Compiler:
    def __init__(self, model: MJCFModel, variant: ReadingVariant = MUJOCO) -> None:
        self.model = model
        self.doc = model.document
        self.c = model.compiler
        self.variant = variant
        self._mesh_cache: dict[str, object] = {}

    def mesh(self, g: MJCFGeom):
        if g.mesh not in self.model.meshes:
            raise self.doc.error(f"unknown mesh {g.mesh!r}", g.element)
        if g.mesh in self._mesh_cache:
            return self._mesh_cache[g.mesh]
        m = self.model.meshes[g.mesh]

        def error(reason, kind=MJCFError):
            return self.doc.error(reason, m.element, element="mesh", name=m.name, kind=kind)
        if m.file is not None:
            v, f = read_mesh_file(m.file, error=error)
        else:
            if m.vertex is None or m.vertex.size % 3:
                raise error("vertex data must be a multiple of 3")
            v = m.vertex.astype(np.float32).astype(float).reshape(-1, 3)
            f = np.zeros((0, 3), int) if m.face is None else m.face.reshape(-1, 3)
        out = mesh_inertia(v, f, m.scale, m.inertia, error=error)
        self._mesh_cache[g.mesh] = out
        return out

    def geom(self, g: MJCFGeom, infer: bool):
        """``(mass, pos, R, moments)`` of a geom in its body's frame; mass 0 when it does not infer inertia."""
        pos, quat, size = np.array(g.pos, float), np.array(g.quat, float), np.array(g.size, float)
        if g.fromto is not None:
            if g.type not in ("capsule", "cylinder", "ellipsoid", "box"):
                raise self.doc.error("fromto requires capsule, cylinder, box or ellipsoid in geom", g.element)
            if np.any(pos):
                raise self.doc.error("both pos and fromto defined in geom", g.element)
            vec = g.fromto[:3] - g.fromto[3:]
            unit, n = normalized(vec)
            size[1] = n / 2
            if size[1] < MJ_EPS:
                raise self.doc.error("fromto points too close in geom", g.element)
            if g.type in ("ellipsoid", "box"):
                size[2], size[1] = size[1], size[0]
            pos = (g.fromto[:3] + g.fromto[3:]) / 2
            quat = z_to_quat(unit)
        mesh = None
        if g.mesh is not None:
            if g.type not in ("mesh", "sdf"):
                raise self.doc.error(f"a {g.type} fitted to mesh {g.mesh!r}: phasescrew does not fit primitives to "
                                     "meshes", g.element, kind=MJCFUnsupportedError)
            if g.shell:
                raise self.doc.error("for mesh geoms, inertia should be specified in the mesh asset", g.element)
            if infer:
                mesh = self.mesh(g)
        elif g.type in ("mesh", "sdf"):
            raise self.doc.error(f"{g.type} geom must have valid meshid", g.element)
        if g.type == "plane":
            if size[2] <= 0:
                raise self.doc.error("plane size(3) must be positive", g.element)
        else:
            for i in range(SIZES_NEEDED[g.type]):
                if size[i] <= 0:
                    raise self.doc.error(f"size {i} must be positive in geom", g.element)
        if mesh is not None:                       # mjuu_frameaccum(pos, quat, mesh pos, mesh quat)
            pos, quat = accumulate(pos, quat, mesh.com, mesh.quat)
        pos, quat = accumulate(g.frame_pos, g.frame_quat, pos, quat)
        R = quat_to_matrix(quat)
        if not infer or (not self.variant.visual_geom_mass and g.contype == 0 and g.conaffinity == 0):
            return 0.0, pos, R, np.zeros(3)
        if mesh is not None and not self.variant.mesh_inertia:
            return 1.0, g.frame_pos + quat_to_matrix(g.frame_quat) @ g.pos, quat_to_matrix(
                quat_mul(g.frame_quat, g.quat)), np.ones(3)
        volume = mesh.volume if mesh is not None else geom_volume(g.type, size, g.shell)
        if g.mass is not None and (self.variant.class_geom_mass or not g.mass_from_class):
            mass = 0.0 if g.mass == 0 or volume <= MJ_EPS else g.mass
        else:
            mass = g.density * volume
        if mass < 0 or g.density < 0:
            raise self.doc.error("mass, inertia or density are negative in geom", g.element)
        if mass == 0.0:
            return 0.0, pos, R, np.zeros(3)
        if mesh is not None:
            b = mesh.box
            moments = np.array([mass * (b[1] ** 2 + b[2] ** 2) / 3, mass * (b[0] ** 2 + b[2] ** 2) / 3,
                                mass * (b[0] ** 2 + b[1] ** 2) / 3])
        else:
            moments = geom_moments(g.type, size, g.shell, mass)
        if np.any(moments < 0):
            raise self.doc.error("mass, inertia or density are negative in geom", g.element)
        return mass, pos, R, moments

    def body(self, b: MJCFBody, static: bool) -> None:
        c = self.c
        explicit = b.inertial is not None
        infer_geoms = c.inertiafromgeom == "true" or (c.inertiafromgeom == "auto" and not explicit)
        lo, hi = c.inertiagrouprange
        geoms = []
        for g in b.geoms:
            infer = (not explicit or c.inertiafromgeom == "true") and lo <= g.group <= hi
            if g.type == "plane" and not static:
                raise self.doc.error("plane only allowed in static bodies", g.element)
            geoms.append(self.geom(g, infer))
        mass, com, R, diag, defined = 0.0, np.zeros(3), np.eye(3), np.zeros(3), False
        inr = b.inertial
        if inr is not None:
            mass, com, defined = inr.mass, np.asarray(inr.pos, float), True
            if inr.full is not None:
                f = inr.full
                full = np.array([[f[0], f[3], f[4]], [f[3], f[1], f[5]], [f[4], f[5], f[2]]])
                diag, R = _principal(full)
                if diag[2] < MJ_EPS:
                    raise self.doc.error("error 'inertia must have positive eigenvalues' in fullinertia",
                                         b.element, element="body", name=b.given_name)
            else:
                diag, R = np.asarray(inr.diag, float), quat_to_matrix(inr.quat)
        if infer_geoms:
            sel = [x for x in geoms if x[0] > MJ_EPS]
            if len(sel) == 1:
                mass, com, R, diag = sel[0]
                defined = True
            elif len(sel) > 1:
                mass = float(sum(x[0] for x in sel))
                com = np.sum([x[0] * x[1] for x in sel], axis=0) / mass
                full = np.zeros((3, 3))
                for m, p, Rg, d in sel:
                    dp = p - com
                    full += Rg @ np.diag(d) @ Rg.T + m * (float(dp @ dp) * np.eye(3) - np.outer(dp, dp))
                diag, R = _principal(full)
                if diag[2] < MJ_EPS:
                    raise self.doc.error("error 'inertia must have positive eigenvalues' in alternative for "
                                         "principal axes", b.element, element="body", name=b.given_name)
                defined = True
        if not defined:                       # MuJoCo's placeholder: the body's pos in its own frame
            com, R = np.asarray(b.pos, float), quat_to_matrix(b.quat)
        mass = max(mass, c.boundmass)
        diag = np.maximum(diag, c.boundinertia)
        if mass < 0 or np.any(diag < 0):
            raise self.doc.error("mass and inertia cannot be negative", b.element, element="body",
                                 name=b.given_name)
        if diag[0] + diag[1] < diag[2] or diag[0] + diag[2] < diag[1] or diag[1] + diag[2] < diag[0]:
            if not c.balanceinertia:
                raise self.doc.error("inertia must satisfy A + B >= C; use 'balanceinertia' to fix", b.element,
                                     element="body", name=b.given_name)
            diag = np.full(3, (diag[0] + diag[1] + diag[2]) / 3.0)
        b.mass, b.com, b.diag, b.iR = float(mass), np.asarray(com, float), np.asarray(diag, float), R
        b.inertia = R @ np.diag(diag) @ R.T

    def check_moving(self, bodies: list[MJCFBody]) -> None:
        children: dict[int, list[int]] = {}
        for b in bodies[1:]:
            children.setdefault(b.parent, []).append(b.index)

        def ok(i: int) -> bool:
            b = bodies[i]
            if b.mass >= MJ_MINVAL and np.all(b.diag >= MJ_MINVAL):
                return True
            return any(ok(k) for k in children.get(i, ()) if not bodies[k].joints)
        for b in bodies[1:]:
            if b.joints and not ok(b.index):
                raise self.doc.error("mass and inertia of moving bodies must be larger than mjMINVAL", b.element,
                                     element="body", name=b.given_name)


def _principal(full: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(moments largest first, rotation)`` of a body's symmetric inertia: the exact decomposition (MuJoCo
    4.0.1 compiles bodies' summed inertias to within 1e-15 of it; its meshes' axes are approximate, see
    :func:`.mjcf_frames.eig3`)."""
    eig, R = np.linalg.eigh(0.5 * (full + full.T))
    eig, R = eig[::-1].copy(), R[:, ::-1].copy()
    if np.linalg.det(R) < 0:
        R[:, 2] = -R[:, 2]
    return eig, R


def _welded_to_world(bodies: list[MJCFBody]) -> list[bool]:
    out = [True]
    for b in bodies[1:]:
        out.append(not b.joints and out[b.parent])
    return out


def compile_inertias(model: MJCFModel, variant: ReadingVariant = MUJOCO) -> MJCFModel:
    """Fill every body's ``mass``, ``com``, ``inertia`` (and its principal ``diag``, ``iR``) in place, as
    MuJoCo's compiler does (module docstring), or with the choices of ``variant``; returns ``model``."""
    comp = _Compiler(model, variant)
    bodies = model.bodies
    static = _welded_to_world(bodies)
    for b in bodies[1:]:
        comp.body(b, static[b.index])
    if variant == MUJOCO:                      # MuJoCo's check; another reader's variant may have massless bodies
        comp.check_moving(bodies)
    c = model.compiler
    if c.settotalmass > 0 and variant.settotalmass:
        dropped = _welded_to_world(bodies) if c.fusestatic else [False] * len(bodies)
        total = sum(b.mass for b, d in zip(bodies[1:], dropped[1:]) if not d)
        scale = max(MJ_MINVAL, c.settotalmass / max(MJ_MINVAL, total))
        for b in bodies[1:]:
            b.mass *= scale
            b.diag = b.diag * scale
            b.inertia = b.inertia * scale
    for b in bodies[1:]:
        free = len(b.joints) == 1 and b.joints[0].type == "free"
        align = b.joints[0].align if free else "false"
        has_children = any(x.parent == b.index for x in bodies)
        if free and not has_children and (align == "true" or (align == "auto" and c.alignfree)):
            # the body frame becomes the inertial frame (MuJoCo's free-joint alignment)
            R = quat_to_matrix(b.quat) @ b.iR
            b.pos = b.pos + quat_to_matrix(b.quat) @ b.com
            b.quat = frame_to_quat(R[:, 0], R[:, 1], R[:, 2])
            b.com, b.iR = np.zeros(3), np.eye(3)
            b.inertia = np.diag(b.diag)
            b.aligned = True
    return model
