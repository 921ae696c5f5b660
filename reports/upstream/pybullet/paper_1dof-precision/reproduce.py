#!/usr/bin/env python3
"""PyBullet 3.2.7: space_jacobian of reduced.urdf differs from the expected value.

Found and reduced by phasescrew 0.1.0 (phasescrew reduce paper_1dof --peer pybullet).
Needs only: pybullet, numpy. Run: python reproduce.py
Exit status 1 while the values differ (the bug is there), 0 once they agree.
"""
import os
import sys

import numpy as np
import pybullet as p

URDF = os.path.join(os.path.dirname(os.path.abspath(__file__)), "reduced.urdf")
GRAVITY = [0.0, 0.0, -9.81]
TOLERANCE = 1e-09

# The state, in PyBullet's order of the moving joints: theta1:
q = [1.0]

# The expected value follows from the URDF by hand:
#   one link moves (`link1`, carried by joint `theta1`, revolute; m = 1, I about c = diag(0, 0, 0))
#   J = (a; o x a) with a = (0, -1, 0), o = (0, 0, 0) (joint `theta1`'s origin, world frame)
#   = (0, -1, 0, 0, 0, 0), as Pinocchio gives
EXPECTED = np.array([
    [0.0],
    [-1.0],
    [0.0],
    [0.0],
    [0.0],
    [-0.0],
])

client = p.connect(p.DIRECT)
# As PyBullet's users load a URDF whose inertias they want used (without the flag PyBullet recomputes them
# from the collision shapes): the root link fixed to the world at the origin.
body = p.loadURDF(URDF, useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE)
p.setGravity(*GRAVITY)
zeros = [0.0] * len(q)

# Each moving joint's column of the Jacobian of its child link, at the world origin: calculateJacobian takes
# the point as an offset from the link frame along the axes of the link's inertial frame (getLinkState [1], [4])
moving = [i for i in range(p.getNumJoints(body)) if p.getJointInfo(body, i)[2] != p.JOINT_FIXED]
for i, qi in zip(moving, q):
    p.resetJointState(body, i, qi)
value = np.zeros((6, len(q)))
for k, i in enumerate(moving):
    state = p.getLinkState(body, i, computeForwardKinematics=True)
    R = np.array(p.getMatrixFromQuaternion(state[1])).reshape(3, 3)
    local = (-R.T @ np.array(state[4])).tolist()
    lin, ang = p.calculateJacobian(body, i, local, q, zeros, zeros)
    value[:, k] = np.vstack([ang, lin])[:, k]       # (angular; linear)

np.set_printoptions(precision=17, suppress=False)
print()                                     # after anything the library printed
print("PyBullet:", value)
print("expected:", EXPECTED)
difference = float(np.max(np.abs(np.asarray(value, dtype=float) - EXPECTED)))
limit = TOLERANCE * max(1.0, float(np.max(np.abs(EXPECTED))))
print(f"largest difference {difference:.3g} (agreement: at most {limit:.3g})")
if difference > limit:
    print("PyBullet differs from the expected value: the bug is there")
    sys.exit(1)
print("PyBullet agrees with the expected value")
sys.exit(0)
