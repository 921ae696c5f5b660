"""The frame and centroidal pairs of the benchmark: phasescrew's batched calls against Pinocchio's per state.

Pinocchio 4's Python API has no batched frame or centroidal call, so each is called once per state from a
Python loop (its call overhead, about 1 µs, on its side), with the algorithm it needs before the getter (as a
user calls it):

=============================== ===========================================================================
ours                            Pinocchio, per state
=============================== ===========================================================================
``frame_poses`` (every frame)   ``framesForwardKinematics``
``frame_jacobian`` (LOCAL)      ``computeJointJacobians`` + ``getFrameJacobian(LOCAL)``, and
                                ``computeFrameJacobian(LOCAL)`` (the joints that move the frame only)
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

The frame pairs take the robot's deepest frame (:func:`bench_frame`: the most joints above it, an end
effector or a foot; the last such of its default frames). phasescrew's kernels compute a frame's quantities
from the joints that move it alone (:mod:`phasescrew.engine.compiled.frame_kernels`), as Pinocchio's
``computeFrameJacobian`` does, and unlike ``computeJointJacobians`` and ``forwardKinematics``, which visit
every joint: both Jacobian pairs are timed. ``frame_poses`` and ``frame_jacobian`` are also timed into reused
``out=`` arrays (Pinocchio's ``framesForwardKinematics`` writes into its ``Data``, and ``computeFrameJacobian``
returns a small ``6 x nv`` array per state that its allocator recycles; a fresh ``(B, n_f, 4, 4)`` or
``(B, 6, nv)`` array pays the page faults of new memory, and whether it does depends on what the allocator
was given back before it: on tiago_dual, a fresh Jacobian output after the centroidal derivatives' took
1.6 times as long as after the poses', and as the same call into a reused array). Both sides run over the same states, as many on each (:func:`states_for`: a few
milliseconds per timed call on either side, so that a shared machine preempts both alike; a longer call of
ours than of Pinocchio's loop would be interrupted more often, and its best of the runs would carry more of
the other processes' time). Rows as :func:`.pairs.bench_robot`'s (µs per state, ratio = ours / Pinocchio,
both sides alternating).
"""

from __future__ import annotations

import numpy as np

from .. import engine
from ..reference.pinocchio import PinocchioReference

__all__ = ["FRAME_PAIRS", "EXTRA_PAIRS", "LOOP_STATES", "WORK_PER_CALL", "states_for", "bench_frame", "frame_rows"]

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
#: Second pairs of a quantity: ours against another Pinocchio call of the same value.
EXTRA_PAIRS = {"frame_jacobian": "computeFrameJacobian(LOCAL)"}
#: At most this many states per timed call, on both sides.
LOOP_STATES = 500
#: Fewer for large robots: about this many joint-states (states x nv) per timed call.
WORK_PER_CALL = 20_000


def states_for(chain) -> int:
    """The states of each timed call, ours and Pinocchio's alike: ``LOOP_STATES``, fewer on large robots."""
    return max(20, min(LOOP_STATES, WORK_PER_CALL // max(1, chain.nv)))


def bench_frame(chain) -> str:
    """The frame the frame pairs time: of the chain's default frames (else its frames), one with the most joints
    above it, the last such."""
    depth = []
    for j in chain.frame_bodies:
        d = 0
        while j >= 0:
            d, j = d + 1, chain.parents[j]
        depth.append(d)
    names = list(chain.default_frames) or list(chain.frame_names)
    return max(reversed(names), key=lambda f: depth[chain.frame_index(f)])


def _ours(name, chain, s, frame, backend, out=None):
    f = getattr(engine, name)
    q, v, a = s["q"], s["v"], s["a"]
    calls = {"frame_poses": lambda: f(chain, q, backend=backend, out=out),
             "frame_jacobian": lambda: f(chain, q, frame, "LOCAL", backend=backend, out=out),
             "frame_jacobian_dot_v": lambda: f(chain, q, v, frame, "LOCAL_WORLD_ALIGNED", backend=backend),
             "frame_acceleration": lambda: f(chain, q, v, a, frame, "LOCAL_WORLD_ALIGNED", "classical",
                                             backend=backend),
             "center_of_mass": lambda: f(chain, q, backend=backend), "com_jacobian": lambda: f(chain, q, backend=backend),
             "centroidal_momentum_matrix": lambda: f(chain, q, backend=backend),
             "centroidal_momentum": lambda: f(chain, q, v, backend=backend),
             "centroidal_momentum_rate": lambda: f(chain, q, v, a, backend=backend),
             "centroidal_derivatives": lambda: f(chain, q, v, a, backend=backend)}
    return calls[name]


def _pinocchio(name, ref, rows, fid, extra=False):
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
    if extra:
        return loop(lambda q, v, a: pin.computeFrameJacobian(m, d, q, fid, LOCAL))
    return loop(steps[name])


def frame_rows(chain, s, backend: str, threads: int, repeat: int, interleaved, row) -> list[dict]:
    """The pairs of the module docstring for one robot (``interleaved`` and ``row``: :mod:`.pairs`' helpers)."""
    ref = PinocchioReference(chain)
    frame = bench_frame(chain)
    fid = ref.model.getFrameId(frame, ref.pin.FrameType.BODY)
    n = min(states_for(chain), s["q"].shape[0])
    mine = {k: np.ascontiguousarray(s[k][:n]) for k in ("q", "v", "a")}
    rows = [np.ascontiguousarray(ref.to_pin_q(s["q"][:n]))] + [
        np.ascontiguousarray(ref.to_pin_v(s[k][:n])) for k in ("v", "a")]
    fns, keys = [], []
    for k in FRAME_PAIRS:
        fns += [_ours(k, chain, mine, frame, backend), _pinocchio(k, ref, rows, fid)]
        keys.append((k, FRAME_PAIRS[k], False))
    for k in EXTRA_PAIRS:
        fns += [_ours(k, chain, mine, frame, backend), _pinocchio(k, ref, rows, fid, extra=True)]
        keys.append((k, EXTRA_PAIRS[k], False))
    poses, jac = np.empty((n, chain.n_frames, 4, 4)), np.empty((n, 6, chain.nv))
    fns += [_ours("frame_poses", chain, mine, frame, backend, out=poses), _pinocchio("frame_poses", ref, rows, fid)]
    keys.append(("frame_poses", FRAME_PAIRS["frame_poses"], True))
    for peer, extra in ((FRAME_PAIRS["frame_jacobian"], False), (EXTRA_PAIRS["frame_jacobian"], True)):
        fns += [_ours("frame_jacobian", chain, mine, frame, backend, out=jac),
                _pinocchio("frame_jacobian", ref, rows, fid, extra=extra)]
        keys.append(("frame_jacobian", peer, True))
    t = interleaved(fns, repeat)
    return [row(chain, n, backend, k, threads, peer, 1, True, reused, t[2 * i], t[2 * i + 1], n)
            for i, (k, peer, reused) in enumerate(keys)]
