"""Pinocchio's model assembled from a chain's data (the reference on MJCF) against Pinocchio's own URDF reading.

On a URDF robot both models exist: ``buildModelFromXML`` of the file and :func:`model_from_chain` of the chain
phasescrew read from it. Every reference quantity must agree to rounding: then the builder (placements, aligned
joint frames, inertias moved into the joint frames, depth-first order, mimic joints uncoupled) is Pinocchio's
reading of the same bodies, and on MJCF, where only the builder exists, the reference rests on it alone.
"""

from __future__ import annotations

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reference import PinocchioReference, draw_states
from phasescrew.reference.from_chain import model_from_chain

pin = pytest.importorskip("pinocchio")
QUANTITIES = ["mass_matrix", "gravity_torque", "inverse_dynamics", "forward_dynamics", "kinetic_energy",
              "potential_energy", "space_jacobian", "coriolis_matrix"]


def _random(seed: int, **options):
    text = random_urdf(NumpyDraw(np.random.default_rng(seed)), 7, joint_types=("revolute", "continuous", "prismatic",
                       "planar", "floating", "fixed"), massive_root=True, mimic=0.3)
    return ps.load_urdf(text, **options)


@pytest.mark.parametrize("make", [lambda: ps.load_robot("panda"), lambda: ps.load_robot("solo12", floating_base=True),
                                  lambda: _random(2, floating_base=True), lambda: _random(5, mimic=True)],
                         ids=["panda", "solo12-free", "random-tree-free", "random-tree-mimic"])
def test_the_model_built_from_the_chain_is_pinocchios_own_reading_of_the_urdf(make):
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = make()
    own, built = PinocchioReference(chain), PinocchioReference(chain, model=model_from_chain(pin, chain))
    s = draw_states(chain, 4, 1)
    a = own.evaluate(s["q"], s["v"], s["a"], s["tau"], quantities=QUANTITIES)
    b = built.evaluate(s["q"], s["v"], s["a"], s["tau"], quantities=QUANTITIES)
    for k in QUANTITIES:
        assert np.abs(a[k] - b[k]).max() <= 1e-13 * max(1.0, np.abs(a[k]).max()), k


def test_the_armature_enters_every_quantity_of_the_built_model_as_pinocchio_adds_it():
    """With ``Chain.armature`` the reference's M gains it on the diagonal and E_k gains 1/2 a v^2 (Pinocchio's
    ``RevoluteUnaligned`` joint would leave it out of ``computeKineticEnergy``: the builder uses aligned joints)."""
    chain = ps.load_mjcf('<mujoco><worldbody><body><joint axis="0.3 0.4 0.5" armature="0.2"/><geom size="0.1" '
                         'pos="0.2 0 0"/></body></worldbody></mujoco>', armature="model")
    ref = PinocchioReference(chain)
    q, v = np.array([[0.4]]), np.array([[1.5]])
    M = ref.evaluate(q, v, quantities=["mass_matrix", "kinetic_energy"])
    assert M["kinetic_energy"][0] == pytest.approx(0.5 * M["mass_matrix"][0, 0, 0] * 1.5 ** 2, rel=1e-14)
    bare = PinocchioReference(ps.with_armature(chain, "zero")).evaluate(q, quantities=["mass_matrix"])
    assert M["mass_matrix"][0, 0, 0] - bare["mass_matrix"][0, 0, 0] == pytest.approx(0.2, rel=1e-14)
