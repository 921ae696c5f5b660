"""Frame and inertia helpers of the loader: URDF roll-pitch-yaw, a planar joint's plane frame, spatial inertias.

Conventions as in :mod:`.record`: spatial inertias in the world frame with
angular-first blocks (eq. 32), ``N = [[I_o, [h]], [-[h], m 1]]``.
"""

from __future__ import annotations

import math

import numpy as np

from ..algebra import screw as sc

__all__ = ["rpy_matrix", "plane_frame", "spatial_inertia"]


def rpy_matrix(rpy) -> np.ndarray:
    """URDF roll-pitch-yaw, fixed axes X-Y-Z: ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def plane_frame(axis) -> np.ndarray:
    """The rotation taking ``e_z`` to the unit ``axis`` by the smallest angle (a half turn about x for ``-e_z``)."""
    n = np.asarray(axis, dtype=float)
    c = float(n[2])
    if c > 1.0 - 1e-15:
        return np.eye(3)
    if c < -1.0 + 1e-15:
        return np.diag([1.0, -1.0, -1.0])
    k = np.cross([0.0, 0.0, 1.0], n)               # sin(angle) times the unit rotation axis
    K = sc.hat(k)
    return np.eye(3) + K + K @ K / (1.0 + c)


def spatial_inertia(m, h, Io) -> np.ndarray:
    """``N = [[I_o, [h]], [-[h], m 1]]`` from mass ``(...)``, first moment ``(..., 3)``, ``I_o`` ``(..., 3, 3)``."""
    m = np.asarray(m, dtype=float)
    h = np.asarray(h, dtype=float)
    Io = np.asarray(Io, dtype=float)
    out = np.zeros(m.shape + (6, 6))
    H = sc.hat(h)
    out[..., :3, :3] = Io
    out[..., :3, 3:] = H
    out[..., 3:, :3] = -H
    out[..., 3:, 3:] = m[..., None, None] * np.eye(3)
    return out
