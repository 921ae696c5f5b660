"""Pinocchio's frames and centroidal momentum in phasescrew's conventions, for :meth:`PinocchioReference.evaluate`.

The frame-level quantities of the registry (:data:`~phasescrew.contract.quantities.FRAME_QUANTITIES`) come, per
state and frame, from

* ``frame_poses``: ``framesForwardKinematics`` (``data.oMf[f].homogeneous``);
* ``frame_velocity_*``, ``frame_acceleration_*``, ``frame_classical_acceleration_*``: ``forwardKinematics(q, v, a)``
  then ``getFrameVelocity``, ``getFrameAcceleration``, ``getFrameClassicalAcceleration``;
* ``frame_jacobian_*``: ``computeJointJacobians`` then ``getFrameJacobian``;
* ``frame_jacobian_dot_v_*``: ``computeJointJacobiansTimeVariation(q, v)`` then ``getFrameJacobianTimeVariation``
  times ``v``;

and the centroidal ones (:data:`~phasescrew.contract.quantities.CENTROIDAL`, the derivatives ``dh_dq`` ..
``dhdot_da``) from ``centerOfMass``, ``jacobianCenterOfMass``, ``ccrba`` (``data.Ag``), ``computeCentroidalMomentum``
(``data.hg``), ``computeCentroidalMomentumTimeVariation`` (``data.dhg``) and
``computeCentroidalDynamicsDerivatives``; ``dccrba`` (``data.dAg``) gives the extra ``centroidal_momentum_matrix_dot``.

Conventions (where they meet ours; :mod:`.conventions`): a frame is the URDF link of that name, Pinocchio's
``BODY`` frame; its reference frames are Pinocchio's ``LOCAL``, ``WORLD``, ``LOCAL_WORLD_ALIGNED`` (the
meanings phasescrew uses, :mod:`phasescrew.engine.numpy.frames`); spatial vectors and the rows of the Jacobians and of
``A_G`` are ``(linear; angular)`` there and ``(angular; linear)`` here (:data:`.conventions.SWAP`); columns map
by joint name (``J S``, the mimic coupling included); ``hg``, ``dhg`` are about the centre of mass in world axes
in both. The quantities that do not depend on where the robot is (everything but the poses, the ``WORLD``
vectors and Jacobians, and the centre of mass) are evaluated with the free roots moved to the origin, as the
reference's dynamics (:meth:`PinocchioReference._translated`): far from the origin Pinocchio's world-frame
intermediates lose digits (1e-11 of ``dhdot_dv`` at 1 km). The centroidal ones couple the root subtrees (one centre
of mass), so they are moved only when the tree's one root is the free joint; a tree with several roots keeps
their places.
"""

from __future__ import annotations

import numpy as np

from ..errors import PinocchioError
from .conventions import SWAP
from ..contract.quantities import BY_NAME, CENTROIDAL_NAMES, FRAME_NAMES

__all__ = ["frame_level_values", "FRAME_EXTRAS", "frame_ids"]

#: Values beyond the registry: ``centroidal_momentum_matrix_dot`` ``(B, 6, nv)``, ``dA_G/dt`` (``dccrba``), ours.
FRAME_EXTRAS = ("centroidal_momentum_matrix_dot",)
#: The quantities evaluated where the robot is (the others with the free roots at the origin).
_AT_POSITION = ("frame_poses", "center_of_mass") + tuple(n for n in FRAME_NAMES if n.endswith("_world"))


def frame_ids(ref, frames) -> list[int]:
    """Pinocchio's ``BODY`` frame id of each frame name (our frame names: URDF links)."""
    pin, m = ref.pin, ref.model
    chain = ref.chain
    out = []
    for name in frames:
        link = chain.frame_names[chain.frame_index(name)]
        fid = m.getFrameId(link, pin.FrameType.BODY)
        if fid >= m.nframes:
            raise PinocchioError(f"robot {chain.name!r}: Pinocchio's model has no body frame {link!r}")
        out.append(int(fid))
    return out


def _columns(ref, X: np.ndarray) -> np.ndarray:
    """Pinocchio's columns ``(..., model.nv)`` in ours ``(..., nv)``: ``X S`` (a gather without mimic joints)."""
    return X @ ref.S if ref.S is not None else X[..., ref.perm]


def frame_level_values(ref, want, q, v, a, frames, extras=()) -> dict[str, np.ndarray]:
    """The frame-level and centroidal quantities of ``want`` (and ``extras``) at the states, ours.

    ``ref`` is the :class:`~phasescrew.reference.PinocchioReference`; ``q`` ``(B, nq)``, ``v, a`` ``(B, nv)``;
    ``frames`` the frame names of the frame-level ones (their values are ``(B, n_f, ...)``).
    """
    want = [k for k in FRAME_NAMES + CENTROIDAL_NAMES if k in set(want)]
    extras = [k for k in FRAME_EXTRAS if k in set(extras)]
    if not want and not extras:
        return {}
    pin, m, d = ref.pin, ref.model, ref.data
    B, nvp = q.shape[0], m.nv
    qp = ref.to_pin_q(q)
    qt = ref._translated(qp)
    vp, ap = ref.to_pin_v(v), ref.to_pin_v(a)
    ids = frame_ids(ref, frames) if any(k in FRAME_NAMES for k in want) else []
    nf = len(ids)
    raw: dict[str, np.ndarray] = {}
    for k in want:
        spec = BY_NAME[k]
        raw[k] = np.empty((B,) + ((nf,) if spec.per_frame else ()) + tuple(nvp if s == "dof" else int(s)
                                                                            for s in spec.shape))
    for k in extras:
        raw[k] = np.empty((B, 6, nvp))
    RF = {"LOCAL": pin.ReferenceFrame.LOCAL, "WORLD": pin.ReferenceFrame.WORLD,
          "LOCAL_WORLD_ALIGNED": pin.ReferenceFrame.LOCAL_WORLD_ALIGNED}
    # The centroidal quantities couple the root subtrees (one centre of mass): moving free roots to the origin keeps
    # them only when the one root of the tree is the free one (the whole robot moves together).
    c = ref.chain
    roots = [j for j in range(c.n_joints) if c.parents[j] < 0]
    whole = len(roots) == 1 and c.joint_types[roots[0]] in ("planar", "floating")
    frame_names = [k for k in want if k in FRAME_NAMES]
    if qt is qp:                                   # no free root: one pass serves every frame-level quantity
        groups = [(qp, frame_names)]
    else:
        groups = [(qp, [k for k in frame_names if k in _AT_POSITION]),
                  (qt, [k for k in frame_names if k not in _AT_POSITION])]
    for b in range(B):
        for X, names in groups:
            if names:
                _frame_pass(pin, m, d, X[b], vp[b], ap[b], ids, names, RF, raw, b)
        _centroidal_pass(pin, m, d, qp[b], (qt if whole else qp)[b], vp[b], ap[b], raw, b)
    return {k: _ours(ref, k, x) for k, x in raw.items()}


def _frame_pass(pin, m, d, x, vp, ap, ids, names, RF, raw, b) -> None:
    """One state's frame-level values of ``names`` at configuration ``x`` (Pinocchio's coordinates) into ``raw``."""
    if any(k.startswith("frame_jacobian_") and "dot" not in k for k in names):
        pin.computeJointJacobians(m, d, x)
    if any(k.startswith("frame_jacobian_dot_v") for k in names):
        pin.computeJointJacobiansTimeVariation(m, d, x, vp)
    pin.forwardKinematics(m, d, x, vp, ap)
    pin.updateFramePlacements(m, d)
    for k in names:
        options = dict((BY_NAME[k].frame_call or ("", ()))[1])
        rf = RF[options["reference"]] if "reference" in options else None
        for i, fid in enumerate(ids):
            if k == "frame_poses":
                raw[k][b, i] = d.oMf[fid].homogeneous
            elif k.startswith("frame_velocity"):
                raw[k][b, i] = pin.getFrameVelocity(m, d, fid, rf).vector
            elif k.startswith("frame_jacobian_dot_v"):
                raw[k][b, i] = np.reshape(pin.getFrameJacobianTimeVariation(m, d, fid, rf), (6, m.nv)) @ vp
            elif k.startswith("frame_jacobian"):
                raw[k][b, i] = np.reshape(pin.getFrameJacobian(m, d, fid, rf), (6, m.nv))   # 1-dof: flat
            elif k.startswith("frame_classical_acceleration"):
                raw[k][b, i] = pin.getFrameClassicalAcceleration(m, d, fid, rf).vector
            elif k.startswith("frame_acceleration"):
                raw[k][b, i] = pin.getFrameAcceleration(m, d, fid, rf).vector


def _centroidal_pass(pin, m, d, x, xt, vp, ap, raw, b) -> None:
    """One state's centroidal values into ``raw`` (``x`` where the robot is, ``xt`` with free roots at the origin)."""
    nvp = m.nv
    if "center_of_mass" in raw:
        raw["center_of_mass"][b] = pin.centerOfMass(m, d, x)
    if "com_jacobian" in raw:
        raw["com_jacobian"][b] = np.reshape(pin.jacobianCenterOfMass(m, d, xt), (3, nvp))
    if "centroidal_momentum_matrix" in raw:
        raw["centroidal_momentum_matrix"][b] = np.reshape(pin.ccrba(m, d, xt, vp), (6, nvp))
    if "centroidal_momentum" in raw:
        raw["centroidal_momentum"][b] = pin.computeCentroidalMomentum(m, d, xt, vp).vector
    if "centroidal_momentum_rate" in raw:
        pin.computeCentroidalMomentumTimeVariation(m, d, xt, vp, ap)
        raw["centroidal_momentum_rate"][b] = d.dhg.vector
    derivatives = [k for k in ("dh_dq", "dhdot_dq", "dhdot_dv", "dhdot_da") if k in raw]
    if derivatives:
        out = pin.computeCentroidalDynamicsDerivatives(m, d, xt, vp, ap)
        for i, k in enumerate(("dh_dq", "dhdot_dq", "dhdot_dv", "dhdot_da")):
            if k in raw:
                raw[k][b] = np.reshape(out[i], (6, nvp))
    if "centroidal_momentum_matrix_dot" in raw:
        pin.dccrba(m, d, xt, vp)
        raw["centroidal_momentum_matrix_dot"][b] = np.reshape(d.dAg, (6, nvp))


def _ours(ref, name: str, x: np.ndarray) -> np.ndarray:
    """Pinocchio's ``(B, ...)`` values of ``name`` in our conventions (module docstring)."""
    if name in ("frame_poses", "center_of_mass"):
        return x
    if name == "com_jacobian":
        return _columns(ref, x)
    shape = BY_NAME[name].shape if name in BY_NAME else (6, "dof")
    x = x[..., SWAP, :] if len(shape) == 2 else x[..., SWAP]
    return _columns(ref, x) if len(shape) == 2 else x
