"""The diagnosis on a chain read from MJCF: no URDF to edit, so the readings of the outputs and of the chain's own
numbers only, on ball, free and composed joints.

Each implementation is phasescrew's engine with one mix-up built in, written here from its definition (the
centre of mass of the moving bodies and of a welded one, a coordinate negated, a rotor inertia, gravity's sign,
the WORLD Jacobian for the LOCAL one); the diagnosis must name that mix-up first, as an explanation, and never
propose a URDF edit.
"""

from __future__ import annotations

import types
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.reference.quantities import VALUE_FUNCTIONS

pytest.importorskip("pinocchio")

#: A stand welded to the world (2 kg at 0.5 m: Pinocchio's centre of mass leaves it out), an arm whose slide and
#: hinge sit off its origin, a ball wrist, a free box with a hinged lid.
ROBOT = """<mujoco model="welded">
  <worldbody>
    <body name="stand" pos="0 0 0.5"><inertial pos="0 0 0" mass="2" diaginertia="0.1 0.1 0.1"/>
      <body name="arm" pos="0 0 0.1" euler="20 0 0">
        <joint name="slide" type="slide" axis="0 0 1" pos="0.05 0 0" ref="0.1"/>
        <joint name="hinge" axis="1 1 0" pos="0 0.05 0"/>
        <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.04"/>
        <body name="wrist" pos="0.4 0 0"><joint name="ball" type="ball" pos="0.02 0 0"/>
          <geom type="ellipsoid" size="0.05 0.08 0.03" pos="0.05 0 0"/></body>
      </body>
    </body>
    <body name="box" pos="1 0 0.2"><freejoint name="free"/><geom type="box" size="0.1 0.2 0.05"/>
      <body name="lid" pos="0 0 0.06"><joint name="lid" axis="0 1 0"/><geom type="box" size="0.1 0.2 0.01"/></body>
    </body>
  </worldbody>
</mujoco>
"""
STAND_MASS, STAND_AT = 2.0, np.array([0.0, 0.0, 0.5])


@pytest.fixture(scope="module")
def chain():
    return ps.load_mjcf(ROBOT)


def _engine(**overrides):
    return types.SimpleNamespace(**{k: overrides.get(k, getattr(engine, k)) for k in VALUE_FUNCTIONS})


def _named(chain, impl, quantities):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = ps.validate(chain, implementation=impl, quantities=quantities, samples=8, seed=5)
    failed = {k: q.diagnosis[0] for k, q in r.quantities.items() if q.status.value == "failed"}
    assert set(failed) == set(quantities), {k: q.status.value for k, q in r.quantities.items() if k in quantities}
    assert not r.diagnostics["diagnosis"]["refused"]          # no variant tried that could not be built
    return failed


def test_the_diagnosis_runs_on_an_mjcf_chain_with_ball_free_and_composed_joints(chain):
    from phasescrew.diagnosis.api import unsupported
    assert {"spherical", "floating"} <= set(chain.joint_types)
    assert chain.source_format == "mjcf"
    assert unsupported(chain) is None


def test_a_welded_body_counted_in_the_centre_of_mass_is_named_com_convention_with_the_body(chain):
    m = float(np.sum(chain.masses))

    def com(ch, q):
        return (m * engine.center_of_mass(ch, q) + STAND_MASS * STAND_AT) / (m + STAND_MASS)

    def jcom(ch, q):
        return m / (m + STAND_MASS) * engine.com_jacobian(ch, q)
    for k, top in _named(chain, _engine(center_of_mass=com, com_jacobian=jcom),
                         ["center_of_mass", "com_jacobian"]).items():
        assert (top["hypothesis"], top["target"], top["explains"]) == ("com_convention", "stand", True), (k, top)
        assert "bodies welded to the world (2 kg)" in top["evidence"]


@pytest.mark.parametrize("mix_up", ["axis_sign", "armature", "gravity", "frame_reference"])
def test_a_reading_of_the_outputs_is_named_first_on_an_mjcf_chain(chain, mix_up):
    j = chain.index("hinge")
    c = chain.v_index[j]
    s = np.where(np.arange(chain.nv) == c, -1.0, 1.0)
    plants = {
        "axis_sign": (dict(mass_matrix=lambda ch, q: s[:, None] * engine.mass_matrix(ch, q) * s,
                           gravity_torque=lambda ch, q: s * engine.gravity_torque(ch, q)),
                      ["mass_matrix", "gravity_torque"], "hinge"),
        "armature": (dict(mass_matrix=lambda ch, q: engine.mass_matrix(ch, q) + 0.3 * np.diag(s < 0)),
                     ["mass_matrix"], "hinge"),
        "gravity": (dict(gravity_torque=lambda ch, q: -engine.gravity_torque(ch, q)), ["gravity_torque"], None),
        "frame_reference": (dict(frame_jacobian=lambda ch, q, frame, reference="LOCAL": engine.frame_jacobian(
            ch, q, frame, "WORLD" if str(reference).upper() == "LOCAL" else reference)), ["frame_jacobian_local"],
            None),
    }
    overrides, quantities, target = plants[mix_up]
    for k, top in _named(chain, _engine(**overrides), quantities).items():
        assert (top["hypothesis"], top["explains"]) == (mix_up, True), (k, top)
        if target:
            assert target in (top["target"] if isinstance(top["target"], list) else [top["target"]]), top
