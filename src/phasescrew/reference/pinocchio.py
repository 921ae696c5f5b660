"""The Pinocchio side: reference values in phasescrew's conventions, through one path.

This is the only module where the two conventions meet (the engine never
imports Pinocchio):

* joints are matched **by name** (Pinocchio orders tree siblings by its own rule);
* continuous joints are ``(cos, sin)`` pairs in Pinocchio's ``q`` and angles in ours;
  planar joints ``(x, y, cos, sin)`` there and ``(x, y, theta)`` here, with the same
  child-frame velocity ``(vx, vy, omega)`` (so the velocity conversion is the identity);
* floating joints and the free base (Pinocchio's ``JointModelFreeFlyer``, built as the
  root ``root_joint`` for a chain loaded with ``floating_base=True``) share ``q``
  (position, quaternion ``(qx, qy, qz, qw)``, normalised here), and their velocities
  and forces are permutations: Pinocchio's ``(v; omega)`` / ``(f; n)``, ours ``(omega; v)`` / ``(n; f)``;
* Pinocchio's spatial vectors are ``(linear; angular)``, ours ``(angular; linear)``:
  rows (and for inertias, columns too) are swapped;
* coupled mimic joints (a chain loaded with ``mimic=True``) are evaluated on
  Pinocchio's *uncoupled* model with the coupling matrix ``S`` (``pin_v = S v``,
  ``pin_q = S q + offset``): ``M -> S^T M S``, ``C -> S^T C S``, forces ``-> S^T f``,
  ``J -> J S``; forward dynamics solves ``(S^T M S) a = tau - S^T h`` (Pinocchio's own
  ``mimic=True`` models cannot run ``aba`` or the energies);
* ``model.armature`` is zeroed (URDF carries none, but SRDF-aware loaders add it);
* gravity is set to the chain's.

Every reference value -- for :func:`phasescrew.validate`, the tests and the
paper's verdict -- comes from :meth:`PinocchioReference.evaluate`: one Python
loop over the states, as a user would call Pinocchio, computing in one pass
per state only what the requested quantities need (M is computed once and
reused by the momentum side). The per-quantity methods
(:meth:`~PinocchioReference.mass_matrix`, ...) are one ``evaluate`` call each.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError, PinocchioError
from ..model.chain import Chain
from ._capture import captured_output, log_lines
from .derivatives import derivative_values
from .quantities import ARGUMENTS, DERIVATIVE_NAMES, NAMES

__all__ = ["PinocchioReference", "pinocchio_version", "ALL_QUANTITIES", "EXTRAS"]

#: The quantities Pinocchio gives a reference value of: every quantity of the registry.
ALL_QUANTITIES = NAMES

#: Values beyond the registry that :meth:`PinocchioReference.evaluate` can add (the paper's verdict needs them):
#: ``link_twists`` ``(B, dof, 6)``, the world twist ``(w; v)`` at the origin of each joint's body
#: (``getVelocity(..., WORLD)``); ``link_inertias`` ``(B, dof, 6, 6)``, each body's spatial inertia in the
#: world frame about the origin, angular-first blocks (``oMi.act(inertias)``); ``left_dH_dq`` ``(B, nv)``, the
#: derivative of ``H`` at fixed ``p`` along each coordinate's group motion ``q (+) eps e_c`` (the left-trivialised
#: derivative; ``dH/dq`` itself on 1-DoF joints), ``-1/2 v^T (D_c M) v + g_c`` with ``v = M^-1 p`` and ``D_c M``
#: from ``computeRNEADerivatives(q, 0, v)`` minus ``computeGeneralizedGravityDerivatives``.
EXTRAS = ("link_twists", "link_inertias", "left_dH_dq")

_SWAP = np.r_[3:6, 0:3]
#: The quantities defined at the world origin: evaluated where the robot is (see ``_translated``).
_AT_ORIGIN = ("space_jacobian", "total_momentum")


def pinocchio_version() -> str:
    try:
        import pinocchio
        return pinocchio.__version__
    except Exception:  # noqa: BLE001 - a version string, never an error
        return "unavailable"


def _build_model(pin, chain: Chain):
    """Pinocchio's model of the chain's URDF text (a free-flyer root for ``floating_base``, mimic joints
    uncoupled); a refusal becomes one :class:`PinocchioError` line."""
    if not chain.urdf_text:
        raise InvalidInputError(f"chain {chain.name!r} carries no URDF text for Pinocchio")
    with captured_output() as log:
        try:
            if chain.floating_base:
                model = pin.buildModelFromXML(chain.urdf_text, pin.JointModelFreeFlyer())
            else:
                model = pin.buildModelFromXML(chain.urdf_text)
        except Exception as exc:  # noqa: BLE001 - Pinocchio raises several kinds
            error = exc
        else:
            error = None
    if error is not None:
        said = [line for line in log_lines(log[0]) if line]
        reason = "; ".join(dict.fromkeys(said)) or " ".join(str(error).split())
        raise PinocchioError(f"{chain.source}: Pinocchio (urdfdom) refuses this URDF: {reason}") from None
    return model


#: Pinocchio's ``(nq, nv)`` of each of our joint types (mimic joints are 1-DoF in the uncoupled model).
_PIN_NQ = {"revolute": 1, "prismatic": 1, "continuous": 2, "planar": 4, "floating": 7}


class PinocchioReference:
    """Pinocchio's model of a chain's URDF, with conversions to the chain's conventions."""

    def __init__(self, chain: Chain, *, model=None) -> None:
        import pinocchio as pin
        self.pin = pin
        self.chain = chain
        if model is None:
            model = _build_model(pin, chain)
        model.armature[:] = 0.0
        model.gravity.linear = np.asarray(chain.gravity, dtype=float)
        self.model = model
        self.data = model.createData()
        names = list(model.names)[1:]
        ours = set(chain.joint_names)
        n_mimic = sum(m >= 0 for m in chain.mimic_master)
        if set(names) != ours or model.nv != chain.nv + n_mimic:
            raise PinocchioError(f"robot {chain.name!r}: Pinocchio's joints {sorted(names)} differ from "
                                 f"phasescrew's {sorted(ours)}")
        self.joint_id = np.empty(chain.n_joints, dtype=int)
        self.pin_q = np.empty(chain.n_joints, dtype=int)     # Pinocchio's idx_q and idx_v of each of our joints
        self.pin_v = np.empty(chain.n_joints, dtype=int)
        self.perm = np.empty(chain.nv, dtype=int)            # Pinocchio's v index of each of our coordinates
        for j, name in enumerate(chain.joint_names):
            jid = model.getJointId(name)
            self.joint_id[j] = jid
            self.pin_q[j], self.pin_v[j] = model.idx_qs[jid], model.idx_vs[jid]
            if chain.mimic_master[j] >= 0:
                continue
            if model.nqs[jid] != _PIN_NQ[chain.joint_types[j]]:
                raise PinocchioError(f"robot {chain.name!r}: Pinocchio models joint {name!r} "
                                     f"({chain.joint_types[j]}) with nq = {model.nqs[jid]}")
            vi, nv, pv = chain.v_index[j], chain.joint_nv[j], self.pin_v[j]
            if chain.joint_types[j] == "floating":          # ours (omega; v), Pinocchio's (v; omega)
                self.perm[vi:vi + 6] = np.r_[pv + 3:pv + 6, pv:pv + 3]
            else:
                self.perm[vi:vi + nv] = np.arange(pv, pv + nv)
        self.coupled = chain.has_mimic
        # pin_v = S v: the rows of the independent coordinates are a permutation; a mimic row holds its multiplier.
        self.S = self.to_pin_v(np.eye(chain.nv)).T if self.coupled else None

    # ------------------------------------------------------------------ conversions
    def to_pin_q(self, q) -> np.ndarray:
        """Our ``q`` ``(..., nq)`` as Pinocchio's ``(..., model.nq)``: quaternions normalised, mimic joints filled in."""
        c = self.chain
        q = np.asarray(q, dtype=float)
        out = np.zeros(q.shape[:-1] + (self.model.nq,))
        for j, t in enumerate(c.joint_types):
            iq, m = self.pin_q[j], c.mimic_master[j]
            if m >= 0:
                x = c.mimic_multiplier[j] * q[..., c.q_index[m]] + c.mimic_offset[j]
                if t == "continuous":
                    out[..., iq], out[..., iq + 1] = np.cos(x), np.sin(x)
                else:
                    out[..., iq] = x
                continue
            qi = c.q_index[j]
            if t == "continuous":
                out[..., iq] = np.cos(q[..., qi])
                out[..., iq + 1] = np.sin(q[..., qi])
            elif t == "planar":
                out[..., iq:iq + 2] = q[..., qi:qi + 2]
                out[..., iq + 2] = np.cos(q[..., qi + 2])
                out[..., iq + 3] = np.sin(q[..., qi + 2])
            elif t == "floating":
                out[..., iq:iq + 3] = q[..., qi:qi + 3]
                quat = q[..., qi + 3:qi + 7]
                out[..., iq + 3:iq + 7] = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
            else:
                out[..., iq] = q[..., qi]
        return out

    def to_pin_v(self, v) -> np.ndarray:
        """``S v``: our velocities (or accelerations) ``(..., nv)`` as Pinocchio's ``(..., model.nv)``."""
        c = self.chain
        v = np.asarray(v, dtype=float)
        out = np.zeros(v.shape[:-1] + (self.model.nv,))
        out[..., self.perm] = v
        for j, m in enumerate(c.mimic_master):
            if m >= 0:
                out[..., self.pin_v[j]] = c.mimic_multiplier[j] * v[..., c.v_index[m]]
        return out

    def from_pin_vec(self, x) -> np.ndarray:
        """``S^T x``: a Pinocchio force (or, without mimic joints, velocity) vector ``(..., model.nv)`` in ours."""
        x = np.asarray(x)
        return x @ self.S if self.coupled else x[..., self.perm]

    def from_pin_mat(self, X) -> np.ndarray:
        """``S^T X S``: a Pinocchio ``(..., model.nv, model.nv)`` matrix in ours."""
        X = np.asarray(X)
        if self.coupled:
            return np.swapaxes(self.S, 0, 1) @ X @ self.S
        return X[..., self.perm[:, None], self.perm[None, :]]

    def from_pin_jacobian(self, J) -> np.ndarray:
        """``J S`` with rows swapped to (angular; linear): Pinocchio's ``(..., 6, model.nv)`` world Jacobian in ours."""
        J = np.asarray(J)[..., _SWAP, :]
        return J @ self.S if self.coupled else J[..., self.perm]

    def neutral(self) -> np.ndarray:
        """Our ``q`` of the home pose (unit quaternions on floating joints), ``(nq,)``."""
        q = np.zeros(self.chain.nq)
        for j, t in enumerate(self.chain.joint_types):
            if t == "floating" and self.chain.mimic_master[j] < 0:
                q[self.chain.q_index[j] + 6] = 1.0
        return q

    # ------------------------------------------------------------------ the one path
    def evaluate(self, q, v=None, a=None, tau=None, *, p=None, quantities=ALL_QUANTITIES,
                 extras=()) -> dict[str, np.ndarray]:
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
        :func:`.derivatives.derivative_values` (with ``"<name>:precision"`` for the differenced ones).

        The result always holds ``"mass_matrix"`` and ``"p"``; it holds
        ``"v_p"`` when a quantity of ``(q, p)`` was asked for.
        Arrays are in phasescrew's conventions (joint order
        ``chain.joint_names``, screws angular first). Raises
        ``numpy.linalg.LinAlgError`` if M is singular and such a quantity
        was asked for.
        """
        pin, m, d = self.pin, self.model, self.data
        want = set(quantities)
        unknown = sorted(want - set(ALL_QUANTITIES + DERIVATIVE_NAMES)) + sorted(set(extras) - set(EXTRAS))
        if unknown:
            raise InvalidInputError(f"unknown quantities {unknown}; known: "
                                    f"{', '.join(ALL_QUANTITIES + DERIVATIVE_NAMES + EXTRAS)}")
        derivatives = want & set(DERIVATIVE_NAMES)          # Pinocchio's derivatives: .derivatives
        want -= derivatives
        extras = set(extras)
        n, nq, nj = self.chain.nv, self.chain.nq, self.chain.n_joints
        q = np.asarray(q, dtype=float).reshape(-1, nq)
        B, nv = q.shape[0], m.nv
        v, a, tau = (np.zeros((B, n)) if x is None else np.broadcast_to(np.asarray(x, dtype=float), (B, n))
                     for x in (v, a, tau))
        solves = any("p" in ARGUMENTS[k] for k in want)      # the quantities of (q, p) solve M v = p
        need_g = bool(want & {"gravity_torque", "dH_dq", "momentum_rate"})
        need_pe = bool(want & {"potential_energy", "hamiltonian"})
        per_state = {
            "coriolis_matrix": lambda x, b: np.reshape(pin.computeCoriolisMatrix(m, d, x, vp[b]), (nv, nv)),
            "inverse_dynamics": lambda x, b: pin.rnea(m, d, x, vp[b], ap[b]),
            "bias_force": lambda x, b: pin.nonLinearEffects(m, d, x, vp[b]),
            "forward_dynamics": lambda x, b: pin.aba(m, d, x, vp[b], tp[b]),
            "kinetic_energy": lambda x, b: pin.computeKineticEnergy(m, d, x, vp[b]),
            "space_jacobian": lambda x, b: np.reshape(pin.computeJointJacobians(m, d, x), (6, nv)),
            "total_momentum": lambda x, b: self._centroidal_momentum(x, vp[b]),
        }
        shapes = {"coriolis_matrix": (nv, nv), "inverse_dynamics": (nv,), "bias_force": (nv,),
                  "forward_dynamics": (nv,), "kinetic_energy": (), "space_jacobian": (6, nv), "total_momentum": (9,)}
        if self.coupled and "forward_dynamics" in want:     # no aba on the uncoupled model: solve (S^T M S) a = tau - h
            want = (want - {"forward_dynamics"}) | {"bias_force"}
            coupled_aba = True
        else:
            coupled_aba = False
        todo = [k for k in per_state if k in want]
        qp, vp, ap, tp = self.to_pin_q(q), self.to_pin_v(v), self.to_pin_v(a), self.to_pin_v(tau)
        qt = self._translated(qp)
        raw = {k: np.empty((B,) + shapes[k]) for k in todo}
        Mp = np.empty((B, nv, nv))
        gp = np.empty((B, nv)) if need_g else None
        pe = np.empty(B) if need_pe else None
        Vw = np.empty((B, nj, 6)) if "link_twists" in extras else None
        Nw = np.empty((B, nj, 6, 6)) if "link_inertias" in extras else None
        jids = [int(j) for j in self.joint_id]
        for b in range(B):
            x = qt[b]
            Mp[b] = np.reshape(pin.crba(m, d, x), (nv, nv))     # 1-dof results come back flat
            if gp is not None:
                gp[b] = pin.computeGeneralizedGravity(m, d, x)
            if pe is not None:
                pe[b] = pin.computePotentialEnergy(m, d, qp[b])
            for k in todo:
                raw[k][b] = per_state[k](qp[b] if k in _AT_ORIGIN else x, b)
            if Vw is not None or Nw is not None:
                pin.forwardKinematics(m, d, qp[b], vp[b])
                for j, jid in enumerate(jids):
                    if Vw is not None:
                        Vw[b, j] = np.asarray(pin.getVelocity(m, d, jid, pin.ReferenceFrame.WORLD).vector)[_SWAP]
                    if Nw is not None:
                        Nw[b, j] = d.oMi[jid].act(m.inertias[jid]).matrix()[np.ix_(_SWAP, _SWAP)]
        Mp = np.triu(Mp) + np.swapaxes(np.triu(Mp, 1), -1, -2)     # CRBA fills the upper triangle
        M = self.from_pin_mat(Mp)
        out: dict[str, np.ndarray] = {"mass_matrix": M}
        out["p"] = (M @ v[..., None])[..., 0] if p is None else np.asarray(p, dtype=float).reshape(B, n)
        if "momentum" in want:
            out["momentum"] = (M @ v[..., None])[..., 0]
        g = self.from_pin_vec(gp) if gp is not None else None
        if "gravity_torque" in want:
            out["gravity_torque"] = g
        if "potential_energy" in want:
            out["potential_energy"] = pe
        for k in todo:
            if k in ("coriolis_matrix",):
                out[k] = self.from_pin_mat(raw[k])
            elif k == "kinetic_energy":
                out[k] = raw[k]
            elif k == "total_momentum":                      # (k_G, l, c) per state -> (k_G + c x l; l)
                ang, lin, com = raw[k][:, 0:3], raw[k][:, 3:6], raw[k][:, 6:9]
                out[k] = np.concatenate([ang + np.cross(com, lin), lin], axis=-1)
            elif k == "space_jacobian":
                out[k] = self.from_pin_jacobian(raw[k])
            else:
                out[k] = self.from_pin_vec(raw[k])
        if coupled_aba:
            out["forward_dynamics"] = np.linalg.solve(M, (tau - out["bias_force"])[..., None])[..., 0]
            if "bias_force" not in quantities:
                del out["bias_force"]
        if Vw is not None:
            out["link_twists"] = Vw
        if Nw is not None:
            out["link_inertias"] = Nw
        if solves:
            vh = np.linalg.solve(M, out["p"][..., None])[..., 0]
            out["v_p"] = vh
            if "dH_dp" in want:
                out["dH_dp"] = vh
            vhp = self.to_pin_v(vh)
            need_c2 = bool(want & {"dH_dq", "momentum_rate"})
            C2 = np.empty((B, nv, nv)) if need_c2 else None
            ke2 = np.empty(B) if "hamiltonian" in want else None
            for b in range(B):
                if C2 is not None:
                    C2[b] = np.reshape(pin.computeCoriolisMatrix(m, d, qt[b], vhp[b]), (nv, nv))
                if ke2 is not None:
                    ke2[b] = pin.computeKineticEnergy(m, d, qt[b], vhp[b])
            if C2 is not None:
                dq = g - (np.swapaxes(self.from_pin_mat(C2), -1, -2) @ vh[..., None])[..., 0]
                if "dH_dq" in want:
                    out["dH_dq"] = dq
                if "momentum_rate" in want:
                    out["momentum_rate"] = tau - dq
            if ke2 is not None:
                out["hamiltonian"] = ke2 + pe
        if derivatives:
            out.update(derivative_values(self, derivatives, q, v, a, tau, out["p"], M))
        if "left_dH_dq" in extras:
            vh = out.get("v_p")
            if vh is None:
                vh = np.linalg.solve(M, out["p"][..., None])[..., 0]
            out["left_dH_dq"] = self._left_dH_dq(qt, vh)
        return out

    def _translated(self, qp) -> np.ndarray:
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

    def _left_dH_dq(self, qt, v) -> np.ndarray:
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

    def _centroidal_momentum(self, x, vp) -> np.ndarray:
        """Pinocchio's centroidal momentum at ``(x, vp)`` (its coordinates): ``(k_G, l, c)``, ``(9,)``.

        :meth:`evaluate` moves the batch to the origin afterwards, ``(k_G + c x l; l)``, in one array operation.
        """
        pin, m, d = self.pin, self.model, self.data
        h = pin.computeCentroidalMomentum(m, d, x, vp)
        return np.concatenate([np.asarray(h.angular), np.asarray(h.linear), np.asarray(d.com[0])])

    # ------------------------------------------------------------------ one quantity at a time
    def _one(self, quantity: str, q, **arrays) -> np.ndarray:
        """``evaluate`` for one quantity, keeping the leading axes of the (broadcast) states."""
        q = np.asarray(q, dtype=float)
        shaped = {k: (None if x is None else np.asarray(x, dtype=float)) for k, x in arrays.items()}
        lead = np.broadcast_shapes(q.shape[:-1], *(x.shape[:-1] for x in shaped.values() if x is not None))
        n, nq = self.chain.nv, self.chain.nq
        flat = {k: (None if x is None else np.broadcast_to(x, lead + (n,)).reshape(-1, n)) for k, x in shaped.items()}
        states = np.broadcast_to(q, lead + (nq,)).reshape(-1, nq)
        value = self.evaluate(states, quantities=(quantity,), **flat)[quantity]
        return value.reshape(lead + value.shape[1:])

    def mass_matrix(self, q):
        return self._one("mass_matrix", q)

    def gravity_torque(self, q):
        return self._one("gravity_torque", q)

    def coriolis_matrix(self, q, v):
        return self._one("coriolis_matrix", q, v=v)

    def inverse_dynamics(self, q, v, a):
        return self._one("inverse_dynamics", q, v=v, a=a)

    def bias_force(self, q, v):
        return self._one("bias_force", q, v=v)

    def forward_dynamics(self, q, v, tau):
        return self._one("forward_dynamics", q, v=v, tau=tau)

    def kinetic_energy(self, q, v):
        return self._one("kinetic_energy", q, v=v)

    def potential_energy(self, q):
        return self._one("potential_energy", q)

    def space_jacobian(self, q):
        return self._one("space_jacobian", q)

    def momentum(self, q, v):
        return self._one("momentum", q, v=v)

    def dH_dp(self, q, p):
        """The velocity ``v`` with ``M v = p`` (Pinocchio's M)."""
        return self._one("dH_dp", q, p=p)

    def dH_dq(self, q, p):
        """``g - C^T v`` with ``v = M^-1 p`` (Pinocchio's g, C, M)."""
        return self._one("dH_dq", q, p=p)

    def momentum_rate(self, q, p, tau):
        """``tau + C^T v - g`` with ``v = M^-1 p``."""
        return self._one("momentum_rate", q, p=p, tau=tau)

    def hamiltonian(self, q, p):
        return self._one("hamiltonian", q, p=p)

    def total_momentum(self, q, v):
        return self._one("total_momentum", q, v=v)

    def home_inertias(self) -> np.ndarray:
        """Each body's spatial inertia at the home pose, world frame, angular first: ``(n_joints, 6, 6)``."""
        return self.evaluate(self.neutral()[None], quantities=(), extras=("link_inertias",))["link_inertias"][0]
