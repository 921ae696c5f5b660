"""The Pinocchio side: reference values in phasescrew's conventions, through one path.

This is the only module that evaluates Pinocchio's dynamics (the engine never imports Pinocchio). It
rests on two small modules: :mod:`.pinocchio_model` (the import, the version, Pinocchio's model of the
chain's URDF: a free-flyer ``root_joint`` for ``floating_base=True``, mimic joints uncoupled,
``model.armature`` zeroed, the chain's gravity) and :mod:`.conventions` (joints matched by name,
continuous joints ``(cos, sin)`` there and angles here, floating joints' ``(v; omega)`` against our
``(omega; v)``, spatial vectors ``(linear; angular)`` against our ``(angular; linear)``, and the coupling
matrix ``S`` of coupled mimic joints: ``M -> S^T M S``, ``C -> S^T C S``, forces ``-> S^T f``,
``J -> J S``; forward dynamics solves ``(S^T M S) a = tau - S^T h``, as Pinocchio's own ``mimic=True``
models cannot run ``aba`` or the energies).

Every reference value -- for :func:`phasescrew.validate`, the tests and the paper's verdict -- comes
from :meth:`PinocchioReference.evaluate`: one Python loop over the states, as a user would call
Pinocchio, computing in one pass per state only what the requested quantities need (M is computed once
and reused by the momentum side). Its steps, in this order, are the private methods ``_plan`` (the
names checked, and what they need), ``_first_pass`` (one loop over the states: ``crba``, gravity, the
energies, the per-state calls, the link extras), ``_in_our_conventions`` (Pinocchio's arrays in ours),
``_momentum_side`` (``v_p = M^-1 p`` and a second loop for ``C(q, v_p)``, ``E_k(q, v_p)``), the derivatives
(:func:`.pinocchio_derivatives.derivative_values`) and ``_add_left_dH_dq`` (the extra). The per-quantity methods
(:meth:`~PinocchioReference.mass_matrix`, ...) are one ``evaluate`` call each.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidInputError
from ..model.record import Chain
from .conventions import SWAP, Conventions
from .pinocchio_derivatives import derivative_values
from .frames import FRAME_EXTRAS, frame_level_values
from .pinocchio_model import import_pinocchio, pinocchio_version, reference_model
from ..contract.quantities import ARGUMENTS, CENTROIDAL_NAMES, DERIVATIVE_NAMES, FRAME_NAMES, NAMES

__all__ = ["PinocchioReference", "pinocchio_version", "ALL_QUANTITIES", "EXTRAS"]

#: The quantities Pinocchio gives a reference value of (every quantity of the registry).
ALL_QUANTITIES = NAMES

#: Values beyond the registry that :meth:`PinocchioReference.evaluate` can add (the paper's verdict needs them):
#: ``link_twists`` ``(B, dof, 6)``, the world twist ``(w; v)`` at the origin of each joint's body
#: (``getVelocity(..., WORLD)``); ``link_inertias`` ``(B, dof, 6, 6)``, each body's spatial inertia in the
#: world frame about the origin, angular-first blocks (``oMi.act(inertias)``); ``left_dH_dq`` ``(B, nv)``, the
#: derivative of ``H`` at fixed ``p`` along each coordinate's group motion ``q (+) eps e_c`` (the left-trivialised
#: derivative; ``dH/dq`` itself on 1-DoF joints), ``-1/2 v^T (D_c M) v + g_c`` with ``v = M^-1 p`` and ``D_c M``
#: from ``computeRNEADerivatives(q, 0, v)`` minus ``computeGeneralizedGravityDerivatives``.
EXTRAS = ("link_twists", "link_inertias", "left_dH_dq") + FRAME_EXTRAS

#: The quantities defined at the world origin: evaluated where the robot is (see ``_translated``).
_AT_ORIGIN = ("space_jacobian", "total_momentum")
#: The registry quantities of one Pinocchio call per state in the first pass, in the order they are called.
_PER_STATE = ("coriolis_matrix", "inverse_dynamics", "bias_force", "forward_dynamics", "kinetic_energy",
              "space_jacobian", "total_momentum")


def _raw_shape(quantity: str, nv: int) -> tuple[int, ...]:
    """The shape per state of Pinocchio's value of a :data:`_PER_STATE` quantity (``nv``: Pinocchio's)."""
    return {"coriolis_matrix": (nv, nv), "kinetic_energy": (), "space_jacobian": (6, nv),
            "total_momentum": (9,)}.get(quantity, (nv,))


@dataclass(frozen=True)
class _Plan:
    """What one :meth:`PinocchioReference.evaluate` call computes, from the names asked for."""

    asked: frozenset[str]       # the quantities as requested
    want: set[str]              # the registry's, computed in the passes (forward_dynamics as bias_force if coupled)
    derivatives: set[str]       # the registry's derivative quantities (:mod:`.derivatives`)
    frame_level: set[str]       # the frame-level and centroidal quantities (:mod:`.frames`)
    extras: frozenset[str]
    todo: tuple[str, ...]       # the first pass's per-state calls (:data:`_PER_STATE` order)
    solves: bool                # a quantity of (q, p): v_p = M^-1 p and the second pass
    need_g: bool
    need_pe: bool
    coupled_aba: bool           # forward dynamics by (S^T M S) a = tau - S^T h (no aba on the uncoupled model)


@dataclass(frozen=True)
class _FirstPass:
    """Pinocchio's arrays of the first pass, in its coordinates (``nv`` below is Pinocchio's ``model.nv``)."""

    M: np.ndarray                     # (B, nv, nv) from crba; only its upper triangle is read
    g: np.ndarray | None              # (B, nv)
    potential_energy: np.ndarray | None   # (B,), at the true position
    per_state: dict[str, np.ndarray]  # quantity -> (B,) + _raw_shape
    link_twists: np.ndarray | None    # (B, n_joints, 6), already ours
    link_inertias: np.ndarray | None  # (B, n_joints, 6, 6), already ours


class PinocchioReference:
    """Pinocchio's model of a chain's URDF, with conversions to the chain's conventions.

    Parameters
    ----------
    chain : Chain
        The chain (our conventions).
    model : object, optional
        Pinocchio's model (``pinocchio.Model``) of the chain's URDF, instead of building one from
        ``chain.urdf_text`` (its armature is zeroed and its gravity set to the chain's, in place).

    Attributes
    ----------
    pin : object
        The ``pinocchio`` module.
    chain : Chain
        The chain.
    model, data : object
        Pinocchio's ``pinocchio.Model`` (uncoupled mimic joints, no armature, the chain's gravity) and its
        one ``pinocchio.Data``.
    conventions : Conventions
        The joint map and the conversions (:mod:`phasescrew.reference.conventions`); its ``joint_id``,
        ``pin_q``, ``pin_v``, ``perm``, ``S``, ``coupled`` and conversion methods are also read here.
    """

    def __init__(self, chain: Chain, *, model: Any = None) -> None:
        pin = import_pinocchio()
        self.pin = pin
        self.chain = chain
        self.model = reference_model(pin, chain, model)
        self.data = self.model.createData()
        self.conventions = Conventions.from_model(chain, self.model)

    # ------------------------------------------------------------------ the conventions, read through
    @property
    def joint_id(self) -> np.ndarray:
        """``(n_joints,)`` Pinocchio's joint id of each of our joints."""
        return self.conventions.joint_id

    @property
    def pin_q(self) -> np.ndarray:
        """``(n_joints,)`` Pinocchio's ``idx_q`` of each of our joints."""
        return self.conventions.pin_q

    @property
    def pin_v(self) -> np.ndarray:
        """``(n_joints,)`` Pinocchio's ``idx_v`` of each of our joints."""
        return self.conventions.pin_v

    @property
    def perm(self) -> np.ndarray:
        """``(nv,)`` Pinocchio's velocity index of each of our independent coordinates."""
        return self.conventions.perm

    @property
    def coupled(self) -> bool:
        """The chain couples mimic joints to their masters."""
        return self.conventions.coupled

    @property
    def S(self) -> np.ndarray | None:
        """``(model.nv, nv)`` coupling matrix, ``pin_v = S v`` (``None`` without coupled mimic joints)."""
        return self.conventions.S

    def to_pin_q(self, q: ArrayLike) -> np.ndarray:
        """Our ``q`` ``(..., nq)`` as Pinocchio's ``(..., model.nq)`` (:meth:`.Conventions.to_pin_q`)."""
        return self.conventions.to_pin_q(q)

    def to_pin_v(self, v: ArrayLike) -> np.ndarray:
        """``S v``: ``(..., nv)`` as Pinocchio's ``(..., model.nv)`` (:meth:`.Conventions.to_pin_v`)."""
        return self.conventions.to_pin_v(v)

    def from_pin_vec(self, x: ArrayLike) -> np.ndarray:
        """``S^T x``: ``(..., model.nv)`` in ours ``(..., nv)`` (:meth:`.Conventions.from_pin_vec`)."""
        return self.conventions.from_pin_vec(x)

    def from_pin_mat(self, X: ArrayLike) -> np.ndarray:
        """``S^T X S``: ``(..., model.nv, model.nv)`` in ours (:meth:`.Conventions.from_pin_mat`)."""
        return self.conventions.from_pin_mat(X)

    def from_pin_jacobian(self, J: ArrayLike) -> np.ndarray:
        """``J S``, rows ``(angular; linear)``: ``(..., 6, model.nv)`` in ours (:meth:`.Conventions.from_pin_jacobian`)."""
        return self.conventions.from_pin_jacobian(J)

    def neutral(self) -> np.ndarray:
        """Our ``q`` of the home pose (unit quaternions on floating joints), ``(nq,)``."""
        return self.conventions.neutral()

    # ------------------------------------------------------------------ the one path
    def evaluate(self, q: ArrayLike, v: ArrayLike | None = None, a: ArrayLike | None = None,
                 tau: ArrayLike | None = None, *, p: ArrayLike | None = None,
                 quantities: Iterable[str] = ALL_QUANTITIES, extras: Iterable[str] = (),
                 frames: Iterable[str] | None = None) -> dict[str, np.ndarray]:
        """Pinocchio's value of each of ``quantities`` (and ``extras``) at a batch of states.

        ``q`` is ``(B, nq)``, ``v, a, tau`` are ``(B, nv)`` (``v``, ``a``, ``tau`` default to
        zeros). One Pinocchio pass per state gives M (``crba``), g
        (``computeGeneralizedGravity``), ``C(q, v)`` (``computeCoriolisMatrix``),
        ``rnea``, ``nonLinearEffects``, ``aba``, the energies and the joint
        Jacobians, only those that the requested names need. The momentum side
        uses ``p = M v`` with Pinocchio's M unless ``p`` is given, and
        ``v_p = M^-1 p`` (a batched solve, eqs. 43, 46); a second pass per
        state gives ``C(q, v_p)`` and ``E_k(q, v_p)``:

        * ``momentum = M v``; ``dH_dp = v_p``;
        * ``dH_dq = g - C(q, v_p)^T v_p`` (eq. 47); ``momentum_rate = tau - dH_dq`` (eq. 48);
        * ``hamiltonian = E_k(q, v_p) + E_p(q)`` (eq. 42);
        * ``bias_force = nonLinearEffects(q, v)``; ``forward_dynamics = aba(q, v, tau)``
          (with coupled mimic joints ``(S^T M S)^-1 (tau - S^T nonLinearEffects)``);
        * ``total_momentum``: ``computeCentroidalMomentum`` ``(l; k_G)`` at the centre of
          mass ``c`` moved to the origin, ``(k_G + c x l; l)``.

        The derivative quantities of the registry (``dtau_dq``, ..., ``dpdot_dp``) come from Pinocchio's
        derivative algorithms, or Richardson-extrapolated differences of its values, in
        :func:`.pinocchio_derivatives.derivative_values` (with ``"<name>:precision"`` for the differenced ones).

        The frame-level quantities (``frame_poses``, ``frame_jacobian_local``, ...: ``(B, n_f, ...)``, one row per
        frame of ``frames``, default the chain's :attr:`~phasescrew.Chain.default_frames`) and the centroidal
        ones come from :func:`.frames.frame_level_values`.

        The result always holds ``"mass_matrix"`` and ``"p"``; it holds
        ``"v_p"`` when a quantity of ``(q, p)`` was asked for.
        Arrays are in phasescrew's conventions (joint order
        ``chain.joint_names``, screws angular first). Raises
        ``numpy.linalg.LinAlgError`` if M is singular and such a quantity
        was asked for.
        """
        plan = self._plan(quantities, extras)
        q, v, a, tau = self._states(q, v, a, tau)
        qp, vp, ap, tp = self.to_pin_q(q), self.to_pin_v(v), self.to_pin_v(a), self.to_pin_v(tau)
        qt = self._translated(qp)
        first = self._first_pass(plan, qp, qt, vp, ap, tp)
        out, g = self._in_our_conventions(plan, first, v, tau, p)
        if plan.solves:
            self._momentum_side(plan, out, qt, g, first.potential_energy, tau)
        if plan.derivatives:
            out.update(derivative_values(self, plan.derivatives, q, v, a, tau, out["p"], out["mass_matrix"]))
        if plan.frame_level or plan.extras & set(FRAME_EXTRAS):
            out.update(frame_level_values(self, plan.frame_level, q, v, a,
                                          self.chain.default_frames if frames is None else tuple(frames), plan.extras))
        if "left_dH_dq" in plan.extras:
            self._add_left_dH_dq(out, qt)
        return out

    # ------------------------------------------------------------------ its steps
    def _plan(self, quantities: Iterable[str], extras: Iterable[str]) -> _Plan:
        """Check the names and plan what they need: which Pinocchio calls, which passes.

        Raises :class:`~phasescrew.errors.InvalidInputError` naming every unknown quantity or extra.
        """
        asked, extra = frozenset(quantities), frozenset(extras)
        want = set(asked)
        unknown = sorted(want - set(ALL_QUANTITIES + DERIVATIVE_NAMES)) + sorted(extra - set(EXTRAS))
        if unknown:
            raise InvalidInputError(f"unknown quantities {unknown}; known: "
                                    f"{', '.join(ALL_QUANTITIES + DERIVATIVE_NAMES + EXTRAS)}")
        frame_level = want & set(FRAME_NAMES + CENTROIDAL_NAMES)   # frames and the centroidal momentum: .frames
        want -= frame_level
        derivatives = want & set(DERIVATIVE_NAMES)          # Pinocchio's derivatives: .derivatives
        want -= derivatives
        solves = any("p" in ARGUMENTS[k] for k in want)      # the quantities of (q, p) solve M v = p
        need_g = bool(want & {"gravity_torque", "dH_dq", "momentum_rate"})
        need_pe = bool(want & {"potential_energy", "hamiltonian"})
        coupled_aba = self.coupled and "forward_dynamics" in want
        if coupled_aba:                                      # no aba on the uncoupled model: solve (S^T M S) a = tau - h
            want = (want - {"forward_dynamics"}) | {"bias_force"}
        todo = tuple(k for k in _PER_STATE if k in want)
        return _Plan(asked, want, derivatives, frame_level, extra, todo, solves, need_g, need_pe, coupled_aba)

    def _states(self, q: ArrayLike, v: ArrayLike | None, a: ArrayLike | None,
                tau: ArrayLike | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``q`` as ``(B, nq)`` and ``v, a, tau`` broadcast to ``(B, nv)`` (zeros where ``None``)."""
        n, nq = self.chain.nv, self.chain.nq
        q = np.asarray(q, dtype=float).reshape(-1, nq)
        B = q.shape[0]
        v, a, tau = (np.zeros((B, n)) if x is None else np.broadcast_to(np.asarray(x, dtype=float), (B, n))
                     for x in (v, a, tau))
        return q, v, a, tau

    def _first_pass(self, plan: _Plan, qp: np.ndarray, qt: np.ndarray, vp: np.ndarray, ap: np.ndarray,
                    tp: np.ndarray) -> _FirstPass:
        """One loop over the states: ``crba`` always, gravity and ``E_p`` if needed, the plan's per-state calls
        (:meth:`_per_state_calls`) and the link extras; Pinocchio's coordinates ``(B, model.nq / nv)`` in.

        ``qt`` is ``qp`` with the free roots at the origin (:meth:`_translated`): everything but the
        world-origin quantities, ``E_p`` and the link extras is evaluated there.
        """
        pin, m, d = self.pin, self.model, self.data
        B, nv, nj = qp.shape[0], m.nv, self.chain.n_joints
        calls = self._per_state_calls(vp, ap, tp)
        raw = {k: np.empty((B,) + _raw_shape(k, nv)) for k in plan.todo}
        Mp = np.empty((B, nv, nv))
        gp = np.empty((B, nv)) if plan.need_g else None
        pe = np.empty(B) if plan.need_pe else None
        Vw = np.empty((B, nj, 6)) if "link_twists" in plan.extras else None
        Nw = np.empty((B, nj, 6, 6)) if "link_inertias" in plan.extras else None
        jids = [int(j) for j in self.joint_id]
        for b in range(B):
            x = qt[b]
            Mp[b] = np.reshape(pin.crba(m, d, x), (nv, nv))     # 1-dof results come back flat
            if gp is not None:
                gp[b] = pin.computeGeneralizedGravity(m, d, x)
            if pe is not None:
                pe[b] = pin.computePotentialEnergy(m, d, qp[b])
            for k in plan.todo:
                raw[k][b] = calls[k](qp[b] if k in _AT_ORIGIN else x, b)
            if Vw is not None or Nw is not None:
                self._link_frames(qp[b], vp[b], jids, None if Vw is None else Vw[b], None if Nw is None else Nw[b])
        return _FirstPass(Mp, gp, pe, raw, Vw, Nw)

    def _per_state_calls(self, vp: np.ndarray, ap: np.ndarray, tp: np.ndarray) -> dict[str, Callable]:
        """Pinocchio's call of each :data:`_PER_STATE` quantity: ``(x, b) -> value`` at configuration ``x``
        and the ``b``-th velocity, acceleration, torque (Pinocchio's coordinates)."""
        pin, m, d = self.pin, self.model, self.data
        nv = m.nv
        return {
            "coriolis_matrix": lambda x, b: np.reshape(pin.computeCoriolisMatrix(m, d, x, vp[b]), (nv, nv)),
            "inverse_dynamics": lambda x, b: pin.rnea(m, d, x, vp[b], ap[b]),
            "bias_force": lambda x, b: pin.nonLinearEffects(m, d, x, vp[b]),
            "forward_dynamics": lambda x, b: pin.aba(m, d, x, vp[b], tp[b]),
            "kinetic_energy": lambda x, b: pin.computeKineticEnergy(m, d, x, vp[b]),
            "space_jacobian": lambda x, b: np.reshape(pin.computeJointJacobians(m, d, x), (6, nv)),
            "total_momentum": lambda x, b: self._centroidal_momentum(x, vp[b]),
        }

    def _link_frames(self, x: np.ndarray, vp: np.ndarray, jids: list[int], twists: np.ndarray | None,
                     inertias: np.ndarray | None) -> None:
        """Fill one state's ``link_twists`` ``(n_joints, 6)`` and ``link_inertias`` ``(n_joints, 6, 6)``
        (each ``None`` if not asked for), world frame, angular first, after ``forwardKinematics(x, vp)``."""
        pin, m, d = self.pin, self.model, self.data
        pin.forwardKinematics(m, d, x, vp)
        for j, jid in enumerate(jids):
            if twists is not None:
                twists[j] = np.asarray(pin.getVelocity(m, d, jid, pin.ReferenceFrame.WORLD).vector)[SWAP]
            if inertias is not None:
                inertias[j] = d.oMi[jid].act(m.inertias[jid]).matrix()[np.ix_(SWAP, SWAP)]

    def _in_our_conventions(self, plan: _Plan, first: _FirstPass, v: np.ndarray, tau: np.ndarray,
                            p: ArrayLike | None) -> tuple[dict[str, np.ndarray], np.ndarray | None]:
        """The first pass's values in our conventions (``S^T M S``, ...), ``p`` (``M v`` unless given) and,
        with coupled mimic joints, forward dynamics from ``(S^T M S) a = tau - S^T h``.

        Returns the result so far and ``g`` ``(B, nv)`` ours (``None`` if not computed).
        """
        B, n = v.shape
        Mp = np.triu(first.M) + np.swapaxes(np.triu(first.M, 1), -1, -2)     # CRBA fills the upper triangle
        M = self.from_pin_mat(Mp)
        out: dict[str, np.ndarray] = {"mass_matrix": M}
        out["p"] = (M @ v[..., None])[..., 0] if p is None else np.asarray(p, dtype=float).reshape(B, n)
        if "momentum" in plan.want:
            out["momentum"] = (M @ v[..., None])[..., 0]
        g = self.from_pin_vec(first.g) if first.g is not None else None
        if "gravity_torque" in plan.want and g is not None:
            out["gravity_torque"] = g
        if "potential_energy" in plan.want and first.potential_energy is not None:
            out["potential_energy"] = first.potential_energy
        for k in plan.todo:
            out[k] = self._ours(k, first.per_state[k])
        if plan.coupled_aba:
            out["forward_dynamics"] = np.linalg.solve(M, (tau - out["bias_force"])[..., None])[..., 0]
            if "bias_force" not in plan.asked:
                del out["bias_force"]
        if first.link_twists is not None:
            out["link_twists"] = first.link_twists
        if first.link_inertias is not None:
            out["link_inertias"] = first.link_inertias
        return out, g

    def _ours(self, quantity: str, raw: np.ndarray) -> np.ndarray:
        """Pinocchio's ``(B, ...)`` values of a :data:`_PER_STATE` quantity in our conventions."""
        if quantity == "coriolis_matrix":
            return self.from_pin_mat(raw)
        if quantity == "kinetic_energy":
            return raw
        if quantity == "total_momentum":                     # (k_G, l, c) per state -> (k_G + c x l; l)
            ang, lin, com = raw[:, 0:3], raw[:, 3:6], raw[:, 6:9]
            return np.concatenate([ang + np.cross(com, lin), lin], axis=-1)
        if quantity == "space_jacobian":
            return self.from_pin_jacobian(raw)
        return self.from_pin_vec(raw)

    def _momentum_side(self, plan: _Plan, out: dict[str, np.ndarray], qt: np.ndarray, g: np.ndarray | None,
                       pe: np.ndarray | None, tau: np.ndarray) -> None:
        """Add the quantities of ``(q, p)`` to ``out``: ``v_p = M^-1 p`` (eqs. 43, 46), then a second pass per
        state for ``C(q, v_p)`` and ``E_k(q, v_p)``: ``dH_dq = g - C^T v_p`` (eq. 47), ``momentum_rate = tau -
        dH_dq`` (eq. 48), ``hamiltonian = E_k + E_p`` (eq. 42)."""
        pin, m, d = self.pin, self.model, self.data
        B, nv = qt.shape[0], m.nv
        vh = np.linalg.solve(out["mass_matrix"], out["p"][..., None])[..., 0]
        out["v_p"] = vh
        if "dH_dp" in plan.want:
            out["dH_dp"] = vh
        vhp = self.to_pin_v(vh)
        C2 = np.empty((B, nv, nv)) if plan.want & {"dH_dq", "momentum_rate"} else None
        ke2 = np.empty(B) if "hamiltonian" in plan.want else None
        for b in range(B):
            if C2 is not None:
                C2[b] = np.reshape(pin.computeCoriolisMatrix(m, d, qt[b], vhp[b]), (nv, nv))
            if ke2 is not None:
                ke2[b] = pin.computeKineticEnergy(m, d, qt[b], vhp[b])
        if C2 is not None and g is not None:
            dq = g - (np.swapaxes(self.from_pin_mat(C2), -1, -2) @ vh[..., None])[..., 0]
            if "dH_dq" in plan.want:
                out["dH_dq"] = dq
            if "momentum_rate" in plan.want:
                out["momentum_rate"] = tau - dq
        if ke2 is not None and pe is not None:
            out["hamiltonian"] = ke2 + pe

    def _add_left_dH_dq(self, out: dict[str, np.ndarray], qt: np.ndarray) -> None:
        """Add the extra ``left_dH_dq`` ``(B, nv)`` at ``v_p`` (solved here if the momentum side did not)."""
        vh = out.get("v_p")
        if vh is None:
            vh = np.linalg.solve(out["mass_matrix"], out["p"][..., None])[..., 0]
        out["left_dH_dq"] = self._left_dH_dq(qt, vh)

    def _translated(self, qp: np.ndarray) -> np.ndarray:
        """Pinocchio's ``q`` with every free root (floating or planar, the robot's base) moved to the origin.

        The quantities that do not depend on where the whole robot is (M, g,
        C, tau, h, aba, E_k: uniform gravity, twists in the child frame) are
        taken there: Pinocchio computes the Coriolis matrix in world
        coordinates and loses digits quadratically with the distance
        (measured on solo12: 1e-10 of max|C| at 1 km, 2e-6 at 100 km). The
        world-origin quantities (:data:`_AT_ORIGIN`, ``E_p``, the extras) use
        the true position.
        """
        c = self.chain
        roots = [j for j in range(c.n_joints) if c.parents[j] < 0 and c.joint_types[j] in ("planar", "floating")]
        if not roots:
            return qp
        qt = np.array(qp)
        for j in roots:
            iq = self.pin_q[j]
            qt[..., iq:iq + (3 if c.joint_types[j] == "floating" else 2)] = 0.0
        return qt

    def _left_dH_dq(self, qt: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``D_c H = -1/2 v^T (D_c M) v + g_c`` per state, ``(B, nv)``: Pinocchio's derivatives (tangent at ``q``)."""
        pin, m, d = self.pin, self.model, self.data
        vp = self.to_pin_v(v)
        raw = np.empty((len(qt), m.nv))
        zero = np.zeros(m.nv)
        for b, x in enumerate(qt):
            dtau_dq = np.array(pin.computeRNEADerivatives(m, d, x, zero, vp[b])[0])   # (D_c M) a + D_c g at a = v
            dg_dq = np.array(pin.computeGeneralizedGravityDerivatives(m, d, x))
            g = np.array(pin.computeGeneralizedGravity(m, d, x))
            raw[b] = -0.5 * vp[b] @ (dtau_dq - dg_dq) + g
        return self.from_pin_vec(raw)

    def _centroidal_momentum(self, x: np.ndarray, vp: np.ndarray) -> np.ndarray:
        """Pinocchio's centroidal momentum at ``(x, vp)`` (its coordinates): ``(k_G, l, c)``, ``(9,)``.

        :meth:`evaluate` moves the batch to the origin afterwards, ``(k_G + c x l; l)``, in one array operation.
        """
        pin, m, d = self.pin, self.model, self.data
        h = pin.computeCentroidalMomentum(m, d, x, vp)
        return np.concatenate([np.asarray(h.angular), np.asarray(h.linear), np.asarray(d.com[0])])

    # ------------------------------------------------------------------ one quantity at a time
    def _one(self, quantity: str, q: ArrayLike, **arrays: ArrayLike | None) -> np.ndarray:
        """``evaluate`` for one quantity, keeping the leading axes of the (broadcast) states."""
        q = np.asarray(q, dtype=float)
        shaped = {k: (None if x is None else np.asarray(x, dtype=float)) for k, x in arrays.items()}
        lead = np.broadcast_shapes(q.shape[:-1], *(x.shape[:-1] for x in shaped.values() if x is not None))
        n, nq = self.chain.nv, self.chain.nq
        flat: dict[str, Any] = {k: (None if x is None else np.broadcast_to(x, lead + (n,)).reshape(-1, n))
                                for k, x in shaped.items()}
        states = np.broadcast_to(q, lead + (nq,)).reshape(-1, nq)
        value = self.evaluate(states, quantities=(quantity,), **flat)[quantity]
        return value.reshape(lead + value.shape[1:])

    def mass_matrix(self, q: ArrayLike) -> np.ndarray:
        return self._one("mass_matrix", q)

    def gravity_torque(self, q: ArrayLike) -> np.ndarray:
        return self._one("gravity_torque", q)

    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        return self._one("coriolis_matrix", q, v=v)

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> np.ndarray:
        return self._one("inverse_dynamics", q, v=v, a=a)

    def bias_force(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        return self._one("bias_force", q, v=v)

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> np.ndarray:
        return self._one("forward_dynamics", q, v=v, tau=tau)

    def kinetic_energy(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        return self._one("kinetic_energy", q, v=v)

    def potential_energy(self, q: ArrayLike) -> np.ndarray:
        return self._one("potential_energy", q)

    def space_jacobian(self, q: ArrayLike) -> np.ndarray:
        return self._one("space_jacobian", q)

    def momentum(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        return self._one("momentum", q, v=v)

    def dH_dp(self, q: ArrayLike, p: ArrayLike) -> np.ndarray:
        """The velocity ``v`` with ``M v = p`` (Pinocchio's M)."""
        return self._one("dH_dp", q, p=p)

    def dH_dq(self, q: ArrayLike, p: ArrayLike) -> np.ndarray:
        """``g - C^T v`` with ``v = M^-1 p`` (Pinocchio's g, C, M)."""
        return self._one("dH_dq", q, p=p)

    def momentum_rate(self, q: ArrayLike, p: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """``tau + C^T v - g`` with ``v = M^-1 p``."""
        return self._one("momentum_rate", q, p=p, tau=tau)

    def hamiltonian(self, q: ArrayLike, p: ArrayLike) -> np.ndarray:
        return self._one("hamiltonian", q, p=p)

    def total_momentum(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        return self._one("total_momentum", q, v=v)

    def home_inertias(self) -> np.ndarray:
        """Each body's spatial inertia at the home pose, world frame, angular first: ``(n_joints, 6, 6)``."""
        return self.evaluate(self.neutral()[None], quantities=(), extras=("link_inertias",))["link_inertias"][0]
