"""The one registry of quantities: every fact about each quantity phasescrew computes and compares.

Part of the contract an implementation is written against (:mod:`phasescrew.contract`); its previous home
:mod:`phasescrew.reference.quantities` re-exports it.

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
which is the floor of the tolerance they are judged with. A derivative quantity is an
implementation's function of its own name (``dtau_dq(chain, q, v, a)``), as it is phasescrew's engine's
(:mod:`phasescrew.engine`, which also returns several of them at once: ``inverse_dynamics_derivatives`` is
``(dtau_dq, dtau_dv)``). ``axes`` says what each joint axis of a derivative
is (:data:`AXIS_KINDS`), and so how it changes when the free base's coordinates are taken another way (the
diagnosis of a derivative); ``ties_to`` ties ``M_inv``, which differentiates no value, to ``mass_matrix``
(``tied_value``: the value whose model a derivative follows).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InvalidInputError

__all__ = ["Quantity", "AXIS_KINDS", "QUANTITIES", "NAMES", "DERIVATIVES", "DERIVATIVE_NAMES", "ALL_NAMES", "BY_NAME",
           "HAMILTONIAN", "ARGUMENTS", "STATE_ARRAYS", "select", "result_shape", "FRAME_QUANTITIES", "CENTROIDAL",
           "FRAME_NAMES", "CENTROIDAL_NAMES", "NEEDS_MASS", "DYNAMICS_NAMES", "VALUE_FUNCTIONS"]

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
    axes: tuple = ()                        # the kind of each joint ("dof") axis, in order (see AXIS_KINDS)
    ties_to: str | None = None              # derivative quantities without derivative_of: the value they follow
    frame_call: tuple | None = None         # frame-level: (API function, ((option, value), ...)), called per frame
    metric: str = "entrywise"               # "pose": positions relative, rotations as angles on SO(3)

    @property
    def tied_value(self) -> str | None:
        """The value quantity whose model a derivative follows, ``derivative_of`` or ``ties_to`` (``M_inv`` follows
        ``mass_matrix``); ``None`` for a value quantity."""
        return self.derivative_of or self.ties_to

    @property
    def is_derivative(self) -> bool:
        """A derivative quantity, checked on the first ``derivative_samples`` states."""
        return self.tied_value is not None

    @property
    def per_frame(self) -> bool:
        """A frame-level quantity has one value of ``shape`` per frame of the run's frame set (axis 1, after the
        states)."""
        return self.frame_call is not None

    @property
    def layout(self) -> tuple:
        """The axes of one state's value, ``("frame",) + shape`` for a frame-level quantity, else ``shape``."""
        return (("frame",) if self.per_frame else ()) + tuple(self.shape)

    def result_shape(self, batch: int, dof: int, frames: int = 1) -> tuple[int, ...]:
        """The shape the function must return for ``batch`` states of a chain with ``dof`` coordinates (and, for
        a frame-level quantity, ``frames`` frames)."""
        return (batch,) + ((frames,) if self.per_frame else ()) + tuple(dof if s == "dof" else int(s)
                                                                          for s in self.shape)


_REFERENCES = (("local", "LOCAL"), ("world", "WORLD"), ("local_world_aligned", "LOCAL_WORLD_ALIGNED"))
_WHERE = {"LOCAL": "in the frame's axes at its origin", "WORLD": "in world axes at the world origin",
          "LOCAL_WORLD_ALIGNED": "in world axes at the frame's origin"}


def _per_reference(stem: str, arguments, shape, equation: str, meaning: str, **options) -> tuple[Quantity, ...]:
    function = options.pop("function", stem)
    return tuple(Quantity(f"{stem}_{suffix}", arguments, shape, "unit", False, equation,
                          f"{meaning} {_WHERE[ref]}, (angular; linear)", axes=("d_motion",) if "dof" in shape else (),
                          frame_call=(function, (("reference", ref),) + tuple(options.items())))
                 for suffix, ref in _REFERENCES)


#: The frame-level quantities (issue 32), per frame of the run's frame set (default: the root link and every leaf
#: link, :attr:`phasescrew.Chain.default_frames`): ``frame_poses`` (homogeneous, compared as positions and
#: rotation angles) and, in each reference frame (LOCAL, WORLD, LOCAL_WORLD_ALIGNED), the twist, the Jacobian,
#: ``Jdot v`` and the spatial and classical accelerations (:mod:`phasescrew.engine.numpy.frames`).
FRAME_QUANTITIES: tuple[Quantity, ...] = (
    Quantity("frame_poses", ("q",), (4, 4), "unit", False, "25-26", "[[R_f, p_f], [0, 1]] of each frame in the world",
             frame_call=("frame_poses", ()), metric="pose"),
    *_per_reference("frame_velocity", ("q", "v"), (6,), "27", "the frame's twist"),
    *_per_reference("frame_jacobian", ("q",), (6, "dof"), "25-27", "J_f with J_f v the frame's twist"),
    *_per_reference("frame_jacobian_dot_v", ("q", "v"), (6,), "39", "dJ_f/dt v (LOCAL_WORLD_ALIGNED: the classical "
                    "acceleration at a = 0)"),
    *_per_reference("frame_acceleration", ("q", "v", "a"), (6,), "39", "the frame's spatial acceleration",
                    kind="spatial"),
    *_per_reference("frame_classical_acceleration", ("q", "v", "a"), (6,), "39", "the frame's classical "
                    "acceleration (spatial + omega x v)", function="frame_acceleration", kind="classical"),
)

#: The centroidal quantities (issue 32, :mod:`phasescrew.engine.numpy.centroidal`): about the centre of mass, world axes.
CENTROIDAL: tuple[Quantity, ...] = (
    Quantity("center_of_mass", ("q",), (3,), "unit", False, "32", "c = sum_j h_j / m in the world"),
    Quantity("com_jacobian", ("q",), (3, "dof"), "unit", False, "32-33", "J_com, dc/dt = J_com v",
             axes=("d_motion",)),
    Quantity("centroidal_momentum_matrix", ("q",), (6, "dof"), "mass", False, "33", "A_G, h_G = A_G v about the "
             "centre of mass, (angular; linear)", axes=("d_motion",)),
    Quantity("centroidal_momentum", ("q", "v"), (6,), "mass", False, "33", "h_G = (k_G; l) about the centre of mass"),
    Quantity("centroidal_momentum_rate", ("q", "v", "a"), (6,), "mass", False, "39-41", "dh_G/dt = A_G a + dA_G/dt v"),
)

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
) + FRAME_QUANTITIES + CENTROIDAL

#: The derivative quantities, in report order (after :data:`QUANTITIES`). ``dM_dq[..., i, j, k] = dM_ij/dq_k``.
#: ``reference_precision`` of ``dpdot_dq``: what the Richardson-extrapolated differences of Pinocchio's
#: ``momentum_rate`` achieve (measured in ``tests/reference/test_reference_derivatives.py``); ``dpdot_dp`` is
#: composed from Pinocchio's analytical derivatives (:mod:`phasescrew.reference.pinocchio_derivatives`).
DERIVATIVES: tuple[Quantity, ...] = (
    Quantity("dtau_dq", ("q", "v", "a"), ("dof", "dof"), "mass", False, "41", "d tau / dq (tangent space)",
             "inverse_dynamics", "q", None, ("force", "d_motion")),
    Quantity("dtau_dv", ("q", "v", "a"), ("dof", "dof"), "mass", False, "41", "d tau / dv",
             "inverse_dynamics", "v", None, ("force", "d_motion")),
    Quantity("dg_dq", ("q",), ("dof", "dof"), "mass", False, "40-41", "d g / dq (tangent space)",
             "gravity_torque", "q", None, ("force", "d_motion")),
    Quantity("dM_dq", ("q",), ("dof", "dof", "dof"), "mass", False, "34-35", "dM_ij / dq_k (tangent space)",
             "mass_matrix", "q", None, ("force", "d_motion", "d_motion")),
    Quantity("dFD_dq", ("q", "v", "tau"), ("dof", "dof"), "unit", True, "46-48", "d FD / dq = -M^-1 dtau/dq at a = FD",
             "forward_dynamics", "q", None, ("motion", "d_motion")),
    Quantity("dFD_dv", ("q", "v", "tau"), ("dof", "dof"), "unit", True, "46-48", "d FD / dv = -M^-1 dtau/dv at a = FD",
             "forward_dynamics", "v", None, ("motion", "d_motion")),
    Quantity("M_inv", ("q",), ("dof", "dof"), "inverse_mass", True, "43", "M^-1 = d FD / d tau",
             None, None, None, ("motion", "d_force"), "mass_matrix"),
    Quantity("dpdot_dq", ("q", "p", "tau"), ("dof", "dof"), "mass", True, "48", "d(dp/dt)/dq at fixed p",
             "momentum_rate", "q", 1e-9, ("force", "d_motion")),
    Quantity("dpdot_dp", ("q", "p", "tau"), ("dof", "dof"), "unit", True, "48", "d(dp/dt)/dp at fixed q",
             "momentum_rate", "p", None, ("force", "d_force")),
    Quantity("dh_dq", ("q", "v", "a"), (6, "dof"), "mass", False, "33", "d h_G / dq (tangent space)",
             "centroidal_momentum", "q", None, ("d_motion",)),
    Quantity("dhdot_dq", ("q", "v", "a"), (6, "dof"), "mass", False, "39-41", "d(dh_G/dt)/dq (tangent space)",
             "centroidal_momentum_rate", "q", None, ("d_motion",)),
    Quantity("dhdot_dv", ("q", "v", "a"), (6, "dof"), "mass", False, "39-41", "d(dh_G/dt)/dv",
             "centroidal_momentum_rate", "v", None, ("d_motion",)),
    Quantity("dhdot_da", ("q", "v", "a"), (6, "dof"), "mass", False, "33", "d(dh_G/dt)/da = A_G",
             "centroidal_momentum_rate", "a", None, ("d_motion",)),
)

NAMES: tuple[str, ...] = tuple(q.name for q in QUANTITIES)
DERIVATIVE_NAMES: tuple[str, ...] = tuple(q.name for q in DERIVATIVES)
#: Every name of the registry: the values, then the derivatives.
ALL_NAMES: tuple[str, ...] = NAMES + DERIVATIVE_NAMES
BY_NAME: dict[str, Quantity] = {q.name: q for q in QUANTITIES + DERIVATIVES}
#: The quantities that solve ``M v = p`` (skipped when M is singular).
HAMILTONIAN: tuple[str, ...] = tuple(q.name for q in QUANTITIES if q.needs_regular_mass)
#: The frame-level quantities' names, and the centroidal ones (values and derivatives).
FRAME_NAMES: tuple[str, ...] = tuple(q.name for q in FRAME_QUANTITIES)
CENTROIDAL_NAMES: tuple[str, ...] = tuple(q.name for q in CENTROIDAL) + ("dh_dq", "dhdot_dq", "dhdot_dv", "dhdot_da")
#: The quantities before the frames and the centroidal momentum: the joint-space dynamics, Hamilton's equations,
#: the space Jacobian and the total momentum (each an engine function of that name, no frame set).
DYNAMICS_NAMES: tuple[str, ...] = tuple(n for n in NAMES if n not in FRAME_NAMES + CENTROIDAL_NAMES)
#: The functions an implementation offers for the value quantities: each quantity's own name, a frame-level
#: quantity's frame function (``frame_jacobian`` for the three ``frame_jacobian_*``), in report order.
VALUE_FUNCTIONS: tuple[str, ...] = tuple(dict.fromkeys((q.frame_call or (q.name,))[0] for q in QUANTITIES))
#: The quantities a robot without mass does not have (its centre of mass is 0/0).
NEEDS_MASS: tuple[str, ...] = ("total_momentum",) + CENTROIDAL_NAMES
#: The state arrays each quantity takes after the chain.
ARGUMENTS: dict[str, tuple[str, ...]] = {q.name: q.arguments for q in QUANTITIES + DERIVATIVES}


def select(*names: str) -> tuple[str, ...]:
    """``names`` checked against the registry (a subset some part of phasescrew works on), in registry order."""
    unknown = [n for n in names if n not in BY_NAME]
    if unknown:
        raise InvalidInputError(f"unknown quantities {unknown}; known: {', '.join(ALL_NAMES)}")
    return tuple(n for n in ALL_NAMES if n in names)


def result_shape(name: str, batch: int, dof: int, frames: int = 1) -> tuple[int, ...]:
    """``BY_NAME[name].result_shape(batch, dof, frames)``."""
    return BY_NAME[name].result_shape(batch, dof, frames)
