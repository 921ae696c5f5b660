#!/usr/bin/env python3
"""Urdf2casadi 1.0.0: mass_matrix of reduced.urdf differs from the expected value.

Found and reduced by phasescrew 0.1.0 (phasescrew reduce z1 --peer urdf2casadi).
Needs only: urdf2casadi, numpy. Run: python reproduce.py
Exit status 1 while the values differ (the bug is there), 0 once they agree.
"""
import os
import sys

import numpy as np
from urdf2casadi import urdfparser as u2c

URDF = os.path.join(os.path.dirname(os.path.abspath(__file__)), "reduced.urdf")
GRAVITY = [0.0, 0.0, -9.81]
TOLERANCE = 1e-09
ROOT, TIP = 'world', 'gripperMover'   # the chain from the root link to the deepest link

# The state, in urdf2casadi's order of the moving joints: joint6:
q = [0.0]

# The expected value is Pinocchio 4.1.0's value (the reference of phasescrew's checks) at this state.
EXPECTED = np.array([
    [0.0012000000000000001],
])

parser = u2c.URDFparser()
parser.from_file(URDF)
zeros = np.zeros(len(q))

value = np.array(parser.get_inertia_matrix_crba(ROOT, TIP)(q).full())

np.set_printoptions(precision=17, suppress=False)
print()                                     # after anything the library printed
print("Urdf2casadi:", value)
print("expected:", EXPECTED)
difference = float(np.max(np.abs(np.asarray(value, dtype=float) - EXPECTED)))
limit = TOLERANCE * max(1.0, float(np.max(np.abs(EXPECTED))))
print(f"largest difference {difference:.3g} (agreement: at most {limit:.3g})")
if difference > limit:
    print("Urdf2casadi differs from the expected value: the bug is there")
    sys.exit(1)
print("Urdf2casadi agrees with the expected value")
sys.exit(0)
