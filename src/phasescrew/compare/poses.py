"""The error of frame poses: positions as the other quantities, rotations as angles on SO(3), not entrywise.

A pose ``[[R, p], [0, 1]]`` (``frame_poses``, the registry's ``metric="pose"``) is compared in two parts, per
state ``s`` over the frames ``f``:

* the position error ``e_pos,s = max_{f,k} |p_s,f,k - p^ref_s,f,k| / D``, ``D = max(max |p^ref|, 1 m)``: the error
  measure of every quantity (:data:`~phasescrew.reference.ERROR_MEASURE`) on the positions;
* the rotation error ``theta_s = max_f angle(R^ref_s,f^T R_s,f)`` in radians, the geodesic distance on SO(3),
  computed as ``2 asin(|R - R^ref|_F / (2 sqrt 2))`` (exact for two rotations, ``|R - R^ref|_F = 2 sqrt 2
  sin(theta / 2)``, and accurate to rounding at small angles, where ``acos((tr - 1) / 2)`` loses half the digits;
  a matrix that is not a rotation gets the same chord measure, capped at pi);

and ``e_s = max(e_pos,s, theta_s)`` (an angle is already relative: a rotation's entries are at most 1). The result's
``max_rotation_error`` is the largest ``theta``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..reference.metrics import summarize
from ..contract.quantities import BY_NAME
from ..report.result import QuantityResult, Status

__all__ = ["split", "rotation_angles", "combine", "ROTATION", "among", "tallied", "finish"]

#: The suffix of the rotation part's tally (the comparison keeps one per part).
ROTATION = ":rotation"


def rotation_angles(R, R_ref) -> np.ndarray:
    """``angle(R_ref^T R)`` per rotation, ``(..., 3, 3) -> (...)`` (module docstring); NaN where either is not finite."""
    d = np.asarray(R, dtype=float) - np.asarray(R_ref, dtype=float)
    chord = np.sqrt(np.sum(d * d, axis=(-1, -2))) / (2.0 * math.sqrt(2.0))
    return 2.0 * np.arcsin(np.minimum(chord, 1.0))


def split(ours, ref) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(positions, reference positions, angles, zeros)`` of poses ``(B, n_f, 4, 4)``: the two tallies' inputs."""
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    theta = rotation_angles(ours[..., :3, :3], ref[..., :3, :3])
    return ours[..., :3, 3], ref[..., :3, 3], theta, np.zeros_like(theta)


def combine(position: QuantityResult, e_pos: np.ndarray, rotation: QuantityResult, e_rot: np.ndarray,
            tolerance: float) -> tuple[QuantityResult, np.ndarray]:
    """One result from the two parts (module docstring): the errors ``max(e_pos, theta)`` per state, the worst
    state of the part that is worst, ``max_rotation_error`` the largest angle."""
    err = np.maximum(np.where(np.isnan(e_pos), np.inf, e_pos), np.where(np.isnan(e_rot), np.inf, e_rot))
    with np.errstate(invalid="ignore"):
        s = summarize(err, tolerance)
    worst = rotation if (rotation.max_rel_error or 0.0) > (position.max_rel_error or 0.0) else position
    bad = max(position.non_finite_states, rotation.non_finite_states)
    passed = s["passed"] and bad == 0
    theta = float(np.max(e_rot)) if e_rot.size else 0.0
    return dataclasses.replace(position, status=Status.PASSED if passed else Status.FAILED,
                               reason=position.reason or rotation.reason, max_rel_error=s["max_rel_error"],
                               median_rel_error=s["median_rel_error"], p99_rel_error=s["p99_rel_error"],
                               worst_state=worst.worst_state, non_finite_states=bad,
                               max_rotation_error=theta), err


def among(names) -> list[str]:
    """The quantities of ``names`` compared as poses (the registry's ``metric="pose"``)."""
    return [k for k in names if BY_NAME[k].metric == "pose"]


def tallied(tallies: dict, name: str, start: int, ours: np.ndarray, ref, inputs: dict) -> bool:
    """Add one chunk of a pose quantity to its two tallies (positions; angles, key ``name + ROTATION``), each keeping
    the whole poses of its worst state; False (nothing added) for another quantity or a mismatched shape."""
    if name + ROTATION not in tallies or ours.shape != np.shape(ref):
        return False
    p_o, p_r, th_o, th_r = split(ours, ref)
    tallies[name].add(start, p_o, p_r, inputs, kept=(ours, ref))
    tallies[name + ROTATION].add(start, th_o, th_r, inputs, kept=(ours, ref))
    return True


def finish(tallies: dict, name: str, mass_scale: float, tolerance: float, samples: int):
    """``(result, errors)`` of a quantity's tallies: :func:`combine` of the two parts for a pose."""
    result, err = tallies[name].finish(name, mass_scale, tolerance, samples)
    if name + ROTATION not in tallies:
        return result, err
    rotation, e_rot = tallies[name + ROTATION].finish(name, mass_scale, tolerance, samples)
    return combine(result, err, rotation, e_rot, tolerance)
