"""MuJoCo's frame arithmetic: quaternions ``(w, x, y, z)``, the orientation alternatives, frame accumulation.

Each function follows the MuJoCo function named in its docstring (``src/user/user_util.cc``,
``src/user/user_objects.cc``'s ``ResolveOrientation``), operation for operation where the order of floating-point
operations could matter at the 1e-15 level. Quaternions are MuJoCo's ``(w, x, y, z)`` here and only here (and
in the MJCF reader's records); the :class:`~phasescrew.Chain` and the engine use Pinocchio's ``(x, y, z, w)``.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["quat_mul", "quat_to_matrix", "normalized", "z_to_quat", "frame_to_quat", "axis_angle_quat",
           "euler_quat", "accumulate", "eig3", "MJ_EPS", "MJ_MINVAL", "EIG_RTOL"]

#: MuJoCo's ``mjEPS`` and ``mjMINVAL`` (``include/mujoco/mjtype.h``, double precision).
MJ_EPS = 1e-14
MJ_MINVAL = 1e-15


def normalized(v: np.ndarray) -> tuple[np.ndarray, float]:
    """``(v / |v|, |v|)`` as MuJoCo's ``mjuu_normvec``: ``(v, 0)`` when ``|v|^2 < mjEPS``, ``v`` itself when
    ``|v|`` is within ``mjEPS`` of 1."""
    v = np.asarray(v, float)
    n2 = float(sum(float(c) * float(c) for c in v))
    if n2 < MJ_EPS:
        return v, 0.0
    n = math.sqrt(n2)
    return (v / n if abs(n - 1) > MJ_EPS else v), n


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Hamilton product ``a b`` of ``(w, x, y, z)`` quaternions, normalised (``mjuu_mulquat``)."""
    a0, a1, a2, a3 = (float(c) for c in a)
    b0, b1, b2, b3 = (float(c) for c in b)
    return normalized(np.array([a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3, a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
                                a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1, a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0]))[0]


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of a unit ``(w, x, y, z)`` quaternion (``mjuu_quat2mat``, term for term)."""
    w, x, y, z = (float(c) for c in q)
    if w == 1 and x == 0 and y == 0 and z == 0:
        return np.eye(3)
    q00, q01, q02, q03 = w * w, w * x, w * y, w * z
    q11, q12, q13, q22, q23, q33 = x * x, x * y, x * z, y * y, y * z, z * z
    return np.array([[q00 + q11 - q22 - q33, 2 * (q12 - q03), 2 * (q13 + q02)],
                     [2 * (q12 + q03), q00 - q11 + q22 - q33, 2 * (q23 - q01)],
                     [2 * (q13 - q02), 2 * (q23 + q01), q00 - q11 - q22 + q33]])


def _mul3(A, B) -> list[list[float]]:
    """``A B`` of 3x3 lists, each entry ``A[i][0] B[0][j] + A[i][1] B[1][j] + A[i][2] B[2][j]`` (``mjuu_mulmat``)."""
    return [[A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j] for j in range(3)] for i in range(3)]


def z_to_quat(vec: np.ndarray) -> np.ndarray:
    """The minimal rotation taking ``(0, 0, 1)`` to ``vec`` (``mjuu_z2quat``; ``vec`` need not be unit)."""
    vec = np.asarray(vec, float)
    axis = np.cross([0.0, 0.0, 1.0], vec)
    axis, s = normalized(axis)
    if s < 1e-10:
        axis = np.array([1.0, 0.0, 0.0])
    ang = math.atan2(s, float(vec[2]))
    return np.array([math.cos(ang / 2), *(axis * math.sin(ang / 2))])


def frame_to_quat(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The quaternion of the frame with axes ``x, y, z`` (``mjuu_frame2quat``, Shepperd's branches)."""
    m = (x, y, z)                                   # m[c][r]
    if m[0][0] + m[1][1] + m[2][2] > 0:
        w = 0.5 * math.sqrt(1 + m[0][0] + m[1][1] + m[2][2])
        q = [w, 0.25 * (m[1][2] - m[2][1]) / w, 0.25 * (m[2][0] - m[0][2]) / w, 0.25 * (m[0][1] - m[1][0]) / w]
    elif m[0][0] > m[1][1] and m[0][0] > m[2][2]:
        a = 0.5 * math.sqrt(1 + m[0][0] - m[1][1] - m[2][2])
        q = [0.25 * (m[1][2] - m[2][1]) / a, a, 0.25 * (m[1][0] + m[0][1]) / a, 0.25 * (m[2][0] + m[0][2]) / a]
    elif m[1][1] > m[2][2]:
        b = 0.5 * math.sqrt(1 - m[0][0] + m[1][1] - m[2][2])
        q = [0.25 * (m[2][0] - m[0][2]) / b, 0.25 * (m[1][0] + m[0][1]) / b, b, 0.25 * (m[2][1] + m[1][2]) / b]
    else:
        c = 0.5 * math.sqrt(1 - m[0][0] - m[1][1] + m[2][2])
        q = [0.25 * (m[0][1] - m[1][0]) / c, 0.25 * (m[2][0] + m[0][2]) / c, 0.25 * (m[2][1] + m[1][2]) / c, c]
    return normalized(np.array(q))[0]


def axis_angle_quat(axis: np.ndarray, angle: float) -> np.ndarray:
    """``(cos(a/2), sin(a/2) axis)`` of a unit ``axis`` (``mju_axisAngle2Quat``)."""
    h = 0.5 * angle
    return np.array([math.cos(h), *(np.asarray(axis, float) * math.sin(h))])


def euler_quat(euler: np.ndarray, sequence: str) -> np.ndarray:
    """MuJoCo's Euler angles (``ResolveOrientation``): lower-case axes rotate with the frame (post-multiplied),
    upper-case axes stay fixed in the parent (pre-multiplied), in the order of ``sequence``."""
    q = np.array([1.0, 0.0, 0.0, 0.0])
    for angle, axis in zip(euler, sequence):
        r = np.array([math.cos(angle / 2), 0.0, 0.0, 0.0])
        r["xyz".index(axis.lower()) + 1] = math.sin(angle / 2)
        q = quat_mul(q, r) if axis.islower() else quat_mul(r, q)
    return normalized(q)[0]


def accumulate(pos: np.ndarray, quat: np.ndarray, child_pos: np.ndarray, child_quat: np.ndarray):
    """``(pos + R(quat) child_pos, quat child_quat)``: a child frame moved into its parent (``mjuu_frameaccum``)."""
    R = quat_to_matrix(quat)
    c = [float(x) for x in child_pos]
    moved = [R[i, 0] * c[0] + R[i, 1] * c[1] + R[i, 2] * c[2] for i in range(3)]
    return np.asarray(pos, float) + np.array(moved), quat_mul(quat, child_quat)


#: MuJoCo's Jacobi iteration for a mesh's principal axes stops when the off-diagonal part of the
#: rotated inertia is below ``EIG_RTOL`` times its Frobenius norm. The axes are then approximate (a mesh's compiled
#: inertia is off the exact tensor by up to about 1e-7 relative), so phasescrew reproduces the iteration. MuJoCo
#: 3.12's source (``mjuu_eig3``) stops on absolute 1e-12 thresholds instead; the installed MuJoCo 4.0.1, whose
#: source is not at hand, compiles dm_control's 90 meshes as this rule does, to 1e-14, and no other rule tried
#: does (absolute thresholds, the rotation's cosine, other norms): a fact measured, not read.
EIG_RTOL = 1e-7


def eig3(mat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A mesh's principal moments (largest first) and axes ``(w, x, y, z)`` as MuJoCo computes them: cyclic
    Jacobi rotations on the largest off-diagonal entry (the rotation of MuJoCo's ``mjuu_eig3``, accumulated in
    a quaternion), stopped by :data:`EIG_RTOL`, then MuJoCo's bubble sort."""
    A = np.asarray(mat, float)
    M = [[float(A[i, j]) for j in range(3)] for i in range(3)]
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    ev = np.zeros(3)
    for _ in range(500):
        E = quat_to_matrix(quat).tolist()
        Et = [[E[j][i] for j in range(3)] for i in range(3)]
        D = np.array(_mul3(_mul3(Et, M), E))
        ev = np.array([D[0, 0], D[1, 1], D[2, 2]])
        d01, d02, d12 = abs(D[0, 1]), abs(D[0, 2]), abs(D[1, 2])
        if d01 > d02 and d01 > d12:
            rk, ck, rotk = 0, 1, 2
        elif d02 > d12:
            rk, ck, rotk = 0, 2, 1
        else:
            rk, ck, rotk = 1, 2, 0
        off = D[rk, ck]
        if off == 0.0 or math.sqrt(2 * (d01 * d01 + d02 * d02 + d12 * d12)) < EIG_RTOL * math.sqrt(float(np.sum(D * D))):
            break
        tau = (D[ck, ck] - D[rk, rk]) / (2 * off)
        t = 1.0 / (tau + math.sqrt(1 + tau * tau)) if tau >= 0 else -1.0 / (-tau + math.sqrt(1 + tau * tau))
        c = 1.0 / math.sqrt(1 + t * t)
        r = np.zeros(4)
        r[rotk + 1] = -math.sqrt(0.5 - 0.5 * c) if tau >= 0 else math.sqrt(0.5 - 0.5 * c)
        if rotk == 1:
            r[rotk + 1] = -r[rotk + 1]
        r[0] = math.sqrt(1.0 - r[rotk + 1] * r[rotk + 1])
        quat = quat_mul(quat, normalized(r)[0])
    for j in range(3):
        j1 = j % 2
        if ev[j1] < ev[j1 + 1]:
            ev[j1], ev[j1 + 1] = ev[j1 + 1], ev[j1]
            r = np.zeros(4)
            r[0] = 0.707106781186548
            r[(j1 + 2) % 3 + 1] = r[0]
            quat = quat_mul(quat, r)
    return ev, quat
