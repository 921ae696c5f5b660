"""Random states and the error measure shared by the harness, the tests and the paper's verdict.

States (:func:`draw_states`): from ``numpy.random.default_rng(seed)``, in this
order, angles ``q`` uniform in ``[-pi, pi]`` for every joint (prismatic ones
too, in metres, regardless of limits), then velocities ``v``, accelerations
``a`` and torques ``tau``, each standard normal. The same seed gives the same
states, bit for bit. For a chain with planar or floating joints (given as the
:class:`~phasescrew.Chain`) the same draws fill ``q`` ``(samples, nq)`` and
``v, a, tau`` ``(samples, nv)``, and then, from the same generator, joint by
joint: each floating or spherical joint's quaternion uniform on the unit sphere of R^4
(four standard normals, normalised) and, for a free root (floating or planar,
the robot's base), its position near the origin in even states (uniform in
``[-1, 1]`` m per axis) and far in odd ones (a uniform direction times
``10**u`` m, ``u`` uniform in ``[1, 3]``: 10 m to 1 km); floating joints inside
the tree keep positions uniform in ``[-pi, pi]`` m, planar ones ``(x, y, theta)``
too. A chain of 1-DoF joints gets exactly the states of ``draw_states(dof, ...)``.

Error (:func:`relative_errors`): per state ``s``,

    e_s = max_k |ours_s,k - ref_s,k| / D,     D = max(max_{s,k} |ref_s,k|, floor)

the largest absolute deviation in that state divided by the largest
magnitude of the reference quantity over all states. ``floor`` only matters
when a quantity vanishes by symmetry (for example the Coriolis matrix of a
drone's rotors): it is the quantity's natural scale, ``max|M|`` times unit
rates (see :func:`natural_floor`), never a tolerance.
"""

from __future__ import annotations

import numpy as np

from ..model.record import MULTI_DOF_JOINT_TYPES, QUATERNION_OFFSET
from ..contract.quantities import BY_NAME, QUANTITIES

__all__ = ["draw_states", "relative_errors", "summarize", "natural_floor", "ERROR_MEASURE", "DERIVATIVE_MEASURE"]

ERROR_MEASURE = (
    "per state s: e_s = max_k |ours_s,k - ref_s,k| / D with D = max(max_{s,k} |ref_s,k|, floor), "
    "the largest absolute deviation in that state divided by the largest |ref| of the quantity over all "
    "states; floor = max|M_ref| (kg m^2) for quantities in torque, momentum or energy units, 1 for "
    + ", ".join(q.name for q in QUANTITIES if q.floor == "unit") + " (velocities, accelerations, Jacobian "
    "entries; the floor only matters when a quantity vanishes by symmetry); per quantity: "
    "max, median and 99th percentile of e_s over the states; passed = max <= tolerance and every output "
    "finite; "
    "frame poses: positions as above (floor 1 m) and rotations as angles on SO(3), e_s = max(e_s of the "
    "positions, the largest rotation angle in rad); frame-level quantities: k runs over the frames too; "
    "ref = Pinocchio; non-finite floats are written as the strings \"inf\", \"-inf\", \"nan\""
)


#: The error measure of the derivative quantities (the same formula, stated for matrices and tensors).
DERIVATIVE_MEASURE = (
    "derivative quantities (dtau_dq, dtau_dv, dg_dq, dM_dq, dFD_dq, dFD_dv, M_inv, dpdot_dq, dpdot_dp): the same "
    "e_s, k running over every entry of the state's matrix (dM_dq: the (dof, dof, dof) tensor); floor = max|M_ref| "
    "for dtau_dq, dtau_dv, dg_dq, dM_dq, dpdot_dq, 1 for dFD_dq, dFD_dv, dpdot_dp, 1/max|M_ref| for M_inv; "
    "evaluated on the first derivative_samples states; where the reference is Richardson-extrapolated central "
    "differences of Pinocchio's values (dpdot_dq, dpdot_dp) the tolerance is at least the reference's stated "
    "precision; a finite-difference implementation is judged against the band its step allows"
)


def draw_states(dof, samples: int, seed: int = 0) -> dict[str, np.ndarray]:
    """``q, v, a, tau`` of ``samples`` states from ``seed`` (see the module docstring).

    ``dof`` is the number of joints of a chain of 1-DoF joints, or the
    :class:`~phasescrew.Chain` itself (``q`` then ``(samples, nq)``, the others ``(samples, nv)``).
    """
    chain = None if isinstance(dof, (int, np.integer)) else dof
    nq, nv = (int(dof), int(dof)) if chain is None else (chain.nq, chain.nv)
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, size=(samples, nq))
    v = rng.standard_normal((samples, nv))
    a = rng.standard_normal((samples, nv))
    tau = rng.standard_normal((samples, nv))
    if chain is not None and chain.has_multi_dof_joints:
        for j, t in enumerate(chain.joint_types):
            if t not in MULTI_DOF_JOINT_TYPES or chain.joint_nq[j] == 0:
                continue
            qi = chain.q_index[j]
            if t in QUATERNION_OFFSET:
                quat = rng.standard_normal((samples, 4))
                k = qi + QUATERNION_OFFSET[t]
                q[:, k:k + 4] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
            if chain.parents[j] < 0 and t != "spherical":
                k = 3 if t == "floating" else 2
                near = rng.uniform(-1.0, 1.0, size=(samples, k))
                direction = rng.standard_normal((samples, k))
                direction /= np.linalg.norm(direction, axis=1, keepdims=True)
                far = direction * 10.0 ** rng.uniform(1.0, 3.0, size=(samples, 1))
                q[:, qi:qi + k] = np.where((np.arange(samples) % 2 == 0)[:, None], near, far)
    return {"q": q, "v": v, "a": a, "tau": tau}


def natural_floor(quantity: str, mass_scale: float) -> float:
    """The smallest denominator of :func:`relative_errors` for ``quantity``.

    ``mass_scale`` is ``max |M_ref|`` over the states (kg m^2). Quantities in
    torque, momentum or energy units get ``mass_scale`` (that is ``max|M|``
    times 1 rad/s or 1 rad/s^2); velocities, accelerations and Jacobian
    entries get 1 (the registry's ``floor`` of each quantity); ``M_inv`` gets
    ``1 / mass_scale``. The derivative quantities are measured the same way,
    their per-state entries being the whole matrix (``dM_dq``: the whole
    ``(dof, dof, dof)`` tensor) of that state (:data:`DERIVATIVE_MEASURE`).
    """
    floor = BY_NAME[quantity].floor
    if floor == "inverse_mass":         # M^-1: 1 / max|M|, its natural scale (max|M^-1| >= 1 / (dof max|M|))
        return 1.0 / float(mass_scale) if mass_scale > 0 else 0.0
    return float(mass_scale) if floor == "mass" else 1.0


def relative_errors(ours, ref, floor: float = 0.0) -> tuple[np.ndarray, float]:
    """Per-state errors ``(samples,)`` and the denominator used (see the module docstring)."""
    ours = np.asarray(ours, dtype=float)
    ref = np.asarray(ref, dtype=float)
    n = ref.shape[0] if ref.ndim else 1
    ours = ours.reshape(n, -1)
    ref = ref.reshape(n, -1)
    denom = max(float(np.max(np.abs(ref))) if ref.size else 0.0, float(floor))
    diff = np.abs(ours - ref)
    diff = np.where(np.isnan(diff), np.inf, diff)     # a NaN never passes
    per_state = np.max(diff, axis=1) if diff.shape[1] else np.zeros(n)
    if denom == 0.0:
        return np.where(per_state == 0.0, 0.0, np.inf), denom
    return per_state / denom, denom


def summarize(errors: np.ndarray, tolerance: float) -> dict:
    """``max_rel_error``, ``median_rel_error``, ``p99_rel_error``, ``passed`` and the worst index."""
    errors = np.asarray(errors, dtype=float)
    worst = int(np.argmax(errors))
    mx = float(errors[worst])
    return {
        "max_rel_error": mx,
        "median_rel_error": float(np.median(errors)),
        "p99_rel_error": float(np.percentile(errors, 99)),
        "passed": bool(mx <= tolerance),
        "worst_index": worst,
    }
