#!/usr/bin/env python3
"""PyBullet 3.2.7: mass_matrix of reduced.urdf differs from the expected value.

Found and reduced by phasescrew 0.1.0 (phasescrew reduce xarm7 --peer pybullet).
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

# The state, in PyBullet's order of the moving joints: joint7:
q = [0.0]

# The expected value follows from the URDF by hand:
#   one link moves (`link7`, carried by joint `joint7`, revolute; m = 1, I about c = diag(0.0001, 0.0001, 0.0001))
#   M = a.I a + m |a x c|^2 = 0.0001 + 1 * 0 (in joint `joint7`'s frame: a = (0, 0, 1), c = (0, 0, 0))
#   = (0.0001), as Pinocchio gives
EXPECTED = np.array([
    [0.0001],
])

client = p.connect(p.DIRECT)
# As PyBullet's users load a URDF whose inertias they want used (without the flag PyBullet recomputes them
# from the collision shapes): the root link fixed to the world at the origin.
body = p.loadURDF(URDF, useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE)
p.setGravity(*GRAVITY)
zeros = [0.0] * len(q)

value = np.array(p.calculateMassMatrix(body, q))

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
