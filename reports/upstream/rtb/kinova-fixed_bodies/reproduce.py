#!/usr/bin/env python3
"""The Robotics Toolbox for Python 1.5.0: mass_matrix of reduced.urdf differs from the expected value.

Found and reduced by phasescrew 0.1.0 (phasescrew reduce kinova --peer rtb).
Needs only: roboticstoolbox-python, numpy. Run: python reproduce.py
Exit status 1 while the values differ (the bug is there), 0 once they agree.
"""
import os
import sys

import numpy as np
import roboticstoolbox as rtb
from roboticstoolbox.models.URDF.URDFRobot import URDF_file

URDF = os.path.join(os.path.dirname(os.path.abspath(__file__)), "reduced.urdf")
GRAVITY = [0.0, 0.0, -9.81]
TOLERANCE = 1e-09
CHILD_LINKS = ['j2s6s200_link_6']   # each joint's child link

# The state, in the Robotics Toolbox for Python's order of the moving joints: j2s6s200_joint_6:
q = [0.0]

# The expected value is Pinocchio 4.1.0's value (the reference of phasescrew's checks) at this state.
EXPECTED = np.array([
    [0.0010001],
])

links, name, _ = URDF_file(URDF)           # the toolbox's URDF reader (Robot.URDF, without the deprecation)
robot = rtb.Robot(links, name=name)
for link in robot.links:                   # no motor inertia or friction (the URDF gives none)
    if link.isjoint:
        link.Jm, link.B, link.Tc = 0.0, 0.0, [0.0, 0.0]
zeros = np.zeros(len(q))

value = np.array(robot.inertia(q))

np.set_printoptions(precision=17, suppress=False)
print()                                     # after anything the library printed
print("The Robotics Toolbox for Python:", value)
print("expected:", EXPECTED)
difference = float(np.max(np.abs(np.asarray(value, dtype=float) - EXPECTED)))
limit = TOLERANCE * max(1.0, float(np.max(np.abs(EXPECTED))))
print(f"largest difference {difference:.3g} (agreement: at most {limit:.3g})")
if difference > limit:
    print("The Robotics Toolbox for Python differs from the expected value: the bug is there")
    sys.exit(1)
print("The Robotics Toolbox for Python agrees with the expected value")
sys.exit(0)
