"""The states of a verdict run and Pinocchio's values at them (:class:`RobotStates`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.record import Chain
from ..reference.metrics import draw_states
from ..reference.pinocchio import EXTRAS, PinocchioReference

__all__ = ["RobotStates"]

#: The names the checks use for Pinocchio's values, and the reference path's names for them.
_KEYS = {"M": "mass_matrix", "C": "coriolis_matrix", "g": "gravity_torque", "rnea": "inverse_dynamics",
         "aba": "forward_dynamics", "KE": "kinetic_energy", "PE": "potential_energy", "J": "space_jacobian",
         "V": "link_twists", "N": "link_inertias"}


def _pinocchio_values(chain: Chain, q, v, a, tau) -> dict:
    """Pinocchio's values at the states, through the one reference path, under the checks' short names."""
    ref = PinocchioReference(chain)
    out = ref.evaluate(q, v, a, tau, quantities=[k for k in _KEYS.values() if k not in EXTRAS], extras=EXTRAS)
    return {short: out[name] for short, name in _KEYS.items()}


# --------------------------------------------------------------------------- context

@dataclass
class RobotStates:
    """A robot and its states ``(B, dof)`` with their Pinocchio values (``pin``) and ``p = M v``."""

    chain: Chain
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    theta_d: np.ndarray
    p_d: np.ndarray
    pdot_d: np.ndarray
    pin: dict = field(init=False)
    p: np.ndarray = field(init=False)
    mass_scale: float = field(init=False)
    _home: RobotStates | None = field(default=None, init=False, repr=False)

    def __post_init__(self):
        self.pin = _pinocchio_values(self.chain, self.q, self.v, self.a, self.tau)
        self.p = (self.pin["M"] @ self.v[..., None])[..., 0]
        self.mass_scale = float(np.max(np.abs(self.pin["M"])))

    @classmethod
    def draw(cls, chain: Chain, samples: int, seed: int) -> RobotStates:
        """States of :func:`~phasescrew.reference.metrics.draw_states` plus targets from ``default_rng([seed, 1])``."""
        st = draw_states(chain, samples, seed)         # q (samples, nq), the others (samples, nv = dof)
        rng = np.random.default_rng([seed, 1])
        theta_d = rng.uniform(-np.pi, np.pi, (samples, chain.dof))
        p_d = rng.standard_normal((samples, chain.dof))
        pdot_d = rng.standard_normal((samples, chain.dof))
        return cls(chain, st["q"], st["v"], st["a"], st["tau"], theta_d, p_d, pdot_d)

    def home(self) -> RobotStates:
        """The same states with ``q = 0`` (eqs. 20-25, 59-60 hold "in the home position")."""
        if self._home is None:
            self._home = RobotStates(self.chain, np.zeros_like(self.q), self.v, self.a, self.tau,
                                 self.theta_d, self.p_d, self.pdot_d)
        return self._home

    def pdot(self, tau) -> np.ndarray:
        """Pinocchio's ``dp/dt = tau + C^T v - g`` at the states, for any torque ``tau`` ``(B, dof)``."""
        return tau + (np.swapaxes(self.pin["C"], -1, -2) @ self.v[..., None])[..., 0] - self.pin["g"]
