"""Mesh geoms of an MJCF file: the mesh files, and the volume and inertia MuJoCo's compiler gives them.

MuJoCo infers a mesh geom's mass and inertia from the mesh (``src/user/user_mesh.cc``,
``mjCMesh::Process``, ``ComputeVolume``, ``ComputeInertia``), which this module computes the same way:

* the vertices as MuJoCo stores them: single-precision floats (binary STL, MuJoCo's MSH, OBJ and the
  ``vertex`` attribute are read as ``float32``), then double, then multiplied by ``scale``; a negative
  product of the scales flips every face (MuJoCo's left-handed correction);
* the area-weighted centroid of the faces ``c_f`` (faces of area below ``mjMINVAL / 2`` count zero);
* each face's pyramid to ``c_f``, volume ``n . (centre - c_f) area / 3`` (``legacy``, MuJoCo's default
  ``inertia``: its absolute value; ``exact``: signed), the centre of mass ``c`` from the pyramids' centres
  (``3/4`` of the face centre plus ``1/4`` of ``c_f``);
* the products of inertia about ``c`` from each face's tetrahedron to ``c`` (``V/20 (2 sum_v x_a x_b + sum_{v
  != w} x_a y_b)``; ``shell``: area-weighted, ``/12``), so that ``I = density * inert``;
* then, for the geom, its principal frame (the mesh frame moved to ``c`` and the principal axes of MuJoCo's
  Jacobi iteration, :func:`.mjcf_frames.eig3`, whose stopping rule leaves them approximate: reproduced, not
  improved) and the equivalent inertia box of MuJoCo's ``GetInertiaBoxPtr``: the geom's inertia is the
  box's, ``density`` times the principal moments up to rounding.

Refused with the reason (:class:`~phasescrew.errors.MJCFUnsupportedError`): ``inertia="convex"`` and meshes
without faces (MuJoCo uses the convex hull, qhull's, which phasescrew does not compute), OBJ faces with more
than three vertices (triangulation choices), ASCII STL (MuJoCo refuses it too), a primitive fitted to a mesh.
Errors MuJoCo's compiler raises for meshes (too small a volume, a non-positive principal moment, moments that
break ``A + B >= C`` beyond its tolerance) are raised the same way.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MJCFError, MJCFUnsupportedError
from .mjcf_frames import MJ_MINVAL, eig3

__all__ = ["MeshInertia", "mesh_inertia", "read_mesh_file", "MAX_MESH_BYTES"]

#: Mesh files over this size are refused unread (the URDF reader's cap on a model file).
MAX_MESH_BYTES = 64 * 2**20


@dataclass(frozen=True)
class MeshInertia:
    """What a mesh contributes to a geom: the volume (or area, ``shell``), the centre ``com`` and the principal
    axes ``quat`` ``(w, x, y, z)`` of its frame (mesh coordinates), and its equivalent-inertia box ``box``."""

    volume: float
    com: np.ndarray
    quat: np.ndarray
    box: np.ndarray


def read_mesh_file(path: str, *, error) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (n, 3) float64 from float32, faces (m, 3) int)`` of a binary STL, MSH or OBJ file.

    ``error(reason, kind)`` builds the exception (naming the ``<mesh>`` element).
    """
    p = Path(path)
    try:
        size = p.stat().st_size
    except OSError:
        raise error(f"no such mesh file {path!r}", MJCFError) from None
    if size > MAX_MESH_BYTES:
        raise error(f"mesh file {path!r} is {size} bytes, over the {MAX_MESH_BYTES}-byte cap", MJCFError)
    data = p.read_bytes()
    ext = p.suffix.lower()
    if ext == ".stl":
        return _stl(data, path, error)
    if ext == ".msh":
        return _msh(data, path, error)
    if ext == ".obj":
        return _obj(data.decode("utf-8", "replace"), path, error)
    raise error(f"mesh file {path!r}: format {ext or '(none)'} is not read by phasescrew (STL, MSH, OBJ are)",
                MJCFUnsupportedError)


def _stl(data: bytes, path: str, error):
    if len(data) < 84:
        raise error(f"invalid header in STL file {path!r}", MJCFError)
    (n,) = struct.unpack_from("<i", data, 80)
    if n < 1 or n > 200000 or n * 50 != len(data) - 84:
        raise error(f"STL file {path!r} is not a binary STL of 1 to 200000 faces (MuJoCo reads binary STL only)",
                    MJCFError)
    rec = np.frombuffer(data, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), count=n,
                        offset=84)
    v = rec["v"].reshape(-1, 3).astype(np.float64)
    if not np.all(np.isfinite(v)) or np.any(np.abs(v) > 2.0 ** 30):
        raise error(f"a vertex of STL file {path!r} is not finite or exceeds 2^30", MJCFError)
    return v, np.arange(3 * n).reshape(n, 3)


def _msh(data: bytes, path: str, error):
    if len(data) < 16:
        raise error(f"missing header in MSH file {path!r}", MJCFError)
    nv, nn, nt, nf = struct.unpack_from("<4i", data, 0)
    if nv < 4 or nf < 0 or nn < 0 or nt < 0 or (nn and nn != nv) or (nt and nt != nv):
        raise error(f"invalid sizes in MSH file {path!r}", MJCFError)
    if len(data) != 16 + 12 * nv + 12 * nn + 8 * nt + 12 * nf:
        raise error(f"unexpected file size in MSH file {path!r}", MJCFError)
    v = np.frombuffer(data, "<f4", 3 * nv, 16).reshape(nv, 3).astype(np.float64)
    f = np.frombuffer(data, "<i4", 3 * nf, 16 + 12 * nv + 12 * nn + 8 * nt).reshape(nf, 3).astype(int)
    return v, f


def _obj(text: str, path: str, error):
    verts, faces = [], []
    for line in text.splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            verts.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            idx = [int(tok.split("/")[0]) for tok in parts[1:]]
            if len(idx) != 3:
                raise error(f"OBJ file {path!r}: a face of {len(idx)} vertices (phasescrew reads triangles only: "
                            "MuJoCo's triangulation of polygons is not reproduced)", MJCFUnsupportedError)
            faces.append([i - 1 if i > 0 else len(verts) + i for i in idx])
    v = np.asarray(verts, dtype=np.float32).astype(np.float64).reshape(-1, 3)
    return v, np.asarray(faces, dtype=int).reshape(-1, 3)


def _triangles(v: np.ndarray, f: np.ndarray):
    """``(area, unit normal, centre)`` of each face (MuJoCo's ``triangle``: area 0 below ``mjMINVAL``)."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    centre = (a + b + c) / 3
    n = np.cross(b - a, c - a)
    length = np.sqrt(np.sum(n * n, axis=1))
    small = length < MJ_MINVAL
    area = np.where(small, 0.0, 0.5 * length)
    unit = np.where(small[:, None], n, n / np.where(small, 1.0, length)[:, None])
    return area, unit, centre


def mesh_inertia(vertices: np.ndarray, faces: np.ndarray, scale: np.ndarray, mode: str, *, error) -> MeshInertia:
    """The :class:`MeshInertia` of a mesh as MuJoCo's compiler computes it (module docstring).

    ``mode`` is the mesh's ``inertia`` attribute: ``legacy``, ``exact`` or ``shell`` (``convex`` is refused).
    """
    if mode == "convex":
        raise error("inertia=\"convex\" needs the mesh's convex hull (qhull), which phasescrew does not compute",
                    MJCFUnsupportedError)
    if faces.size == 0:
        raise error("a mesh without faces: MuJoCo uses its convex hull (qhull), which phasescrew does not compute",
                    MJCFUnsupportedError)
    if vertices.shape[0] < 4:
        raise error("at least 4 vertices required", MJCFError)
    if faces.min() < 0 or faces.max() >= vertices.shape[0]:
        raise error("a face names a vertex that does not exist", MJCFError)
    v = vertices * np.asarray(scale, float)
    f = faces.copy()
    if float(np.prod(scale)) <= 0:                           # left-handed scaling: MuJoCo reverses the winding
        f[:, [1, 2]] = f[:, [2, 1]]
    area, normal, centre = _triangles(v, f)
    total_area = float(area.sum())
    if total_area < MJ_MINVAL:
        raise error("mesh surface area is too small", MJCFError)
    facecen = (area[:, None] * centre).sum(axis=0) / total_area
    if mode == "shell":
        w = area
        com = (w[:, None] * (centre * 0.75 + facecen * 0.25)).sum(axis=0) / total_area
    else:
        w = np.sum((centre - facecen) * normal, axis=1) * area / 3
        if mode == "legacy":
            w = np.abs(w)
        volume = float(w.sum())
        if volume < MJ_MINVAL:
            raise error("mesh volume is negative (misoriented triangles)" if volume < 0 else
                        "mesh volume is too small (MuJoCo suggests inertia=\"shell\")", MJCFError)
        com = (w[:, None] * (centre * 0.75 + facecen * 0.25)).sum(axis=0) / volume
    # products of inertia about the centre of mass (ComputeInertia), the volumes recomputed there
    x = v - com
    D, E, F = x[f[:, 0]], x[f[:, 1]], x[f[:, 2]]
    c2 = (D + E + F) / 3
    if mode == "shell":
        vol, C = area, 12.0
    else:
        vol = np.sum(c2 * normal, axis=1) * area / 3
        if mode == "legacy":
            vol = np.abs(vol)
        C = 20.0
    total = float(vol.sum())
    P = np.zeros((3, 3))
    for i in range(3):
        for k in range(3):
            P[i, k] = np.sum(vol / C * (2 * (D[:, i] * D[:, k] + E[:, i] * E[:, k] + F[:, i] * F[:, k])
                                        + D[:, i] * E[:, k] + D[:, k] * E[:, i] + D[:, i] * F[:, k]
                                        + D[:, k] * F[:, i] + E[:, i] * F[:, k] + E[:, k] * F[:, i]))
    inert = np.array([[P[1, 1] + P[2, 2], -P[0, 1], -P[0, 2]],
                      [-P[0, 1], P[0, 0] + P[2, 2], -P[1, 2]],
                      [-P[0, 2], -P[1, 2], P[0, 0] + P[1, 1]]])
    eig, quat = eig3(inert)                                  # MuJoCo's Jacobi (approximate axes, reproduced)
    if eig[2] <= 0:
        raise error("eigenvalue of mesh inertia must be positive", MJCFError)
    rtol, atol = 1e-6, 1e-9
    for a, b, c in ((0, 1, 2), (0, 2, 1), (1, 2, 0)):
        if eig[a] + eig[b] < eig[c] * (1 - rtol) - atol:
            raise error("eigenvalues of mesh inertia violate A + B >= C", MJCFError)
    box = np.array([0.5 * math.sqrt(6 * max(0.0, eig[1] + eig[2] - eig[0]) / total),
                    0.5 * math.sqrt(6 * max(0.0, eig[0] + eig[2] - eig[1]) / total),
                    0.5 * math.sqrt(6 * max(0.0, eig[0] + eig[1] - eig[2]) / total)])
    return MeshInertia(total, com, quat, box)
