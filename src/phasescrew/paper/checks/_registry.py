"""The registry of checks: one :class:`Check` per equation and reading, in registration order."""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Callable

import numpy as np

from ...model.record import Chain
from ..robot_states import RobotStates

__all__ = ["TOLERANCE", "GAINS", "Check", "CHECKS", "check", "NOT_EVALUATED"]

TOLERANCE = 1e-9

#: Tables 2 and 4 (identical for both robots).
GAINS = {"K": 1.0, "KS": 10.0, "Kp": 25.0, "Kv": 25.0}


Result = tuple  # (value, reference, floor)


@dataclass(frozen=True)
class Check:
    """One equation in one reading: ``fn(ctx) -> (value, reference, floor)`` on the states of ``ctx``.

    ``robots`` selects the robots it applies to, among the fixed-base ones
    unless ``floating`` (then among the free-base ones only): the checks of
    the paper's 1-DoF forms never see a free base.
    """

    eq: str
    form: str
    note: str
    fn: Callable[[RobotStates], Result]
    robots: Callable[[Chain], bool] = lambda c: True
    home: bool = False
    floating: bool = False

    def __post_init__(self) -> None:
        chosen, floating = self.robots, self.floating
        object.__setattr__(self, "robots", lambda c: bool(c.floating_base) == floating and chosen(c))


CHECKS: list[Check] = []


def check(eq, form, note, *, robots=None, home=False, floating=False):
    def deco(fn):
        CHECKS.append(Check(eq, form, note, fn, robots or (lambda c: True), home, floating))
        return fn
    return deco


def _is(*names):
    return lambda c: c.name in names


def _tree(c: Chain) -> bool:
    return not c.is_serial


def _has_revolute(c: Chain) -> bool:
    return any(t != "prismatic" for t in c.joint_types)


def _revolute(c: Chain) -> np.ndarray:
    return np.array([t != "prismatic" for t in c.joint_types])


K, KS, KP, KV = GAINS["K"], GAINS["KS"], GAINS["Kp"], GAINS["Kv"]
P_ = "as printed"


NOT_EVALUATED = {
    "29-31": "definitions (the momentum co-screw (j; p), the evaluation map P(V) = P^T V, N as a map "
             "se(3) -> se*(3)); used by eqs. 28, 33-35.",
    "50": "the definition of the Lyapunov function V = 1/2 S x- S (= 1/2 S^2 for scalars).",
}
