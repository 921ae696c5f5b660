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

The frame pairs take the robot's last default frame (a leaf link: an end effector, a foot); ``frame_poses``
is also timed into a reused ``out=`` array (Pinocchio's ``framesForwardKinematics`` writes into its ``Data``; a
fresh ``(B, n_f, 4, 4)`` array pays the page faults of new memory). Both sides run over the same states, as
many on each (:func:`states_for`: a few milliseconds per timed call on either side, so that a shared machine
preempts both alike; a longer call of ours than of Pinocchio's loop would be interrupted more often, and its
best of the runs would carry more of the other processes' time). Rows as :func:`.pairs.bench_robot`'s (µs per
state, ratio = ours / Pinocchio, both sides alternating).
"""

from __future__ import annotations

import numpy as np

from .. import engine
from ..reference.pinocchio import PinocchioReference

__all__ = ["FRAME_PAIRS", "LOOP_STATES", "WORK_PER_CALL", "states_for", "frame_rows"]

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
#: At most this many states per timed call, on both sides.
LOOP_STATES = 500
#: Fewer for large robots: about this many joint-states (states x nv) per timed call.
WORK_PER_CALL = 20_000


def states_for(chain) -> int:
    """The states of each timed call, ours and Pinocchio's alike: ``LOOP_STATES``, fewer on large robots."""
    return max(20, min(LOOP_STATES, WORK_PER_CALL // max(1, chain.nv)))


def _ours(name, chain, s, frame, backend, out=None):
    f = getattr(engine, name)
    q, v, a = s["q"], s["v"], s["a"]
    calls = {"frame_poses": lambda: f(chain, q, backend=backend, out=out),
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
    n = min(states_for(chain), s["q"].shape[0])
    mine = {k: np.ascontiguousarray(s[k][:n]) for k in ("q", "v", "a")}
    rows = [np.ascontiguousarray(ref.to_pin_q(s["q"][:n]))] + [
        np.ascontiguousarray(ref.to_pin_v(s[k][:n])) for k in ("v", "a")]
    fns, keys = [], []
    for k in FRAME_PAIRS:
        fns += [_ours(k, chain, mine, frame, backend), _pinocchio(k, ref, rows, fid)]
        keys.append((k, False))
    poses = np.empty((n, chain.n_frames, 4, 4))
    fns += [_ours("frame_poses", chain, mine, frame, backend, out=poses), _pinocchio("frame_poses", ref, rows, fid)]
    keys.append(("frame_poses", True))
    t = interleaved(fns, repeat)
    return [row(chain, n, backend, k, threads, FRAME_PAIRS[k], 1, True, reused, t[2 * i], t[2 * i + 1], n)
            for i, (k, reused) in enumerate(keys)]
