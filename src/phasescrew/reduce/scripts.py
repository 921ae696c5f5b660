"""``reproduce.py``: the disagreement at one state, in the peer's own Python API and numpy, nothing else.

The script loads ``reduced.urdf`` (beside it) the way the peer's users do, computes the quantity at the
example's state (:mod:`.example`), prints the peer's value beside the expected one, and exits 1 while they
differ by more than ``TOLERANCE`` times ``max(1, max |expected|)``, 0 once they agree. The state and the
expected value are written in the peer's own order of the moving joints (named in the script); the expected
value is a number, with how it follows from the URDF (the one-link formula, or "Pinocchio's value").

Each peer has its lines here (:data:`PEER_SCRIPTS`): how it loads a URDF and how it computes each quantity,
the calls of its adapter in :mod:`phasescrew.peers` without the adapter. For an implementation (not a peer)
the script loads the file with :func:`phasescrew.load_urdf` (an implementation's functions take the
:class:`~phasescrew.Chain`) and calls the implementation as the protocol does.
"""

from __future__ import annotations

import inspect

import numpy as np

from .._version import __version__
from ..errors import InvalidInputError
from ..peers.urdf2casadi import serial_path
from ..reference import captured_output
from ..reference.quantities import ARGUMENTS
from .document import Document

__all__ = ["script", "PEER_SCRIPTS", "peer_order", "TOLERANCE", "supported"]

#: The agreement ``reproduce.py`` asks for: ``max |value - expected| <= TOLERANCE * max(1, max |expected|)``.
TOLERANCE = 1e-9


def _list(x) -> str:
    return "[" + ", ".join(repr(float(v)) for v in np.asarray(x, dtype=float).ravel()) + "]"


def _array(x) -> str:
    x = np.asarray(x, dtype=float)
    if x.ndim == 0:
        return f"np.array({float(x)!r})"
    if x.ndim == 1:
        return f"np.array({_list(x)})"
    rows = ",\n    ".join(_list(r) for r in x)
    return f"np.array([\n    {rows},\n])"


_PYBULLET_IMPORT = "import pybullet as p\n"
_PYBULLET_LOAD = """\
client = p.connect(p.DIRECT)
# As PyBullet's users load a URDF whose inertias they want used (without the flag PyBullet recomputes them
# from the collision shapes): the root link fixed to the world at the origin.
body = p.loadURDF(URDF, useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE)
p.setGravity(*GRAVITY)
zeros = [0.0] * len(q)
"""

_PYBULLET = {
    "mass_matrix": "value = np.array(p.calculateMassMatrix(body, q))",
    "gravity_torque": "value = np.array(p.calculateInverseDynamics(body, q, zeros, zeros))",
    "bias_force": "value = np.array(p.calculateInverseDynamics(body, q, v, zeros))",
    "inverse_dynamics": "value = np.array(p.calculateInverseDynamics(body, q, v, a))",
    "forward_dynamics": """\
# PyBullet has no forward-dynamics call: M^-1 (tau - h) from its own mass matrix and inverse dynamics
M = np.array(p.calculateMassMatrix(body, q))
h = np.array(p.calculateInverseDynamics(body, q, v, zeros))
value = np.linalg.solve(M, np.array(tau) - h)""",
    "space_jacobian": """\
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
    value[:, k] = np.vstack([ang, lin])[:, k]       # (angular; linear)""",
}

_RTB_IMPORT = "import roboticstoolbox as rtb\nfrom roboticstoolbox.models.URDF.URDFRobot import URDF_file\n"
_RTB_LOAD = """\
links, name, _ = URDF_file(URDF)           # the toolbox's URDF reader (Robot.URDF, without the deprecation)
robot = rtb.Robot(links, name=name)
for link in robot.links:                   # no motor inertia or friction (the URDF gives none)
    if link.isjoint:
        link.Jm, link.B, link.Tc = 0.0, 0.0, [0.0, 0.0]
zeros = np.zeros(len(q))
"""

_RTB = {
    "mass_matrix": "value = np.array(robot.inertia(q))",
    "gravity_torque": "value = np.array(robot.gravload(q, gravity=GRAVITY)).ravel()",
    "bias_force": "value = np.array(robot.rne(q, v, zeros, gravity=GRAVITY)).ravel()",
    "inverse_dynamics": "value = np.array(robot.rne(q, v, a, gravity=GRAVITY)).ravel()",
    "forward_dynamics": "value = np.array(robot.accel(q, v, tau, gravity=GRAVITY)).ravel()",
    "coriolis_matrix": "value = np.array(robot.coriolis(q, v))",
    "space_jacobian": """\
# Each joint's column: the last column of jacob0 of the joint's child link (v; w at that link's origin),
# moved to the world origin and written (w; v)
value = np.zeros((6, len(q)))
for k, name in enumerate(CHILD_LINKS):
    link = robot.link_dict[name]
    col = np.array(robot.jacob0(q, end=link))[:, -1]
    o = np.array(robot.fkine(q, end=link).t)
    value[:3, k], value[3:, k] = col[3:], col[:3] - np.cross(col[3:], o)""",
}

_U2C_IMPORT = "from urdf2casadi import urdfparser as u2c\n"
_U2C_LOAD = """\
parser = u2c.URDFparser()
parser.from_file(URDF)
zeros = np.zeros(len(q))
"""

_U2C = {
    "mass_matrix": "value = np.array(parser.get_inertia_matrix_crba(ROOT, TIP)(q).full())",
    "gravity_torque": "value = np.array(parser.get_gravity_rnea(ROOT, TIP, GRAVITY)(q).full()).ravel()",
    "bias_force": "value = np.array(parser.get_inverse_dynamics_rnea(ROOT, TIP, gravity=GRAVITY)(q, v, zeros).full()).ravel()",
    "inverse_dynamics": "value = np.array(parser.get_inverse_dynamics_rnea(ROOT, TIP, gravity=GRAVITY)(q, v, a).full()).ravel()",
    "forward_dynamics": "value = np.array(parser.get_forward_dynamics_aba(ROOT, TIP, gravity=GRAVITY)(q, v, tau).full()).ravel()",
}

#: peer -> (its display name, the PyPI distributions the script needs, how it loads the URDF, quantity -> lines,
#: its imports).
PEER_SCRIPTS = {
    "pybullet": ("PyBullet", ("pybullet", "numpy"), _PYBULLET_LOAD, _PYBULLET, _PYBULLET_IMPORT),
    "rtb": ("the Robotics Toolbox for Python", ("roboticstoolbox-python", "numpy"), _RTB_LOAD, _RTB, _RTB_IMPORT),
    "urdf2casadi": ("urdf2casadi", ("urdf2casadi", "numpy"), _U2C_LOAD, _U2C, _U2C_IMPORT),
}


def supported(peer: str) -> tuple:
    """The quantities ``reproduce.py`` can compute for ``peer`` (empty when it has no script)."""
    entry = PEER_SCRIPTS.get(peer)
    return tuple(entry[3]) if entry else ()


def peer_order(adapter, chain) -> np.ndarray:
    """Where each of the chain's joints sits in the peer's own coordinates: ``peer[order] = ours``."""
    with captured_output():                       # what the peer prints loading the file: in the report already
        state = adapter.prepare(chain)
    try:
        return np.asarray(state.v_index, dtype=int)
    finally:
        close = getattr(state, "close", None)
        if callable(close):
            close()


def _to_peer(x: np.ndarray, order: np.ndarray, quantity: str) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    out = np.zeros_like(x)
    if quantity in ("mass_matrix", "coriolis_matrix"):
        out[np.ix_(order, order)] = x
    elif quantity == "space_jacobian":
        out[:, order] = x
    elif x.ndim == 1:
        out[order] = x
    else:
        out = x
    return out


def _expected_comment(ex, pinocchio: str) -> str:
    if ex.formula:
        lines = ["# The expected value follows from the URDF by hand:"] + [f"#   {line}" for line in ex.formula]
    else:
        lines = [f"# The expected value is {pinocchio}'s value (the reference of phasescrew's checks) at this state."]
    return "\n".join(lines)


def _tail(who: str) -> str:
    return f"""
np.set_printoptions(precision=17, suppress=False)
print()                                     # after anything the library printed
print("{who}:", value)
print("expected:", EXPECTED)
difference = float(np.max(np.abs(np.asarray(value, dtype=float) - EXPECTED)))
limit = TOLERANCE * max(1.0, float(np.max(np.abs(EXPECTED))))
print(f"largest difference {{difference:.3g}} (agreement: at most {{limit:.3g}})")
if difference > limit:
    print("{who} differs from the expected value: the bug is there")
    sys.exit(1)
print("{who} agrees with the expected value")
sys.exit(0)
"""


def _state_lines(ex, order: np.ndarray | None, joint_words: str) -> str:
    lines = [f"# The state, in {joint_words}:"]
    for name in ARGUMENTS[ex.quantity]:
        x = np.asarray(ex.state[name], dtype=float)
        lines.append(f"{name} = {_list(_to_peer(x, order, 'v') if order is not None else x)}")
    return "\n".join(lines)


def script(reduction, ex, *, peer: str | None, spec: str | None, pinocchio: str, versions: dict,
           chain, adapter=None) -> str:
    """The text of ``reproduce.py`` for ``reduction`` and its example ``ex`` (module docstring).

    ``peer``: the peer's short name (its own API), else ``spec`` names the implementation (``module[:attr]``);
    ``pinocchio``: how the expected value's source is named (``"Pinocchio 4.1.0"``); ``versions``: the
    versions the disagreement was found with, for the docstring.
    """
    q = ex.quantity
    gravity = _list(chain.gravity)
    header_words = f"{q} of reduced.urdf differs from the expected value"
    needs: tuple[str, ...]
    if peer is not None:
        if q not in supported(peer):
            raise InvalidInputError(f"reproduce.py for {peer} computes {', '.join(supported(peer)) or 'nothing'}, not "
                                    f"{q} (use --implementation {peer} for a script through phasescrew's adapter)")
        display, needs, load, calls, imports = PEER_SCRIPTS[peer]
        order = peer_order(adapter, chain)
        names = [str(chain.joint_names[j]) for j in np.argsort(order)]
        joint_words = f"{display}'s order of the moving joints: {', '.join(str(n) for n in names)}"
        expected = _to_peer(ex.expected, order, q)
        extra = ""
        if peer == "rtb":
            joints = Document(chain.urdf_text).joints()
            extra = f"CHILD_LINKS = {[Document.child_of(joints[n]) for n in names]!r}   # each joint's child link\n"
        if peer == "urdf2casadi":
            root, tip, _ = serial_path(chain)
            extra = f"ROOT, TIP = {root!r}, {tip!r}   # the chain from the root link to the deepest link\n"
        body = load + "\n" + calls[q] + "\n"
        who = display[0].upper() + display[1:]
        version = versions.get(peer, "")
        head = f"{display} {version}".strip()
        head = head[0].upper() + head[1:]
    else:
        module, _, attr = str(spec).partition(":")
        needs = ("phasescrew", "numpy", module.split(".")[0])
        joint_words = f"phasescrew's order of the joints: {', '.join(chain.joint_names)}"
        order = None
        expected = ex.expected
        extra = ""
        imports, body = _implementation_lines(reduction.implementation, module, attr, q)
        who = "The implementation"
        head = f"The implementation {spec}"
    command = f"--peer {peer}" if peer is not None else f"--implementation {spec}"
    doc = f'''#!/usr/bin/env python3
"""{head}: {header_words}.

Found and reduced by phasescrew {__version__} (phasescrew reduce {reduction.robot} {command}).
Needs only: {", ".join(needs)}. Run: python reproduce.py
Exit status 1 while the values differ (the bug is there), 0 once they agree.
"""
import os
import sys

import numpy as np
{imports}
URDF = os.path.join(os.path.dirname(os.path.abspath(__file__)), "reduced.urdf")
GRAVITY = {gravity}
TOLERANCE = {TOLERANCE!r}
{extra}
{_state_lines(ex, order, joint_words)}

{_expected_comment(ex, pinocchio)}
EXPECTED = {_array(expected)}

{body}'''
    return doc + _tail(who)


def _implementation_lines(impl, module: str, attr: str, quantity: str) -> tuple[str, str]:
    args = ", ".join(ARGUMENTS[quantity])
    batched = bool(getattr(impl, "batched", True))
    call_args = ", ".join(f"np.array([{a}])" for a in ARGUMENTS[quantity]) if batched else \
        ", ".join(f"np.array({a})" for a in ARGUMENTS[quantity])
    pick = "[0]" if batched else ""
    imports = ["import phasescrew"]
    lines = []
    if attr:
        imports.append(f"from {module} import {attr.split('.')[0]} as implementation")
        for part in attr.split(".")[1:]:
            lines.append(f"implementation = implementation.{part}")
    else:
        imports.append(f"import {module} as implementation")
    lines += ["chain = phasescrew.load_urdf(URDF)     # the Chain the implementation's functions take"]
    if isinstance(impl, type):
        try:
            inspect.signature(impl).bind(object())
            lines.append("obj, context = implementation(chain), chain")
        except (TypeError, ValueError):
            lines.append("obj, context = implementation(), chain")
    elif callable(getattr(impl, "prepare", None)):
        lines.append("obj, context = implementation, implementation.prepare(chain)")
    else:
        lines.append("obj, context = implementation, chain")
    lines.append(f"value = np.asarray(obj.{quantity}(context, {call_args}), dtype=float){pick}   # ({args})")
    return "\n".join(imports) + "\n", "\n".join(lines) + "\n"
