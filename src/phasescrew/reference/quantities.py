"""The one registry of quantities: every fact about each quantity phasescrew computes and compares.

Each :class:`Quantity` says what its function takes after the chain
(``arguments``, names of state arrays ``(B, dof)``), what it returns per state
(``shape``: ``"dof"`` stands for the number of velocity coordinates), the
floor of its error denominator (``floor``, see
:func:`phasescrew.reference.natural_floor`), whether it solves ``M v = p``
(``needs_regular_mass``: skipped when M is singular, bounded by about
``cond(M) eps``), and the paper's equation. Every list of quantities, every
shape check and every floor of the harness, the reference, the reports and
the tests derives from :data:`QUANTITIES`; adding a quantity is one line here
plus its implementation (engine and reference).

The derivative quantities (:data:`DERIVATIVES`, issue 19) are entries of the
same registry with three more facts: ``derivative_of`` (the value quantity
they differentiate, or ``None`` for ``M_inv``), ``wrt`` (the state array the
columns run over; a ``q``-derivative's column ``c`` is
``d/d eps f(integrate(chain, q, eps e_c))`` at ``eps = 0``: the tangent space,
``nv`` columns in the order of ``v``, on a free base the child-frame twist,
angular first) and ``reference_precision``: ``None`` where Pinocchio has an
analytical algorithm (the reference is then as exact as its values), else the
relative precision of the reference (Richardson-extrapolated central
differences of Pinocchio's values, :mod:`phasescrew.reference.pinocchio_derivatives`),
which is the floor of the tolerance they are judged with. ``tuple_function``
names the function of phasescrew's engine API that returns the quantity as
element ``i`` of a tuple (``-1``: the whole result), e.g. ``dtau_dq`` is
``inverse_dynamics_derivatives(chain, q, v, a)[0]``, and a third entry says
how many zero velocity arrays follow the quantity's arguments (``M_inv`` is
``forward_dynamics_derivatives(chain, q, 0, 0)[2]``): an implementation may
offer either name (:mod:`phasescrew.compare.protocol`). ``axes`` says what each joint axis of a derivative
is (:data:`AXIS_KINDS`), and so how it changes when the free base's coordinates are taken another way (the
diagnosis of a derivative); ``ties_to`` ties ``M_inv``, which differentiates no value, to ``mass_matrix``
(``tied_value``: the value whose model a derivative follows).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InvalidInputError

__all__ = ["Quantity", "AXIS_KINDS", "QUANTITIES", "NAMES", "DERIVATIVES", "DERIVATIVE_NAMES", "ALL_NAMES", "BY_NAME",
           "HAMILTONIAN", "ARGUMENTS", "STATE_ARRAYS", "select", "result_shape"]

#: The state arrays a quantity can take, in the order :func:`phasescrew.reference.draw_states` draws them
#: (``p`` is not drawn: it is ``M_ref v``, see :class:`~phasescrew.reference.PinocchioReference`).
STATE_ARRAYS = ("q", "v", "a", "tau", "p")


#: What a joint axis of a derivative holds: a generalized force or momentum (the rows of tau, g, dp/dt and M),
#: a velocity or acceleration (the rows of FD and M^-1), a derivative along a velocity coordinate (the columns
#: of q- and v-derivatives, and M's columns, which multiply v), or along a force coordinate (M^-1's columns,
#: d/dp). Under a change of the free base's velocity coordinates ``v = T v'`` they transform by ``T^T``,
#: ``T^-1``, ``T`` and ``T^-T`` on that axis.
AXIS_KINDS = ("force", "motion", "d_motion", "d_force")


@dataclass(frozen=True)
class Quantity:
    """One quantity: ``name(chain, *arguments) -> (B,) + shape``."""

    name: str
    arguments: tuple[str, ...]
    shape: tuple            # per state; "dof" is the chain's number of velocity coordinates
    floor: str              # "mass": the floor of the error denominator is max|M_ref|; "unit": 1; "inverse_mass": 1/max|M_ref|
    needs_regular_mass: bool
    equation: str           # the paper's equation(s)
    meaning: str
    derivative_of: str | None = None        # derivative quantities: the value quantity differentiated
    wrt: str | None = None                  # derivative quantities: the state array of the columns ("q", "v", "p")
    reference_precision: float | None = None  # None: Pinocchio's analytical derivative; else the reference's precision
    tuple_function: tuple | None = None     # (phasescrew's API function, element i of its tuple[, zero arrays added])
    axes: tuple = ()                        # the kind of each joint ("dof") axis, in order (see AXIS_KINDS)
    ties_to: str | None = None              # derivative quantities without derivative_of: the value they follow

    @property
    def tied_value(self) -> str | None:
        """The value quantity whose model a derivative follows: ``derivative_of``, or ``ties_to`` (``M_inv`` ->
        ``mass_matrix``); ``None`` for a value quantity."""
        return self.derivative_of or self.ties_to

    @property
    def is_derivative(self) -> bool:
        """A derivative quantity (issue 19), checked on the first ``derivative_samples`` states."""
        return self.tuple_function is not None

    def result_shape(self, batch: int, dof: int) -> tuple[int, ...]:
        """The shape the function must return for ``batch`` states of a chain with ``dof`` coordinates."""
        return (batch,) + tuple(dof if s == "dof" else int(s) for s in self.shape)


#: Every quantity, in report order.
QUANTITIES: tuple[Quantity, ...] = (
    Quantity("mass_matrix", ("q",), ("dof", "dof"), "mass", False, "34-35", "M(q)", axes=("force", "d_motion")),
    Quantity("gravity_torque", ("q",), ("dof",), "mass", False, "40-41", "g(q) = dE_p/dq", axes=("force",)),
    Quantity("coriolis_matrix", ("q", "v"), ("dof", "dof"), "mass", False, "39", "C(q, v) with dM/dt = C + C^T",
             axes=("force", "d_motion")),
    Quantity("inverse_dynamics", ("q", "v", "a"), ("dof",), "mass", False, "41", "tau = M a + C v + g", axes=("force",)),
    Quantity("bias_force", ("q", "v"), ("dof",), "mass", False, "41", "h = C(q, v) v + g(q), tau at a = 0",
             axes=("force",)),
    Quantity("forward_dynamics", ("q", "v", "tau"), ("dof",), "unit", True, "46-48", "a = M^-1 (tau - C v - g)",
             axes=("motion",)),
    Quantity("kinetic_energy", ("q", "v"), (), "mass", False, "35", "E_k = 1/2 v^T M v"),
    Quantity("potential_energy", ("q",), (), "mass", False, "36", "E_p = -sum_j m_j g.c_j"),
    Quantity("momentum", ("q", "v"), ("dof",), "mass", False, "A4", "p = M v", axes=("force",)),
    Quantity("momentum_rate", ("q", "p", "tau"), ("dof",), "mass", True, "48", "dp/dt = tau - dH/dq", axes=("force",)),
    Quantity("dH_dq", ("q", "p"), ("dof",), "mass", True, "47", "dH/dq at fixed p = g - C^T v", axes=("force",)),
    Quantity("dH_dp", ("q", "p"), ("dof",), "unit", True, "43, 46", "dH/dp = v = M^-1 p", axes=("motion",)),
    Quantity("hamiltonian", ("q", "p"), (), "mass", True, "42", "H = 1/2 p^T M^-1 p + E_p"),
    Quantity("space_jacobian", ("q",), (6, "dof"), "unit", False, "25-27", "columns (w; v) at the world origin",
             axes=("d_motion",)),
    Quantity("total_momentum", ("q", "v"), (6,), "mass", False, "33", "sum_j P_j at the origin, (angular; linear)"),
)

#: The derivative quantities, in report order (after :data:`QUANTITIES`). ``dM_dq[..., i, j, k] = dM_ij/dq_k``.
#: ``reference_precision`` of ``dpdot_dq``: what the Richardson-extrapolated differences of Pinocchio's
#: ``momentum_rate`` achieve (measured in ``tests/reference/test_reference_derivatives.py``); ``dpdot_dp`` is
#: composed from Pinocchio's analytical derivatives (:mod:`phasescrew.reference.pinocchio_derivatives`).
DERIVATIVES: tuple[Quantity, ...] = (
    Quantity("dtau_dq", ("q", "v", "a"), ("dof", "dof"), "mass", False, "41", "d tau / dq (tangent space)",
             "inverse_dynamics", "q", None, ("inverse_dynamics_derivatives", 0), ("force", "d_motion")),
    Quantity("dtau_dv", ("q", "v", "a"), ("dof", "dof"), "mass", False, "41", "d tau / dv",
             "inverse_dynamics", "v", None, ("inverse_dynamics_derivatives", 1), ("force", "d_motion")),
    Quantity("dg_dq", ("q",), ("dof", "dof"), "mass", False, "40-41", "d g / dq (tangent space)",
             "gravity_torque", "q", None, ("gravity_torque_derivative", -1), ("force", "d_motion")),
    Quantity("dM_dq", ("q",), ("dof", "dof", "dof"), "mass", False, "34-35", "dM_ij / dq_k (tangent space)",
             "mass_matrix", "q", None, ("mass_matrix_derivative", -1), ("force", "d_motion", "d_motion")),
    Quantity("dFD_dq", ("q", "v", "tau"), ("dof", "dof"), "unit", True, "46-48", "d FD / dq = -M^-1 dtau/dq at a = FD",
             "forward_dynamics", "q", None, ("forward_dynamics_derivatives", 0), ("motion", "d_motion")),
    Quantity("dFD_dv", ("q", "v", "tau"), ("dof", "dof"), "unit", True, "46-48", "d FD / dv = -M^-1 dtau/dv at a = FD",
             "forward_dynamics", "v", None, ("forward_dynamics_derivatives", 1), ("motion", "d_motion")),
    Quantity("M_inv", ("q",), ("dof", "dof"), "inverse_mass", True, "43", "M^-1 = d FD / d tau",
             None, None, None, ("forward_dynamics_derivatives", 2, 2), ("motion", "d_force"), "mass_matrix"),
    Quantity("dpdot_dq", ("q", "p", "tau"), ("dof", "dof"), "mass", True, "48", "d(dp/dt)/dq at fixed p",
             "momentum_rate", "q", 1e-9, ("momentum_rate_derivatives", 0), ("force", "d_motion")),
    Quantity("dpdot_dp", ("q", "p", "tau"), ("dof", "dof"), "unit", True, "48", "d(dp/dt)/dp at fixed q",
             "momentum_rate", "p", None, ("momentum_rate_derivatives", 1), ("force", "d_force")),
)

NAMES: tuple[str, ...] = tuple(q.name for q in QUANTITIES)
DERIVATIVE_NAMES: tuple[str, ...] = tuple(q.name for q in DERIVATIVES)
#: Every name of the registry: the values, then the derivatives.
ALL_NAMES: tuple[str, ...] = NAMES + DERIVATIVE_NAMES
BY_NAME: dict[str, Quantity] = {q.name: q for q in QUANTITIES + DERIVATIVES}
#: The quantities that solve ``M v = p`` (skipped when M is singular).
HAMILTONIAN: tuple[str, ...] = tuple(q.name for q in QUANTITIES if q.needs_regular_mass)
#: The state arrays each quantity takes after the chain.
ARGUMENTS: dict[str, tuple[str, ...]] = {q.name: q.arguments for q in QUANTITIES + DERIVATIVES}


def select(*names: str) -> tuple[str, ...]:
    """``names`` checked against the registry (a subset some part of phasescrew works on), in registry order."""
    unknown = [n for n in names if n not in BY_NAME]
    if unknown:
        raise InvalidInputError(f"unknown quantities {unknown}; known: {', '.join(ALL_NAMES)}")
    return tuple(n for n in ALL_NAMES if n in names)


def result_shape(name: str, batch: int, dof: int) -> tuple[int, ...]:
    """``BY_NAME[name].result_shape(batch, dof)``."""
    return BY_NAME[name].result_shape(batch, dof)
