"""Robots and their Pinocchio reference values, computed once per robot per session.

The reference values come from the one reference path,
:meth:`phasescrew.reference.PinocchioReference.evaluate` -- the same call
:func:`phasescrew.validate` makes -- on seeded random states; the fixture
``robot_case`` of ``conftest.py`` builds a :class:`Case` per robot and skips,
with the reason, where there is nothing to compare (Pinocchio refuses the
file, no moving joint).
"""

from __future__ import annotations

import functools
import warnings
from dataclasses import dataclass

import numpy as np

import phasescrew as ps
from phasescrew.reference import PinocchioReference
from phasescrew.reference.metrics import draw_states
from phasescrew.reference.quantities import BY_NAME, DYNAMICS_NAMES

SAMPLES = 12          # random states per robot in the Pinocchio comparisons
SEED = 20261213
#: States per robot on a free base (even states near the origin, odd ones 10 m to 1 km away, see draw_states).
FLOATING_SAMPLES = 6


@functools.lru_cache(maxsize=None)
def all_robot_names() -> tuple[str, ...]:
    return tuple(ps.robot_names())


@functools.lru_cache(maxsize=None)
def mimic_robot_names() -> tuple[str, ...]:
    """The robots whose URDF has ``<mimic>`` tags."""
    return tuple(n for n in all_robot_names() if "<mimic" in ps.robot_path(n).read_text(errors="replace"))


class NothingToCompare(Exception):
    """The robot cannot be compared with Pinocchio (the reason is the message)."""


@dataclass
class Case:
    name: str
    chain: ps.Chain
    ref: PinocchioReference
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    values: dict          # every quantity of the registry (the (q, p) ones unless M is singular), "p", "home_inertias"

    @functools.cached_property
    def mass_scale(self) -> float:
        return float(np.max(np.abs(self.values["mass_matrix"])))

    @functools.cached_property
    def cond(self) -> float:
        return float(np.max(np.linalg.cond(self.values["mass_matrix"])))

    def inputs(self) -> dict:
        return {"q": self.q, "v": self.v, "a": self.a, "tau": self.tau, "p": self.values["p"]}


def _pinocchio_loads(path) -> bool:
    import pinocchio as pin
    try:
        pin.buildModelFromUrdf(str(path))
        return True
    except Exception:  # noqa: BLE001 - Pinocchio raises several kinds
        return False


def load_case(name: str, *, floating_base: bool = False, mimic: bool = False) -> Case:
    """The robot, seeded random states and Pinocchio's values; raises :class:`NothingToCompare`.

    ``floating_base`` / ``mimic`` load it on a free root / with coupled mimic
    joints (Pinocchio's free-flyer model, its uncoupled model with the
    coupling matrix); :data:`FLOATING_SAMPLES` states on a free root.
    """
    path = ps.robot_path(name)
    if not _pinocchio_loads(path):
        raise NothingToCompare(f"{name}: Pinocchio does not load {path.name}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        chain = ps.load_robot(name, floating_base=floating_base, mimic=mimic)   # loads whenever Pinocchio does
    if chain.dof == 0:
        raise NothingToCompare(f"{name}: no moving joint")
    ref = PinocchioReference(chain)
    st = draw_states(chain, FLOATING_SAMPLES if floating_base else SAMPLES, SEED)
    q, v, a, tau = st["q"], st["v"], st["a"], st["tau"]
    regular = not chain.singular_joints
    wanted = [k for k in DYNAMICS_NAMES if regular or not BY_NAME[k].needs_regular_mass]
    try:
        values = ref.evaluate(q, v, a, tau, quantities=wanted)
    except np.linalg.LinAlgError:           # M numerically singular where the loader saw no massless subtree
        wanted = [k for k in wanted if not BY_NAME[k].needs_regular_mass]
        values = ref.evaluate(q, v, a, tau, quantities=wanted)
    values["home_inertias"] = ref.home_inertias()
    return Case(name, chain, ref, q, v, a, tau, values)


TOL = 1e-10
EPS = float(np.finfo(float).eps)


def assert_engine_matches(case: Case, quantity: str, backend: str | None = None) -> None:
    """The engine's ``quantity`` (on ``backend``, default the process-wide one) on the case's states within 1e-10
    of Pinocchio's, ``max(1e-10, 10 cond(M) eps)`` for the quantities that solve ``M v = p`` (skipped, with the
    reason, where M is singular)."""
    import pytest
    from phasescrew.reference.metrics import natural_floor, relative_errors
    spec = BY_NAME[quantity]
    tol = TOL
    if spec.needs_regular_mass:
        if case.chain.singular_joints:
            pytest.skip(f"{case.name}: M is singular (massless subtree of {', '.join(case.chain.singular_joints)}): "
                        f"{quantity} solves M v = p")
        if quantity not in case.values:
            pytest.skip(f"{case.name}: Pinocchio's M is numerically singular: {quantity} solves M v = p")
        tol = max(TOL, 10 * case.cond * EPS)
    inputs = case.inputs()
    ours = getattr(ps, quantity)(case.chain, *(inputs[a] for a in spec.arguments), backend=backend)
    err, _ = relative_errors(ours, case.values[quantity], natural_floor(quantity, case.mass_scale))
    assert err.max() <= tol, f"{case.name}: {quantity} ({backend or 'default'} backend) relative error " \
                             f"{err.max():.3e} > {tol:.1e}"
