"""The frame and centroidal pairs of the benchmark: phasescrew's batched calls against Pinocchio's per state.

Pinocchio 4's Python API has no batched frame or centroidal call, so each is called once per state from a
Python loop (its call overhead, about 1 µs, on its side), over at most :data:`LOOP_STATES` states, with the
algorithm it needs before the getter (as a user calls it):

=============================== ===========================================================================
ours                            Pinocchio, per state
=============================== ===========================================================================
``frame_poses`` (every frame)   ``framesForwardKinematics``
``frame_jacobian`` (LOCAL)      ``computeJointJacobians`` + ``getFrameJacobian(LOCAL)``
``frame_jacobian_dot_v`` (LWA)  ``computeJointJacobiansTimeVariation`` + ``getFrameJacobianTimeVariation`` times v
``frame_acceleration``          ``forwardKinematics(q, v, a)`` + ``getFrameClassicalAcceleration(LWA)``
(classical, LWA)
``center_of_mass``              ``centerOfMass``
``com_jacobian``                ``jacobianCenterOfMass``
``centroidal_momentum_matrix``  ``ccrba``
``centroidal_momentum``         ``computeCentroidalMomentum``
``centroidal_momentum_rate``    ``computeCentroidalMomentumTimeVariation``
``centroidal_derivatives``      ``computeCentroidalDynamicsDerivatives``
=============================== ===========================================================================

The frame pairs take the robot's last default frame (a leaf link: an end effector, a foot). Rows as
:func:`.pairs.bench_robot`'s (µs per state, ratio = ours / Pinocchio, both sides alternating).
"""

from __future__ import annotations

import numpy as np

from .. import engine
from ..reference.pinocchio import PinocchioReference

__all__ = ["FRAME_PAIRS", "LOOP_STATES", "OUR_STATES", "frame_rows"]

FRAME_PAIRS = {
    "frame_poses": "framesForwardKinematics",
    "frame_jacobian": "computeJointJacobians + getFrameJacobian(LOCAL)",
    "frame_jacobian_dot_v": "computeJointJacobiansTimeVariation + getFrameJacobianTimeVariation(LWA) v",
    "frame_acceleration": "forwardKinematics(q, v, a) + getFrameClassicalAcceleration(LWA)",
    "center_of_mass": "centerOfMass",
    "com_jacobian": "jacobianCenterOfMass",
    "centroidal_momentum_matrix": "ccrba",
    "centroidal_momentum": "computeCentroidalMomentum",
    "centroidal_momentum_rate": "computeCentroidalMomentumTimeVariation",
    "centroidal_derivatives": "computeCentroidalDynamicsDerivatives",
}
#: Pinocchio's loop and our batch (ours larger: its time per state does not depend on the batch).
LOOP_STATES = 500
OUR_STATES = 2000


def _ours(name, chain, s, frame, backend):
    f = getattr(engine, name)
    q, v, a = s["q"], s["v"], s["a"]
    calls = {"frame_poses": lambda: f(chain, q, backend=backend),
             "frame_jacobian": lambda: f(chain, q, frame, "LOCAL", backend=backend),
             "frame_jacobian_dot_v": lambda: f(chain, q, v, frame, "LOCAL_WORLD_ALIGNED", backend=backend),
             "frame_acceleration": lambda: f(chain, q, v, a, frame, "LOCAL_WORLD_ALIGNED", "classical",
                                             backend=backend),
             "center_of_mass": lambda: f(chain, q, backend=backend), "com_jacobian": lambda: f(chain, q, backend=backend),
             "centroidal_momentum_matrix": lambda: f(chain, q, backend=backend),
             "centroidal_momentum": lambda: f(chain, q, v, backend=backend),
             "centroidal_momentum_rate": lambda: f(chain, q, v, a, backend=backend),
             "centroidal_derivatives": lambda: f(chain, q, v, a, backend=backend)}
    return calls[name]


def _pinocchio(name, ref, rows, fid):
    pin, m, d = ref.pin, ref.model, ref.data
    qs, vs, as_ = rows
    LOCAL, LWA = pin.ReferenceFrame.LOCAL, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def loop(step):
        def run():
            for q, v, a in zip(qs, vs, as_):
                step(q, v, a)
        return run
    steps = {
        "frame_poses": lambda q, v, a: pin.framesForwardKinematics(m, d, q),
        "frame_jacobian": lambda q, v, a: (pin.computeJointJacobians(m, d, q), pin.getFrameJacobian(m, d, fid, LOCAL)),
        "frame_jacobian_dot_v": lambda q, v, a: (pin.computeJointJacobiansTimeVariation(m, d, q, v),
                                                 pin.getFrameJacobianTimeVariation(m, d, fid, LWA) @ v),
        "frame_acceleration": lambda q, v, a: (pin.forwardKinematics(m, d, q, v, a),
                                               pin.getFrameClassicalAcceleration(m, d, fid, LWA)),
        "center_of_mass": lambda q, v, a: pin.centerOfMass(m, d, q),
        "com_jacobian": lambda q, v, a: pin.jacobianCenterOfMass(m, d, q),
        "centroidal_momentum_matrix": lambda q, v, a: pin.ccrba(m, d, q, v),
        "centroidal_momentum": lambda q, v, a: pin.computeCentroidalMomentum(m, d, q, v),
        "centroidal_momentum_rate": lambda q, v, a: pin.computeCentroidalMomentumTimeVariation(m, d, q, v, a),
        "centroidal_derivatives": lambda q, v, a: pin.computeCentroidalDynamicsDerivatives(m, d, q, v, a),
    }
    return loop(steps[name])


def frame_rows(chain, s, backend: str, threads: int, repeat: int, interleaved, row) -> list[dict]:
    """The pairs of the module docstring for one robot (``interleaved`` and ``row``: :mod:`.pairs`' helpers)."""
    ref = PinocchioReference(chain)
    frame = chain.default_frames[-1]
    fid = ref.model.getFrameId(frame, ref.pin.FrameType.BODY)
    n = min(OUR_STATES, s["q"].shape[0])
    mine = {k: np.ascontiguousarray(s[k][:n]) for k in ("q", "v", "a")}
    n_loop = min(LOOP_STATES, n)
    rows = [np.ascontiguousarray(ref.to_pin_q(s["q"][:n_loop]))] + [
        np.ascontiguousarray(ref.to_pin_v(s[k][:n_loop])) for k in ("v", "a")]
    fns = []
    for k in FRAME_PAIRS:
        fns += [_ours(k, chain, mine, frame, backend), _pinocchio(k, ref, rows, fid)]
    t = interleaved(fns, repeat)
    return [row(chain, n, backend, k, threads, FRAME_PAIRS[k], 1, True, False, t[2 * i], t[2 * i + 1], n_loop)
            for i, k in enumerate(FRAME_PAIRS)]
