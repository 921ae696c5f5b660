"""Derivative faults are named where a person reads them: ``phasescrew diagnose`` (exit 0), the validate
report's cause column, and the pytest plugin's message.

Each implementation below carries one planted fault per derivative quantity, built here from phasescrew's
engine by an independent operation (a transpose, a term left out, differences of its own values, the free
base's coordinates reordered or taken along a world-frame twist built here from the quaternion); the
expected answer is the fault's name. One validate and one ``diagnose`` per implementation.
"""

from __future__ import annotations

import io
import sys
import types
import warnings
from xml.etree import ElementTree as ET

import numpy as np
import pinocchio  # noqa: F401 - imported before pytester's in-process run (it restores sys.modules after it)
import pytest

import phasescrew as ps
from phasescrew import engine as E
from phasescrew.cli import main
from phasescrew.report import render
from phasescrew.report.shown import shown
from phasescrew.report.junit import validate_cases
from phasescrew.model.random_urdf import NumpyDraw, random_urdf

pytest_plugins = ["pytester"]
ns = types.SimpleNamespace


def _differences(c, f, q, h, central=False):
    """Differences of ``f`` along the tangent, written here: forward (or central) with step ``h``."""
    eye = np.eye(c.nv)
    f0 = f(q)
    cols = [((f(E.integrate(c, q, h * eye[k])) - (f(E.integrate(c, q, -h * eye[k])) if central else f0))
             / (2 * h if central else h)) for k in range(c.nv)]
    return np.stack(cols, axis=-1)


class FixedBaseFaults:
    """ur5: dtau_dq transposed, dM_dq transposed, dFD_dq without its velocity terms, dg_dq forward differences
    (undeclared)."""

    @staticmethod
    def dtau_dq(c, q, v, a):
        return np.swapaxes(E.inverse_dynamics_derivatives(c, q, v, a)[0], -1, -2)

    @staticmethod
    def dM_dq(c, q):
        return np.swapaxes(E.mass_matrix_derivative(c, q), -1, -2)

    @staticmethod
    def dFD_dq(c, q, v, tau):
        a = E.forward_dynamics(c, q, v, tau)
        static = E.gravity_torque_derivative(c, q)
        dMa = np.einsum("bijk,bj->bik", E.mass_matrix_derivative(c, q), a)
        return -np.linalg.inv(E.mass_matrix(c, q)) @ (static + dMa)          # the velocity terms left out

    @staticmethod
    def dg_dq(c, q):
        return _differences(c, lambda x: E.gravity_torque(c, x), q, 1e-6)


class MoreFixedBaseFaults:
    """ur5: dtau_dq without dM/dq . a; dtau_dv forward differences (undeclared; central ones of tau, quadratic in
    v, would be exact)."""

    @staticmethod
    def dtau_dq(c, q, v, a):
        return E.inverse_dynamics_derivatives(c, q, v, np.zeros_like(a))[0]

    @staticmethod
    def dtau_dv(c, q, v, a):
        eye = np.eye(c.nv)
        f0 = E.inverse_dynamics(c, q, v, a)
        return np.stack([(E.inverse_dynamics(c, q, v + 1e-5 * eye[k], a) - f0) / 1e-5 for k in range(c.nv)], axis=-1)


FIXED = {FixedBaseFaults: {"dtau_dq": "transposed", "dM_dq": "transposed", "dFD_dq": "dropped_velocity_terms",
                           "dg_dq": "finite_difference"},
         MoreFixedBaseFaults: {"dtau_dq": "dropped_dM_dq_term", "dtau_dv": "finite_difference"}}


def _world(q, nv):
    """``(B, nv, nv)``: the identity with ``Ad(T^-1)`` on the free base ((omega; v) order), from the quaternion."""
    x, y, z, w = (q[:, 3 + i] / np.linalg.norm(q[:, 3:7], axis=1) for i in range(4))
    R = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                  np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                  np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)
    p = q[:, :3]
    P = np.zeros((len(q), 3, 3))
    P[:, 0, 1], P[:, 0, 2], P[:, 1, 2] = -p[:, 2], p[:, 1], -p[:, 0]
    P = P - np.swapaxes(P, 1, 2)
    A = np.tile(np.eye(nv), (len(q), 1, 1))
    Rt = np.swapaxes(R, 1, 2)
    A[:, :3, :3], A[:, 3:6, 3:6], A[:, 3:6, :3] = Rt, Rt, -Rt @ P
    return A


class FreeBaseFaults:
    """A random free tree: dtau_dq's base columns in (v; omega) order; dtau_dv's along the world-frame twist;
    dFD_dv's base rows and columns in (v; omega) order; dg_dq's base columns along the world-frame twist."""

    @staticmethod
    def _order(c):
        return np.r_[3:6, 0:3, 6:c.nv]

    @classmethod
    def dtau_dq(cls, c, q, v, a):
        return E.inverse_dynamics_derivatives(c, q, v, a)[0][..., cls._order(c)]

    @staticmethod
    def dtau_dv(c, q, v, a):
        return E.inverse_dynamics_derivatives(c, q, v, a)[1] @ _world(q, c.nv)

    @classmethod
    def dFD_dv(cls, c, q, v, tau):
        o = cls._order(c)
        return E.forward_dynamics_derivatives(c, q, v, tau)[1][:, o][:, :, o]

    @staticmethod
    def dg_dq(c, q):
        return E.gravity_torque_derivative(c, q) @ _world(q, c.nv)


FREE = {"dtau_dq": "base_linear_first [free base columns]", "dtau_dv": "world_frame_tangent [free base's columns]",
        "dFD_dv": "base_linear_first [free base rows and columns]", "dg_dq": "world_frame_tangent [free base's columns]"}
FREE_TREE = random_urdf(NumpyDraw(np.random.default_rng(5)), 3, serial=False, joint_types=("revolute",),
                        massive_root=True, name="free_tree")


@pytest.fixture(scope="module", params=[FixedBaseFaults, MoreFixedBaseFaults, FreeBaseFaults], ids=lambda c: c.__name__)
def faulty(request):
    """``(robot, implementation, expected, report)``: one validate per implementation (4 states)."""
    impl = request.param
    robot = ps.load_urdf(FREE_TREE, floating_base=True) if impl is FreeBaseFaults else ps.load_robot("ur5")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = ps.validate(robot, implementation=impl, samples=4)
    return robot, impl, (FREE if impl is FreeBaseFaults else FIXED[impl]), report


def test_each_derivative_fault_is_named_in_the_cause_column_and_the_pytest_message(faulty):
    robot, impl, expected, report = faulty
    cases = {c.name: c for c in validate_cases(report)}
    md = render.to_markdown(report)
    for name, cause in expected.items():
        s = shown(report.quantities[name].diagnosis)
        assert s is not None, (name, s)
        assert s.explains, (name, s)
        assert s.label.startswith(cause), (name, s)
        row = next(line for line in md.splitlines() if line.startswith(f"| {name} |"))
        assert row.rstrip(" |").endswith(s.label)                                  # the cause column
        assert f"diagnosis: {s.label}: " in cases[name].message                    # JUnit and the plugin's message


def _blocks(text: str) -> dict:
    """``phasescrew diagnose``'s output, quantity -> its lines (a block starts at a line ``name: ...``)."""
    out: dict = {}
    name = None
    for line in text.splitlines():
        if not line.startswith(" ") and ": " in line:
            name = line.split(": ", 1)[0]
        if name is not None:
            out.setdefault(name, []).append(line)
    return out


def test_each_derivative_fault_is_named_by_phasescrew_diagnose_with_exit_0(faulty, monkeypatch, tmp_path):
    robot, impl, expected, _ = faulty
    module = types.ModuleType("planted_faults")
    module.Faults = impl
    monkeypatch.setitem(sys.modules, "planted_faults", module)
    argv = ["diagnose", "ur5"]
    if impl is FreeBaseFaults:
        (tmp_path / "free_tree.urdf").write_text(FREE_TREE)
        argv = ["diagnose", str(tmp_path / "free_tree.urdf"), "--floating-base"]
    out, err = io.StringIO(), io.StringIO()
    rc = main(argv + ["--implementation", "planted_faults:Faults", "--samples", "4"], stdout=out, stderr=err)
    assert rc == 0, out.getvalue() + err.getvalue()
    blocks = _blocks(out.getvalue())
    for name, cause in expected.items():
        assert any(line.startswith(f"  shown: {cause}") for line in blocks[name]), (name, blocks.get(name))


def test_the_plugin_message_names_a_transposed_derivative(pytester):
    pytester.makepyfile(planted=(
        "import numpy as np\nimport phasescrew.engine as E\n\n\nclass Transposed:\n"
        "    @staticmethod\n    def dtau_dq(c, q, v, a):\n"
        "        return np.swapaxes(E.inverse_dynamics_derivatives(c, q, v, a)[0], -1, -2)\n"))
    pytester.syspathinsert()
    from importlib import metadata
    plugin = [] if any(ep.name == "phasescrew" for ep in metadata.entry_points(group="pytest11")) else \
        ["-p", "phasescrew.testing.plugin"]
    result = pytester.runpytest(*plugin, "--phasescrew-implementation", "planted:Transposed", "--phasescrew-robots",
                                "ur5", "--phasescrew-samples", "3", "-rf")
    result.stdout.fnmatch_lines(["*ur5: dtau_dq: max relative error * > tolerance 1e-09; *; diagnosis: transposed "
                                 "[[]dtau_dq[]]: dtau_dq agrees with the transpose*"])


# ----------------------------------------------------------------------------- beside a value cause

TREE = random_urdf(NumpyDraw(np.random.default_rng(7)), 4, serial=False, joint_types=("revolute",), name="t7")


def _edited(fn) -> ps.Chain:
    root = ET.fromstring(TREE)
    fn(next(e for e in root if e.tag == "link" and e.get("name") == "link2"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_urdf(ET.tostring(root, encoding="unicode"))


@pytest.fixture(scope="module")
def rpy_ignored():
    return _edited(lambda link: link.find("inertial/origin").set("rpy", "0 0 0"))


@pytest.fixture(scope="module")
def heavier():
    def heavy(link):
        m = link.find("inertial/mass")
        m.set("value", repr(float(m.get("value")) * 1.1))
    return _edited(heavy)


def _shown(impl, name, samples=8):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = ps.validate(TREE, implementation=impl, samples=samples)
    return shown(r.quantities[name].diagnosis), r


def test_a_derivative_fault_beside_an_independent_value_cause_is_named_for_what_it_is(rpy_ignored):
    bad = rpy_ignored
    impl = ns(mass_matrix=lambda c, q: E.mass_matrix(bad, q),
              inverse_dynamics=lambda c, q, v, a: E.inverse_dynamics(bad, q, v, a),
              dtau_dq=lambda c, q, v, a: np.swapaxes(E.inverse_dynamics_derivatives(bad, q, v, a)[0], -1, -2))
    s, r = _shown(impl, "dtau_dq")
    assert shown(r.quantities["mass_matrix"].diagnosis).label == "inertial_rotation [link2]"
    assert s.explains
    assert s.label == "transposed [dtau_dq]"
    assert "inertial_rotation [link2]" in s.sentence()


def test_a_derivative_of_the_same_wrong_model_is_propagated_and_checked(rpy_ignored):
    bad = rpy_ignored
    impl = ns(inverse_dynamics=lambda c, q, v, a: E.inverse_dynamics(bad, q, v, a),
              dtau_dq=lambda c, q, v, a: E.inverse_dynamics_derivatives(bad, q, v, a)[0])
    s, _ = _shown(impl, "dtau_dq")
    assert s.explains
    assert s.label == "propagated [inertial_rotation [link2]]"


def test_derivatives_of_another_model_beside_correct_values_are_not_their_values_derivatives(heavier):
    impl = ns(inverse_dynamics=E.inverse_dynamics,
              dtau_dq=lambda c, q, v, a: E.inverse_dynamics_derivatives(heavier, q, v, a)[0])
    s, _ = _shown(impl, "dtau_dq")
    assert s.explains
    assert s.hypothesis == "not_own_derivative"
    assert "not those of your values" in s.evidence


def test_derivatives_that_follow_their_own_wrong_values_say_so(heavier):
    impl = ns(inverse_dynamics=lambda c, q, v, a: E.inverse_dynamics(heavier, q, v, a),
              dtau_dq=lambda c, q, v, a: E.inverse_dynamics_derivatives(heavier, q, v, a)[0])
    s, r = _shown(impl, "dtau_dq")
    assert not shown(r.quantities["inverse_dynamics"].diagnosis).explains     # a mass 10 % off: outside the catalogue
    assert s.explains
    assert s.hypothesis == "follows_own_values"
    assert "your derivatives follow it" in s.evidence
