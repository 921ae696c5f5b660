"""The paper's equations, verdict by verdict: literal forms against Pinocchio (eqs. 20-71, A1-A15).

For every equation, every reading of its print (``form``) and every robot,
:func:`run_equations` evaluates the literal form of :mod:`phasescrew.literal`
on random states and compares it with the reference: Pinocchio (RNEA, ABA,
CRBA, Coriolis matrix, energies, joint placements, world velocities and
inertias), or the engine where Pinocchio has no counterpart (the gravity
co-screw). The error is :func:`phasescrew.metrics.relative_errors`: worst
absolute deviation over the components of one state divided by the largest
reference magnitude over all states (floored at the quantity's natural
scale, ``max|M|`` for torques, momenta and energies). Verdicts:

* ``holds`` -- worst relative error <= :data:`TOLERANCE` (1e-9);
* ``fails`` -- larger; the worst state is kept as counterexample (state,
  both values, denominator) and :func:`recheck` re-runs it;
* ``undefined`` -- the printed form cannot be evaluated (reason in ``note``).

Robots: the paper's two arms, five fixed-base arms of example-robot-data
(full-rank link inertias, unlike the paper's point masses; ``panda`` is a
tree: two finger joints hang off the wrist) and seeded random trees
(:func:`random_tree_urdf`).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import literal as lit
from .chain import Chain, load_robot, load_urdf
from .metrics import draw_states, relative_errors

__all__ = ["TOLERANCE", "ARMS", "PAPER_ROBOTS", "RANDOM_TREES", "GAINS", "Check", "CHECKS", "NOT_EVALUATED",
           "random_tree_urdf", "load_paper_robot", "robot_list", "Context", "evaluate", "run_equations",
           "recheck", "find_check", "split_form"]

TOLERANCE = 1e-9
PAPER_ROBOTS = ("paper_1dof", "paper_2dof")
ARMS = ("ur5", "xarm7", "panda", "kinova", "z1")
RANDOM_TREES = 3
#: Tables 2 and 4 (identical for both robots).
GAINS = {"K": 1.0, "KS": 10.0, "Kp": 25.0, "Kv": 25.0}
_SWAP = np.r_[3:6, 0:3]


# --------------------------------------------------------------------------- robots

def random_tree_urdf(index: int, seed: int = 0) -> str:
    """URDF text of a reproducible random tree (``numpy.random.default_rng([seed, index])``).

    ``3 + 2 index`` moving joints (revolute, continuous, prismatic) plus one
    fixed joint, random parents, axes, origins and rpy; every link carries
    mass and a positive-definite inertia (so every ``N_i`` is invertible).
    """
    rng = np.random.default_rng([seed, 7919, index])
    n = 3 + 2 * index
    name = f"random_tree_{index}"
    lines = [f'<robot name="{name}">', '  <link name="link0"/>']
    parents = [int(rng.integers(0, i)) if i > 1 else 0 for i in range(1, n + 2)]
    types = [str(rng.choice(["revolute", "revolute", "continuous", "prismatic"])) for _ in range(n)]
    types.insert(int(rng.integers(1, n + 1)), "fixed")
    types[0] = "revolute"
    for i in range(1, n + 2):
        m = float(rng.uniform(0.2, 3.0))
        sec = rng.uniform(0.01, 0.5, 3)
        ixx, iyy, izz = (float(x) for x in (sec[1] + sec[2], sec[0] + sec[2], sec[0] + sec[1]))
        xyz = rng.uniform(-0.5, 0.5, 3)
        rpy = rng.uniform(-np.pi, np.pi, 3)
        lines += [f'  <link name="link{i}">', "    <inertial>",
                  f'      <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>', f'      <mass value="{m!r}"/>',
                  f'      <inertia ixx="{ixx!r}" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz!r}"/>',
                  "    </inertial>", "  </link>"]
    for i in range(1, n + 2):
        jt = types[i - 1]
        axis = rng.standard_normal(3)
        axis /= np.linalg.norm(axis)
        xyz = rng.uniform(-0.6, 0.6, 3)
        rpy = rng.uniform(-np.pi, np.pi, 3)
        lines += [f'  <joint name="joint{i}" type="{jt}">', f'    <parent link="link{parents[i - 1]}"/>',
                  f'    <child link="link{i}"/>', f'    <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>']
        if jt != "fixed":
            lines.append(f'    <axis xyz="{_v(axis)}"/>')
        if jt in ("revolute", "prismatic"):
            lines.append('    <limit lower="-3.2" upper="3.2" effort="10" velocity="10"/>')
        lines.append("  </joint>")
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def _v(x) -> str:
    return " ".join(repr(float(c)) for c in x)


def load_paper_robot(name: str, seed: int = 0) -> Chain:
    """A robot of the verdict by name: ``random_tree_<k>`` is :func:`random_tree_urdf` (k, seed)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if name.startswith("random_tree_"):
            return load_urdf(random_tree_urdf(int(name.rsplit("_", 1)[1]), seed))
        return load_robot(name)


def robot_list() -> list[str]:
    return list(PAPER_ROBOTS) + list(ARMS) + [f"random_tree_{k}" for k in range(RANDOM_TREES)]


# --------------------------------------------------------------------------- Pinocchio values

def _pinocchio_values(chain: Chain, q, v, a, tau) -> dict:
    """Per-state Pinocchio quantities in phasescrew's conventions (one Python loop over states)."""
    from .reference import PinocchioReference
    ref = PinocchioReference(chain)
    pin, model, data = ref.pin, ref.model, ref.data
    B, n = q.shape
    out = {k: np.empty(s) for k, s in {
        "M": (B, n, n), "C": (B, n, n), "g": (B, n), "rnea": (B, n), "aba": (B, n), "KE": (B,), "PE": (B,),
        "J": (B, 6, n), "V": (B, n, 6), "N": (B, n, 6, 6)}.items()}
    jids = [int(j) for j in ref.joint_id]
    world = pin.ReferenceFrame.WORLD
    for b in range(B):
        qp, vp, ap, tp = ref.to_pin_q(q[b]), ref.to_pin_v(v[b]), ref.to_pin_v(a[b]), ref.to_pin_v(tau[b])
        nv = model.nv
        M = np.asarray(pin.crba(model, data, qp)).reshape(nv, nv)
        out["M"][b] = ref.from_pin_mat(np.triu(M) + np.triu(M, 1).T)
        out["C"][b] = ref.from_pin_mat(np.asarray(pin.computeCoriolisMatrix(model, data, qp, vp)).reshape(nv, nv))
        out["g"][b] = ref.from_pin_vec(np.asarray(pin.computeGeneralizedGravity(model, data, qp)).reshape(nv))
        out["rnea"][b] = ref.from_pin_vec(np.asarray(pin.rnea(model, data, qp, vp, ap)).reshape(nv))
        out["aba"][b] = ref.from_pin_vec(np.asarray(pin.aba(model, data, qp, vp, tp)).reshape(nv))
        out["KE"][b] = pin.computeKineticEnergy(model, data, qp, vp)
        out["PE"][b] = pin.computePotentialEnergy(model, data, qp)
        J = np.asarray(pin.computeJointJacobians(model, data, qp)).reshape(6, nv)
        out["J"][b] = J[_SWAP][:, ref.v_index]
        pin.forwardKinematics(model, data, qp, vp)
        for j, jid in enumerate(jids):
            out["V"][b, j] = np.asarray(pin.getVelocity(model, data, jid, world).vector)[_SWAP]
            out["N"][b, j] = data.oMi[jid].act(model.inertias[jid]).matrix()[np.ix_(_SWAP, _SWAP)]
    return out


# --------------------------------------------------------------------------- context

@dataclass
class Context:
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
    _home: "Context | None" = field(default=None, init=False, repr=False)

    def __post_init__(self):
        self.pin = _pinocchio_values(self.chain, self.q, self.v, self.a, self.tau)
        self.p = (self.pin["M"] @ self.v[..., None])[..., 0]
        self.mass_scale = float(np.max(np.abs(self.pin["M"])))

    @classmethod
    def draw(cls, chain: Chain, samples: int, seed: int) -> "Context":
        """States of :func:`~phasescrew.metrics.draw_states` plus targets from ``default_rng([seed, 1])``."""
        st = draw_states(chain.dof, samples, seed)
        rng = np.random.default_rng([seed, 1])
        theta_d = rng.uniform(-np.pi, np.pi, (samples, chain.dof))
        p_d = rng.standard_normal((samples, chain.dof))
        pdot_d = rng.standard_normal((samples, chain.dof))
        return cls(chain, st["q"], st["v"], st["a"], st["tau"], theta_d, p_d, pdot_d)

    def home(self) -> "Context":
        """The same states with ``q = 0`` (eqs. 20-25, 59-60 hold "in the home position")."""
        if self._home is None:
            self._home = Context(self.chain, np.zeros_like(self.q), self.v, self.a, self.tau,
                                 self.theta_d, self.p_d, self.pdot_d)
        return self._home

    def pdot(self, tau) -> np.ndarray:
        """Pinocchio's ``dp/dt = tau + C^T v - g`` at the states, for any torque ``tau`` ``(B, dof)``."""
        return tau + (np.swapaxes(self.pin["C"], -1, -2) @ self.v[..., None])[..., 0] - self.pin["g"]


# --------------------------------------------------------------------------- checks

Result = tuple  # (value, reference, floor)


@dataclass(frozen=True)
class Check:
    """One equation in one reading: ``fn(ctx) -> (value, reference, floor)`` on the states of ``ctx``."""

    eq: str
    form: str
    note: str
    fn: Callable[[Context], Result]
    robots: Callable[[Chain], bool] = lambda c: True
    home: bool = False


CHECKS: list[Check] = []


def _check(eq, form, note, *, robots=None, home=False):
    def deco(fn):
        CHECKS.append(Check(eq, form, note, fn, robots or (lambda c: True), home))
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


# ---- eqs. 20-25: screws from GA, at the home position

@_check("20", P_, "v(0) = (L x x) thetadot with L = w I (L* = w, the axis), x a point on the axis, "
        "against the linear part of Pinocchio's joint Jacobian column at q = 0 times thetadot. "
        "L x x = x cross w = -w cross x. Revolute/continuous joints only.", robots=_has_revolute, home=True)
def _eq20(ctx):
    c = ctx.chain
    axes, pts = lit.joint_frames(c)
    r = _revolute(c)
    val = lit.eq20_linear_velocity(axes, pts, ctx.v)[:, r]
    ref = (np.swapaxes(ctx.pin["J"][:, 3:, :], -1, -2) * ctx.v[..., None])[:, r]
    return val, ref, 0.0


@_check("23", P_, "w(0) = L* thetadot (Definition 5) against the angular part of Pinocchio's Jacobian at q = 0.",
        robots=_has_revolute, home=True)
def _eq23(ctx):
    c = ctx.chain
    axes, _ = lit.joint_frames(c)
    r = _revolute(c)
    val = lit.eq23_angular_velocity(axes, ctx.v)[:, r]
    ref = (np.swapaxes(ctx.pin["J"][:, :3, :], -1, -2) * ctx.v[..., None])[:, r]
    return val, ref, 0.0


@_check("24", P_ + " (reading: (L*; L x x) thetadot is joint j's velocity s_j(0) thetadot_j)",
        "Against Pinocchio's Jacobian column at q = 0 times thetadot_j.", robots=_has_revolute, home=True)
def _eq24a(ctx):
    r = _revolute(ctx.chain)
    val = lit.eq24_screws(ctx.chain, ctx.v)[:, r]
    ref = (np.swapaxes(ctx.pin["J"], -1, -2) * ctx.v[..., None])[:, r]
    return val, ref, 0.0


@_check("24", P_ + " (reading: the screw s(0) includes the trailing thetadot)",
        "s(0) is then a velocity, not a screw; against Pinocchio's Jacobian column at q = 0 (the screw). "
        "Used so in eq. 25 it would give sum s_j thetadot_j^2.", robots=_has_revolute, home=True)
def _eq24b(ctx):
    r = _revolute(ctx.chain)
    val = lit.eq24_screws(ctx.chain, ctx.v)[:, r]
    ref = np.broadcast_to(np.swapaxes(ctx.pin["J"], -1, -2), val.shape[:1] + (ctx.chain.dof, 6))[:, r]
    return val, ref, 0.0


@_check("24", "corrected", "s(0) = (L*; L x x) without the trailing thetadot (the screw), against Pinocchio's "
        "Jacobian columns at q = 0 (prismatic joints: (0; axis)).", home=True)
def _eq24c(ctx):
    val = np.broadcast_to(lit.eq24_screws(ctx.chain), (ctx.q.shape[0], ctx.chain.dof, 6))
    return val, np.swapaxes(ctx.pin["J"], -1, -2), 0.0


@_check("25", P_, "V_n(0) = sum_{j=1}^n s_j(0) thetadot_j at q = 0 for every link n (j over the joints between "
        "the base and link n), against Pinocchio's world velocity of each link at q = 0.", home=True)
def _eq25(ctx):
    return lit.eq25_home_twists(ctx.chain, ctx.v), ctx.pin["V"], 0.0


@_check("25", P_ + " (reading: j = 1..n by joint index, on a tree)",
        "On a tree the joints numbered before n include other branches.", robots=_tree, home=True)
def _eq25i(ctx):
    return lit.eq25_home_twists(ctx.chain, ctx.v, mode="index"), ctx.pin["V"], 0.0


# ---- eq. 26-27: current screws and twists

def _jac_cols(ctx):
    return np.swapaxes(ctx.pin["J"], -1, -2)


@_check("26", P_ + " (reading: product over the ancestors i of j, proximal first, no trailing thetadot)",
        "s_j = e^{th_1 ad(s_1(0))} ... e^{th_{j-1} ad(s_{j-1}(0))} s_j(0), generic 6x6 matrix exponentials, "
        "against Pinocchio's space Jacobian columns.")
def _eq26a(ctx):
    return lit.eq26_current_screws(ctx.chain, ctx.q), _jac_cols(ctx), 0.0


@_check("26", P_ + " (reading: product over the ancestors, distal first)",
        "The same factors in the reverse order: wrong as soon as two non-commuting ancestors precede j.")
def _eq26b(ctx):
    return lit.eq26_current_screws(ctx.chain, ctx.q, reading="product_distal_first"), _jac_cols(ctx), 0.0


@_check("26", P_ + " (reading: a single factor, i = the parent of j)",
        "s_j = e^{th_{j-1} ad(s_{j-1}(0))} s_j(0): right for j <= 2 only.")
def _eq26c(ctx):
    return lit.eq26_current_screws(ctx.chain, ctx.q, reading="parent"), _jac_cols(ctx), 0.0


@_check("26", P_ + " (reading: the trailing thetadot kept)",
        "s_j would be the velocity s_j thetadot_j, not a screw.")
def _eq26d(ctx):
    return lit.eq26_current_screws(ctx.chain, ctx.q, ctx.v, reading="trailing_thetadot"), _jac_cols(ctx), 0.0


@_check("26", "corrected", "s_j = (prod over the ancestors i of j, proximal first, of e^{th_i ad(s_i(0))}) s_j(0), "
        "without the trailing thetadot.")
def _eq26e(ctx):
    return lit.eq26_current_screws(ctx.chain, ctx.q), _jac_cols(ctx), 0.0


@_check("27", P_, "V_n = sum_j s_j thetadot_j over the joints between the base and link n (eq. 26 product "
        "reading), against Pinocchio's world velocity (at the world origin) of every link.")
def _eq27(ctx):
    return lit.eq27_twists(ctx.chain, ctx.q, ctx.v), ctx.pin["V"], 0.0


@_check("27", P_ + " (reading: j = 1..n by joint index, on a tree)",
        "On a tree the joints numbered before n include other branches.", robots=_tree)
def _eq27i(ctx):
    return lit.eq27_twists(ctx.chain, ctx.q, ctx.v, mode="index"), ctx.pin["V"], 0.0


@_check("A3", P_, "V_j = s_j thetadot_j: only the joint's own contribution; right for the first link only.")
def _eqA3(ctx):
    return lit.eqA3_twists(ctx.chain, ctx.q, ctx.v), ctx.pin["V"], 0.0


@_check("A3", "corrected", "V_j = sum_k s_k thetadot_k over j and its ancestors k (eq. 27), not s_j thetadot_j.")
def _eqA3c(ctx):
    return lit.eq27_twists(ctx.chain, ctx.q, ctx.v), ctx.pin["V"], 0.0


# ---- eq. 32-35: inertias, momenta, kinetic energy

@_check("32", P_ + " (reading: I about the world origin at home, C = [c], product over the ancestors)",
        "N_j = e^{-th ad^T} N_j(0) e^{-th ad} as the product over j and its ancestors (= Ad^-T N(0) Ad^-1), "
        "against Pinocchio's oMi.act(inertia) in angular-first order.")
def _eq32a(ctx):
    return lit.eq32_inertias(ctx.chain, ctx.q), ctx.pin["N"], 0.0


@_check("32", P_ + " (reading: I the inertia tensor about the centre of mass)",
        "N(0) = [[I_c, mC], [mC^T, m 1]] misses the parallel-axis term m [c]^T [c] (fails unless c = 0).")
def _eq32b(ctx):
    return lit.eq32_inertias(ctx.chain, ctx.q, home="com"), ctx.pin["N"], 0.0


@_check("32", P_ + " (reading: a single factor, joint j's own)",
        "N_j = e^{-th_j ad^T(s_j)} N_j(0) e^{-th_j ad(s_j)}: ignores the motion of the ancestors; right for j = 1.")
def _eq32c(ctx):
    return lit.eq32_inertias(ctx.chain, ctx.q, factors="own"), ctx.pin["N"], 0.0


@_check("32", "corrected", "N_j = (prod_i e^{-th_i ad^T(s_i(0))}) N_j(0) (prod_i e^{-th_i ad(s_i(0))}) over j and "
        "its ancestors (left proximal first, right distal first), N_j(0) = [[I_o, m[c]], [m[c]^T, m 1]] with I_o "
        "the rotational inertia about the world origin at home (I_c + m[c]^T[c]).")
def _eq32d(ctx):
    return lit.eq32_inertias(ctx.chain, ctx.q), ctx.pin["N"], 0.0


@_check("33", P_, "P_j = N_j V_j (eqs. 27, 32), against Pinocchio's world inertia times world velocity of link j.")
def _eq33(ctx):
    ref = np.einsum("bjkl,bjl->bjk", ctx.pin["N"], ctx.pin["V"])
    return lit.eq33_momenta(ctx.chain, ctx.q, ctx.v), ref, ctx.mass_scale


@_check("34", P_, "E_k = sum_j 1/2 (j_j . w_j + p_j . v_j), against Pinocchio's computeKineticEnergy.")
def _eq34(ctx):
    return lit.eq34_kinetic_energy(ctx.chain, ctx.q, ctx.v), ctx.pin["KE"], ctx.mass_scale


@_check("35", P_, "E_k = sum_j 1/2 V_j^T N_j V_j, against Pinocchio's computeKineticEnergy.")
def _eq35(ctx):
    return lit.eq35_kinetic_energy(ctx.chain, ctx.q, ctx.v), ctx.pin["KE"], ctx.mass_scale


@_check("36-37", P_, "E_p = sum_j g~^T c~_j with g~ = (-g e2; 0), c~ = (m c; m), e2 = up: gives "
        "-sum m g (c . e2), minus the potential energy; against Pinocchio's computePotentialEnergy.")
def _eq36a(ctx):
    return lit.eq36_potential_energy(ctx.chain, ctx.q), ctx.pin["PE"], ctx.mass_scale


@_check("36-37", "corrected", "g~ = (+g e2; 0) (equivalently E_p = -sum g~^T c~ with the printed g~): "
        "E_p = sum m g (c . e2). The 1-DoF example's G_1 and eqs. 40, 60-61 already use this sign.")
def _eq36b(ctx):
    return lit.eq36_potential_energy(ctx.chain, ctx.q, sign=1.0), ctx.pin["PE"], ctx.mass_scale


@_check("A1", P_, "L = sum 1/2 V^T N V - g~^T c~ with the printed g~ of eq. 37: E_k + E_p instead of "
        "E_k - E_p; against Pinocchio's kinetic minus potential energy.")
def _eqA1a(ctx):
    return lit.eqA1_lagrangian(ctx.chain, ctx.q, ctx.v), ctx.pin["KE"] - ctx.pin["PE"], ctx.mass_scale


@_check("A1", "corrected", "g~ = (+g e2; 0) in L = sum 1/2 V^T N V - g~^T c~.")
def _eqA1b(ctx):
    return lit.eqA1_lagrangian(ctx.chain, ctx.q, ctx.v, sign=1.0), ctx.pin["KE"] - ctx.pin["PE"], ctx.mass_scale


# ---- eqs. 39-41, A4, A9, A15: Euler-Lagrange terms

def _Mdot_v(ctx):
    C = ctx.pin["C"]
    return ((C + np.swapaxes(C, -1, -2)) @ ctx.v[..., None])[..., 0]


def _CTv(ctx):
    return (np.swapaxes(ctx.pin["C"], -1, -2) @ ctx.v[..., None])[..., 0]


@_check("39", P_, "d/dt(dL/dthetadot_i) with dV_j/dt = sum_k s_k a_k + [V_k, s_k] v_k (eq. A7's d s/dt = "
        "ad(V) s), sum over the descendants j of i; against M a + dM/dt v from Pinocchio (dM/dt = C + C^T).")
def _eq39(ctx):
    ref = (ctx.pin["M"] @ ctx.a[..., None])[..., 0] + _Mdot_v(ctx)
    return lit.eq39_dL_dthetadot_rate(ctx.chain, ctx.q, ctx.v, ctx.a), ref, ctx.mass_scale


@_check("A9", P_, "Same as eq. 39 with dV_j^T N_j s_i; against M a + dM/dt v (Pinocchio).")
def _eqA9(ctx):
    ref = (ctx.pin["M"] @ ctx.a[..., None])[..., 0] + _Mdot_v(ctx)
    return lit.eqA9_dL_dthetadot_rate(ctx.chain, ctx.q, ctx.v, ctx.a), ref, ctx.mass_scale


@_check("40", P_, "sum_j G_j^T s_i - V_j^T N_j [s_i, V_i] (V_i the twist of link i, j over the descendants of i), "
        "against dL/dtheta = C^T v - g of Pinocchio (L = E_k - E_p with Pinocchio's E_p, not the printed eq. 36).")
def _eq40(ctx):
    return lit.eq40_dL_dtheta(ctx.chain, ctx.q, ctx.v), _CTv(ctx) - ctx.pin["g"], ctx.mass_scale


@_check("40", P_ + " (reading: L built with eqs. 35-37 as printed)",
        "The printed E_p has the wrong sign, so dL/dtheta of the printed L is C^T v + g: eq. 40 does not "
        "follow from eq. 36-37 as printed.")
def _eq40b(ctx):
    return lit.eq40_dL_dtheta(ctx.chain, ctx.q, ctx.v), _CTv(ctx) + ctx.pin["g"], ctx.mass_scale


@_check("A15", P_, "Same as eq. 40; against C^T v - g (Pinocchio).")
def _eqA15(ctx):
    return lit.eq40_dL_dtheta(ctx.chain, ctx.q, ctx.v), _CTv(ctx) - ctx.pin["g"], ctx.mass_scale


@_check("41", P_, "tau_i = sum_j dV_j^T N_j s_i + V_j^T N_j [s_i, V_j] - G_j^T s_i (j over the descendants of i), "
        "against Pinocchio's RNEA.")
def _eq41(ctx):
    return lit.eq41_torques(ctx.chain, ctx.q, ctx.v, ctx.a), ctx.pin["rnea"], ctx.mass_scale


@_check("41", P_ + " (reading: j = i..n by joint index, on a tree)",
        "On a tree the joints numbered after i include other branches.", robots=_tree)
def _eq41i(ctx):
    return lit.eq41_torques(ctx.chain, ctx.q, ctx.v, ctx.a, mode="index"), ctx.pin["rnea"], ctx.mass_scale


@_check("A4", P_, "p_i = sum_j s_i^T N_j V_j with V_j the twist of link j (eq. 27), against M v (Pinocchio's CRBA).")
def _eqA4(ctx):
    return lit.eqA4_momentum(ctx.chain, ctx.q, ctx.v), ctx.p, ctx.mass_scale


@_check("A4", P_ + " (reading: V_j = s_j thetadot_j of eq. A3)", "With A3's twists the momentum misses the "
        "contributions of the ancestors' rates.")
def _eqA4b(ctx):
    return lit.eqA4_momentum(ctx.chain, ctx.q, ctx.v, twists="A3"), ctx.p, ctx.mass_scale


# ---- eqs. 42-48: Hamilton's equations (states (q, p), p = M v from Pinocchio)

@_check("42", P_, "H = sum p_i thetadot_i - L with L of eqs. 35-37 as printed: E_k - E_p instead of E_k + E_p; "
        "against Pinocchio's kinetic plus potential energy.")
def _eq42a(ctx):
    return lit.eq42_hamiltonian(ctx.chain, ctx.q, ctx.p), ctx.pin["KE"] + ctx.pin["PE"], ctx.mass_scale


@_check("42", "corrected", "The Legendre transform itself is right: with g~ = (+g e2; 0) in L, H = E_k + E_p.")
def _eq42b(ctx):
    return lit.eq42_hamiltonian(ctx.chain, ctx.q, ctx.p, sign=1.0), ctx.pin["KE"] + ctx.pin["PE"], ctx.mass_scale


@_check("43/46", P_, "dH/dp_i of eq. 42 by complex-step differentiation (thetadot = M^-1 p from eq. A4), against "
        "the state's velocity thetadot (p = M thetadot with Pinocchio's M).")
def _eq43(ctx):
    return lit.eq43_dH_dp(ctx.chain, ctx.q, ctx.p), ctx.v, 1.0


@_check("44", P_, "dH/dtheta = -dL/dtheta with eq. 40 literal, against Pinocchio's g - C^T v at fixed p.")
def _eq44(ctx):
    return -lit.eq40_dL_dtheta(ctx.chain, ctx.q, ctx.v), ctx.pin["g"] - _CTv(ctx), ctx.mass_scale


@_check("45", P_, "pdot = tau - dH/dtheta with dH/dtheta = -(eq. 40), against d(M v)/dt = M a + dM/dt v with "
        "a from Pinocchio's ABA (forward dynamics).")
def _eq45(ctx):
    val = ctx.tau + lit.eq40_dL_dtheta(ctx.chain, ctx.q, ctx.v)
    ref = (ctx.pin["M"] @ ctx.pin["aba"][..., None])[..., 0] + _Mdot_v(ctx)
    return val, ref, ctx.mass_scale


_H_FORMS = [
    ("inv", "all", "i", P_ + " (N_i^-1 P_i)",
     "N_i^-1 by linear solve; defined when every body inertia N_i is invertible (real links), then "
     "N_i^-1 P_i = V_i. The paper's point masses have rank-3 N_i."),
    ("pinv", "all", "i", P_ + " (reading: N_i^-1 as the pseudo-inverse N_i^+)",
     "N_i^+ P_i is V_i projected on the range of N_i; for a point mass it drops the rotation about the "
     "mass's own centre, which the bracket with s_i does not ignore."),
    ("twist", "own", "i", P_ + " (reading: the sum covers only the P term; -G_i^T s_i alone)",
     "With V_i for N_i^-1 P_i; the gravity of the descendants of i is then missing."),
    ("twist", "all", "j", P_ + " (reading: N_j^-1 P_j inside the sum)",
     "With V_j for N_j^-1 P_j (index j instead of i)."),
    ("twist", "all", "i", "corrected",
     "N_i^-1 P_i replaced by V_i, the twist of link i (= N_i^-1 P_i whenever N_i is invertible), "
     "both terms summed over the descendants j of i."),
]


def _make_h_checks():
    for inverse, g_sum, bidx, form, note in _H_FORMS:
        def f47(ctx, inverse=inverse, g_sum=g_sum, bidx=bidx):
            val = lit.eq47_dH_dtheta(ctx.chain, ctx.q, ctx.p, inverse=inverse, g_sum=g_sum, bracket_index=bidx)
            return val, ctx.pin["g"] - _CTv(ctx), ctx.mass_scale

        def f48(ctx, inverse=inverse, g_sum=g_sum, bidx=bidx):
            val = lit.eq48_momentum_rate(ctx.chain, ctx.q, ctx.p, ctx.tau, inverse=inverse, g_sum=g_sum,
                                         bracket_index=bidx)
            return val, ctx.pdot(ctx.tau), ctx.mass_scale
        CHECKS.append(Check("47", form, note + " Against Pinocchio's g - C^T v (v = M^-1 p).", f47))
        CHECKS.append(Check("48", form, note + " Against Pinocchio's tau + C^T v - g.", f48))


_make_h_checks()


# ---- eqs. 49-57: the control laws and their closed loops (paper gains, random constant targets)

_LAW_FORMS = [
    ("inv", "separate", P_ + " (reading: sum_j (-P_j^T[N_i^-1 P_i, s_i] - G_j^T s_i), both terms subtracted)",
     "Both terms summed over j and subtracted; the tail is then -(dH/dtheta_i) of eq. 47 up to the sign of "
     "the bracket, and the law cancels the dynamics. Undefined for singular N_i (the paper's point masses)."),
    ("inv", "one_sum", P_ + " (reading: -sum_j (P_j^T[N_i^-1 P_i, s_i] - G_j^T s_i), the grouping of eq. 47)",
     "Read with eq. 47's grouping the gravity term enters with the wrong sign (gravity doubled instead of "
     "cancelled). Undefined for singular N_i."),
    ("pinv", "separate", P_ + " (reading: pseudo-inverse N_i^+, both terms subtracted)", "See eq. 47."),
    ("twist", "separate", "corrected",
     "N_i^-1 P_i replaced by V_i; sum_j (-P_j^T[V_i, s_i] - G_j^T s_i) over the descendants j of i."),
]


def _sdot_true(ctx, tau):
    """dS/dt = -pdot - thetadot for constant targets (Pinocchio's pdot)."""
    return -ctx.pdot(tau) - ctx.v


def _make_law_checks():
    for inverse, grouping, form, note in _LAW_FORMS:
        def f49(ctx, inverse=inverse, grouping=grouping):
            tau = lit.eq49_torque(ctx.chain, ctx.q, ctx.p, ctx.theta_d, ctx.p_d, K, KS, inverse=inverse,
                                  grouping=grouping)
            S = lit.sliding_surface(ctx.q, ctx.p, ctx.theta_d, ctx.p_d)
            return _sdot_true(ctx, tau), -K * np.sign(S) - KS * S, ctx.mass_scale

        def f52(ctx, inverse=inverse, grouping=grouping):
            val = lit.eq52_sdot(ctx.chain, ctx.q, ctx.p, ctx.tau, inverse=inverse, grouping=grouping)
            return val, _sdot_true(ctx, ctx.tau), ctx.mass_scale

        def f55(ctx, inverse=inverse, grouping=grouping):
            tau = lit.eq55_torque(ctx.chain, ctx.q, ctx.p, ctx.theta_d, ctx.p_d, ctx.pdot_d, KP, KV,
                                  inverse=inverse, grouping=grouping)
            ref = KP * (ctx.theta_d - ctx.q) + KV * (ctx.p_d - ctx.p) + ctx.pdot_d
            return ctx.pdot(tau), ref, ctx.mass_scale
        CHECKS.append(Check("49", form, note + " Law applied to Pinocchio's dynamics (K = 1, K_S = 10, random "
                            "constant targets); the resulting dS/dt = -pdot - thetadot against the closed loop "
                            "the proof needs, -K sign(S) - K_S S.", f49))
        CHECKS.append(Check("52", form, note + " Printed dS/dt for a random torque, against -pdot - thetadot "
                            "(Pinocchio).", f52))
        CHECKS.append(Check("55", form, note + " Law applied to Pinocchio's dynamics (K_p = K_v = 25, random "
                            "targets and pdot_d); pdot against K_p theta~ + K_v p~ + pdot_d (the closed loop of "
                            "the proof).", f55))


_make_law_checks()


def _law49(ctx):
    return lit.eq49_torque(ctx.chain, ctx.q, ctx.p, ctx.theta_d, ctx.p_d, K, KS, inverse="twist")


def _law55(ctx):
    return lit.eq55_torque(ctx.chain, ctx.q, ctx.p, ctx.theta_d, ctx.p_d, ctx.pdot_d, KP, KV, inverse="twist")


def _surface(ctx):
    return lit.sliding_surface(ctx.q, ctx.p, ctx.theta_d, ctx.p_d)


@_check("51", P_, "The print's V(S-dot_i) = S_i x- S-dot_i, read literally: V of eq. 50 evaluated at S-dot is "
        "1/2 S-dot^2, not S S-dot (S-dot for the law of eq. 49 corrected).")
def _eq51a(ctx):
    S = _surface(ctx)
    Sd = _sdot_true(ctx, _law49(ctx))
    return 0.5 * Sd * Sd, S * Sd, ctx.mass_scale**2


@_check("51", "corrected", "dV/dt = S_i S-dot_i: the derivative of V = 1/2 S^2 along S-dot, by complex step "
        "(V(S + i h S-dot)), against S S-dot.")
def _eq51b(ctx):
    S = _surface(ctx)
    Sd = _sdot_true(ctx, _law49(ctx))
    h = 1e-30
    return np.imag(0.5 * (S + 1j * h * Sd) ** 2) / h, S * Sd, ctx.mass_scale**2


@_check("53", P_, "The print's left side V(S_i) = 1/2 S^2 against -K|S| - K_S S^2.")
def _eq53a(ctx):
    S = _surface(ctx)
    return 0.5 * S * S, -K * np.abs(S) - KS * S * S, ctx.mass_scale**2


@_check("53", "corrected", "dV/dt = S S-dot with S-dot from Pinocchio's dynamics under the law of eq. 49 "
        "(corrected), against -K|S| - K_S S^2.")
def _eq53b(ctx):
    S = _surface(ctx)
    return S * _sdot_true(ctx, _law49(ctx)), -K * np.abs(S) - KS * S * S, ctx.mass_scale**2


@_check("54", P_, "p~_i (not its derivative) against dH/dp_i - K sign(S_i) - K_S S_i, under the law of eq. 49 "
        "(corrected).")
def _eq54a(ctx):
    S = _surface(ctx)
    return ctx.p_d - ctx.p, ctx.v - K * np.sign(S) - KS * S, ctx.mass_scale


@_check("54", "corrected", "d p~_i/dt = -pdot_i (Pinocchio, law of eq. 49 corrected) against "
        "dH/dp_i - K sign(S_i) - K_S S_i.")
def _eq54b(ctx):
    S = _surface(ctx)
    return -ctx.pdot(_law49(ctx)), ctx.v - K * np.sign(S) - KS * S, ctx.mass_scale


def _ptilde_dot_55(ctx):
    return ctx.pdot_d - ctx.pdot(_law55(ctx))


@_check("56", P_, "K_p theta~ + K_v p~ + p~ (no dot on the last p~) against 0, under the law of eq. 55 "
        "(corrected); scale: max |K_p theta~ + K_v p~|.")
def _eq56a(ctx):
    th, pt = ctx.theta_d - ctx.q, ctx.p_d - ctx.p
    lhs = KP * th + KV * pt + pt
    return lhs, np.zeros_like(lhs), float(np.max(np.abs(KP * th + KV * pt)))


@_check("56", "corrected", "K_p theta~ + K_v p~ + d p~/dt = 0 with d p~/dt from Pinocchio's dynamics under the law "
        "of eq. 55 (corrected); scale: max |K_p theta~ + K_v p~|.")
def _eq56b(ctx):
    th, pt = ctx.theta_d - ctx.q, ctx.p_d - ctx.p
    lhs = KP * th + KV * pt + _ptilde_dot_55(ctx)
    return lhs, np.zeros_like(lhs), float(np.max(np.abs(KP * th + KV * pt)))


@_check("57", P_, "d p~/dt (Pinocchio, law of eq. 55 corrected) against -K_p theta~ - K_v p~. (Only the algebra: "
        "theta~ and p~ are not a linear system unless M is constant, see the controllers' verdict.)")
def _eq57(ctx):
    return _ptilde_dot_55(ctx), -KP * (ctx.theta_d - ctx.q) - KV * (ctx.p_d - ctx.p), ctx.mass_scale


# ---- the examples: 1-DoF (58-64) and 2-DoF (65-71)

_one, _two = _is("paper_1dof"), _is("paper_2dof")


@_check("58", P_ + " (s_1(0) = (e1e2*; e1e2 x 0) = (e3; 0))", "GA evaluation of the middle expression (paper "
        "basis mapped to the URDF world: e1 = x, e2 = z, e3 = -y), against Pinocchio's Jacobian at q = 0.",
        robots=_one, home=True)
def _eq58s(ctx):
    val = np.broadcast_to(lit.eq58_s1(), (ctx.q.shape[0], 6))
    return val, ctx.pin["J"][:, :, 0], 0.0


@_check("58", P_ + " (G_1 = (-m g c(0) x e2; -m g e2))", "Table 1 values, c(0) = l e1, against the engine's "
        "gravity co-screw at q = 0 (Pinocchio has no wrench counterpart).", robots=_one, home=True)
def _eq58g(ctx):
    from .dynamics import gravity_coscrews
    val = np.broadcast_to(lit.eq58_G1(lit.PAPER_1DOF["l"] * lit.E1), (ctx.q.shape[0], 6))
    return val, gravity_coscrews(ctx.chain, ctx.q)[:, 0], ctx.mass_scale


def _eq58_fn(inverse):
    def fn(ctx):
        mid, right = lit.eq58_momentum_rate(ctx.chain, ctx.q, ctx.p, ctx.tau, inverse=inverse)
        ref = ctx.pdot(ctx.tau)[:, 0]
        return np.stack([mid, right], -1), np.stack([ref, ref], -1), ctx.mass_scale
    return fn


for _inv, _form, _note in [
        ("inv", P_ + " (N_1^-1 P_1)", "Both equalities: the middle and the right side against Pinocchio's pdot."),
        ("pinv", P_ + " (reading: pseudo-inverse N_1^+)", "Both equalities against Pinocchio's pdot."),
        ("twist", "corrected", "N_1^-1 P_1 replaced by V_1 = s_1 thetadot_1 (then [s_1, V_1] = 0 and the "
         "second equality holds); both sides against Pinocchio's pdot.")]:
    CHECKS.append(Check("58", _form, _note, _eq58_fn(_inv), _one))


@_check("59", P_, "At the home position, as the text says: tau_1 + G_1^T (e3; 0) with c(0) = l e1, against "
        "Pinocchio's pdot at q = 0.", robots=_one, home=True)
def _eq59(ctx):
    return lit.eq59_momentum_rate(ctx.tau), ctx.pdot(ctx.tau)[:, 0], ctx.mass_scale


@_check("60", P_, "At the home position: tau_1 - m g e1 . c(0), against Pinocchio's pdot at q = 0.",
        robots=_one, home=True)
def _eq60(ctx):
    return lit.eq60_momentum_rate(ctx.tau), ctx.pdot(ctx.tau)[:, 0], ctx.mass_scale


@_check("61", P_, "Both sides, tau_1 - m g e1 . l(cos th e1 + sin th e2) and tau_1 - m g l cos th, against "
        "Pinocchio's pdot.", robots=_one)
def _eq61(ctx):
    a, b = lit.eq61_momentum_rate(ctx.q, ctx.tau)
    ref = ctx.pdot(ctx.tau)[:, 0]
    return np.stack([a, b], -1), np.stack([ref, ref], -1), ctx.mass_scale


@_check("62", P_, "Pinocchio's pdot under the law of eq. 49 (corrected) against both sides, K sign(S) + K_S S - "
        "dH/dp_1 and ... - p/(m l^2) (Table 1).", robots=_one)
def _eq62(ctx):
    a, b = lit.eq62_rhs(ctx.chain, ctx.q, ctx.p, _surface(ctx), K, KS)
    ref = ctx.pdot(_law49(ctx))[:, 0]
    return np.stack([ref, ref], -1), np.stack([a, b], -1), ctx.mass_scale


@_check("63", P_, "S_1 = theta_1 + p~_1 against the sliding surface defined under eq. 49, p~_1 + theta~_1 "
        "(theta_1 printed for theta~_1).", robots=_one)
def _eq63a(ctx):
    return lit.eq63_surface(ctx.q, ctx.p, ctx.theta_d, ctx.p_d), _surface(ctx)[:, 0], 1.0


@_check("63", "corrected", "S_1 = theta~_1 + p~_1: the definition under eq. 49 itself (error 0 by construction; "
        "listed so that the correction is explicit).", robots=_one)
def _eq63b(ctx):
    return (ctx.theta_d - ctx.q + ctx.p_d - ctx.p)[:, 0], _surface(ctx)[:, 0], 1.0


def _eq64_fn(printed):
    def fn(ctx):
        val = lit.eq64_rhs(ctx.q, ctx.v, ctx.p, ctx.theta_d, ctx.p_d, ctx.pdot_d, KP, KV, printed=printed)
        return ctx.pdot(_law55(ctx))[:, 0], val, ctx.mass_scale
    return fn


CHECKS.append(Check("64", P_, "Pinocchio's pdot under the law of eq. 55 (corrected) against K_p thetadot_1 + "
                    "K_v p~_1 + pdot_d1 (thetadot printed for theta~).", _eq64_fn(True), _one))
CHECKS.append(Check("64", "corrected", "K_p theta~_1 + K_v p~_1 + pdot_d1.", _eq64_fn(False), _one))


def _eq65_fn(inverse, k):
    def fn(ctx):
        val = lit.eq65_66_momentum_rate(ctx.chain, ctx.q, ctx.p, ctx.tau, inverse=inverse)[:, k]
        return val, ctx.pdot(ctx.tau)[:, k], ctx.mass_scale
    return fn


for _k, _eq in ((0, "65"), (1, "66")):
    for _inv, _form, _note in [
            ("inv", P_ + " (N_i^-1 P_i)", "Term by term as printed, against Pinocchio's pdot."),
            ("pinv", P_ + " (reading: pseudo-inverse N_i^+)", "Against Pinocchio's pdot."),
            ("twist", "corrected", "N_i^-1 P_i replaced by V_i (link twists); against Pinocchio's pdot.")]:
        CHECKS.append(Check(_eq, _form, _note, _eq65_fn(_inv, _k), _two))


def _eq67_fn(k):
    def fn(ctx):
        S = _surface(ctx)
        rhs = K * np.sign(S[:, k]) + KS * S[:, k] - lit.eq46_velocity(ctx.chain, ctx.q, ctx.p)[:, k]
        return ctx.pdot(_law49(ctx))[:, k], rhs, ctx.mass_scale
    return fn


CHECKS.append(Check("67", P_, "Pinocchio's pdot_1 under the law of eq. 49 (corrected) against K_1 sign(S_1) + "
                    "K_S1 S_1 - dH/dp_1.", _eq67_fn(0), _two))
CHECKS.append(Check("68", P_, "Same for pdot_2.", _eq67_fn(1), _two))


@_check("69", P_ + " (S_1 = theta_1 + p~_1)", "Against the sliding surface defined under eq. 49 (theta_1 printed "
        "for theta~_1).", robots=_two)
def _eq69a(ctx):
    return lit.eq69_surfaces(ctx.q, ctx.p, ctx.theta_d, ctx.p_d)[:, 0], _surface(ctx)[:, 0], 1.0


@_check("69", P_ + " (S_2 = theta~_2 + p~_2)", "Agrees with the definition under eq. 49.", robots=_two)
def _eq69b(ctx):
    return lit.eq69_surfaces(ctx.q, ctx.p, ctx.theta_d, ctx.p_d)[:, 1], _surface(ctx)[:, 1], 1.0


@_check("69", "corrected", "S_1 = theta~_1 + p~_1 (the definition itself; error 0 by construction).", robots=_two)
def _eq69c(ctx):
    return (ctx.theta_d - ctx.q + ctx.p_d - ctx.p)[:, 0], _surface(ctx)[:, 0], 1.0


def _eq70_fn(k, printed):
    def fn(ctx):
        val = lit.eq70_71_rhs(ctx.q, ctx.v, ctx.p, ctx.theta_d, ctx.p_d, ctx.pdot_d, KP, KV, printed=printed)[:, k]
        return ctx.pdot(_law55(ctx))[:, k], val, ctx.mass_scale
    return fn


CHECKS.append(Check("70", P_, "Pinocchio's pdot_1 under the law of eq. 55 (corrected) against K_p1 theta~_1 + "
                    "K_v1 p~_1 + pdot_d1.", _eq70_fn(0, True), _two))
CHECKS.append(Check("71", P_, "Pinocchio's pdot_2 under the law of eq. 55 (corrected) against K_p2 thetadot_2 + "
                    "K_v2 p~_2 + pdot_d2 (thetadot printed for theta~).", _eq70_fn(1, True), _two))
CHECKS.append(Check("71", "corrected", "K_p2 theta~_2 + K_v2 p~_2 + pdot_d2.", _eq70_fn(1, False), _two))


#: Numbered equations in 20-71 without a verdict row, and why.
# ---- eqs. 21-22 (the rotor identity behind eq. 23), 28 (linearity of co-screws), 38 (Euler-Lagrange)

@_check("21", P_, "d/dt(R) R~ + R d/dt(R~) with the paper's dR/dt = -thetadot/2 L R, dR~/dt = thetadot/2 L R~ "
        "(L the generator of each revolute joint's axis, theta, thetadot of the state), against 0; "
        "scale max|thetadot|.", robots=_has_revolute)
def _eq21(ctx):
    axes, _ = lit.joint_frames(ctx.chain)
    r = _revolute(ctx.chain)
    val = lit.eq21_sum(axes[r], ctx.q[:, r], ctx.v[:, r])
    return val, np.zeros_like(val), float(np.max(np.abs(ctx.v[:, r])))


@_check("21", P_ + " (reading: the rotor derivatives stated before eq. 18)",
        "dR/dt = -thetadot/2 L R against the derivative of the rotor's closed form cos(theta/2) - "
        "sin(theta/2) L (Definition 3) times thetadot.", robots=_has_revolute)
def _eq21b(ctx):
    from . import ga
    axes, _ = lit.joint_frames(ctx.chain)
    r = _revolute(ctx.chain)
    th, td = ctx.q[:, r], ctx.v[:, r]
    L = lit._L(axes[r])[None]
    dR, _ = lit.rotor_rates(axes[r], th, td)
    ref = td[..., None] * (ga.scalar(-0.5 * np.sin(th / 2)) - 0.5 * np.cos(th / 2)[..., None] * L)
    return dR, ref, 0.0


@_check("22", P_, "L thetadot - L thetadot = 0: the claimed sum (0 = 0, trivially).", robots=_has_revolute)
def _eq22(ctx):
    axes, _ = lit.joint_frames(ctx.chain)
    r = _revolute(ctx.chain)
    t1, t2 = lit.eq22_terms(axes[r], ctx.v[:, r])
    return t1 + t2, np.zeros_like(t1), float(np.max(np.abs(ctx.v[:, r])))


@_check("22", P_ + " (reading: the printed terms are those of eq. 21 at the identity)",
        "The two terms of eq. 21 at R = 1 are -thetadot/2 L and +thetadot/2 L: the print's L thetadot and "
        "-L thetadot have the wrong factor (1 for -1/2) and sign; against eq. 21 evaluated at theta = 0.",
        robots=_has_revolute)
def _eq22b(ctx):
    axes, _ = lit.joint_frames(ctx.chain)
    r = _revolute(ctx.chain)
    t1, t2 = lit.eq22_terms(axes[r], ctx.v[:, r])
    d1, d2 = lit.rotor_rates(axes[r], np.zeros_like(ctx.q[:, r]), ctx.v[:, r])
    return np.concatenate([t1, t2], -1), np.concatenate([d1, d2], -1), 0.0


@_check("22", "corrected", "-thetadot/2 L + thetadot/2 L = 0: the terms of eq. 21 at the identity, each against "
        "eq. 21's term evaluated at theta = 0.", robots=_has_revolute)
def _eq22c(ctx):
    axes, _ = lit.joint_frames(ctx.chain)
    r = _revolute(ctx.chain)
    t1, t2 = lit.eq22_terms(axes[r], ctx.v[:, r], printed=False)
    d1, d2 = lit.rotor_rates(axes[r], np.zeros_like(ctx.q[:, r]), ctx.v[:, r])
    return np.concatenate([t1, t2], -1), np.concatenate([d1, d2], -1), 0.0


@_check("28", P_, "F(a s1 + b s2) = a F(s1) + b F(s2) for the evaluation map F(s) = P^T s (eq. 30), with P the "
        "momentum co-screw of the last link (eq. 33), s1, s2 the current screws of the first and last joint, "
        "a, b the state's accelerations of those joints; both sides computed, compared with each other.")
def _eq28(ctx):
    c = ctx.chain
    S = lit.eq26_current_screws(c, ctx.q)
    V = lit.eq27_twists(c, ctx.q, ctx.v)
    P = lit.eq33_momenta(c, ctx.q, ctx.v, V=V)[:, -1]
    lhs, rhs = lit.eq28_evaluation(P, S[:, 0], S[:, -1], ctx.a[:, 0], ctx.a[:, -1])
    return lhs, rhs, ctx.mass_scale


@_check("38", P_ + " (reading: L of eq. A1 with eqs. 35-37 as printed)",
        "tau = d/dt(dL/dthetadot) - dL/dtheta, d/dt(dL/dthetadot) from eq. 39, dL/dtheta of the printed "
        "Lagrangian by 4th-order central differences (h = 1e-3); against Pinocchio's RNEA. The Euler-Lagrange "
        "equation is right; the printed E_p flips the sign of the gravity torque.")
def _eq38a(ctx):
    return lit.eq38_torques(ctx.chain, ctx.q, ctx.v, ctx.a), ctx.pin["rnea"], ctx.mass_scale


@_check("38", "corrected", "The same with g~ = (+g e2; 0) in L (the corrected eq. 36-37); against Pinocchio's RNEA "
        "(finite-difference error ~1e-11 relative).")
def _eq38b(ctx):
    return lit.eq38_torques(ctx.chain, ctx.q, ctx.v, ctx.a, sign=1.0), ctx.pin["rnea"], ctx.mass_scale


NOT_EVALUATED = {
    "29-31": "definitions (the momentum co-screw (j; p), the evaluation map P(V) = P^T V, N as a map "
             "se(3) -> se*(3)); used by eqs. 28, 33-35.",
    "50": "the definition of the Lyapunov function V = 1/2 S x- S (= 1/2 S^2 for scalars).",
}


# --------------------------------------------------------------------------- evaluation

def find_check(eq: str, form: str) -> Check:
    for c in CHECKS:
        if c.eq == eq and c.form == form:
            return c
    raise LookupError(f"no check for eq. {eq} form {form!r}")


def _tolist(x):
    return np.asarray(x, dtype=float).tolist()


def split_form(form: str) -> dict:
    """``{"form", "reading", "variant"}`` of a check's form string.

    ``form`` is exactly ``"as printed"`` or ``"corrected"``; ``reading`` names which
    reading of an ambiguous print was evaluated (``None`` for the plain print);
    ``variant`` is the full string, unique per equation (the key of :func:`find_check`).
    """
    base = "corrected" if form.startswith("corrected") else "as printed"
    rest = form[len(base):].strip()
    reading = None
    if rest.startswith("(") and rest.endswith(")"):
        reading = rest[1:-1]
        reading = reading[len("reading: "):] if reading.startswith("reading: ") else reading
    elif rest:
        reading = rest
    return {"form": base, "reading": reading, "variant": form}


def evaluate(check: Check, ctx: Context) -> dict:
    """One verdict row ``{"eq", "form", "reading", "variant", "robot", "max_rel_error", "verdict", "note",
    "counterexample"}`` (see :func:`split_form`)."""
    row = {"eq": check.eq, **split_form(check.form), "robot": ctx.chain.name, "max_rel_error": None,
           "verdict": None, "note": check.note, "counterexample": None}
    c = ctx.home() if check.home else ctx
    try:
        with np.errstate(all="ignore"):
            val, ref, floor = check.fn(c)
    except lit.Undefined as exc:
        row["verdict"] = "undefined"
        row["note"] = f"{exc}. {check.note}"
        return row
    val = np.broadcast_to(np.asarray(val, dtype=float), np.shape(ref))
    errors, denom = relative_errors(val, ref, floor)
    worst = int(np.argmax(errors))
    mx = float(errors[worst])
    row["max_rel_error"] = mx if np.isfinite(mx) else float("inf")
    row["verdict"] = "holds" if mx <= TOLERANCE else "fails"
    if row["verdict"] == "fails":
        row["counterexample"] = {
            "state_index": worst,
            "q": _tolist(c.q[worst]), "v": _tolist(c.v[worst]), "a": _tolist(c.a[worst]),
            "tau": _tolist(c.tau[worst]), "p": _tolist(c.p[worst]),
            "theta_d": _tolist(c.theta_d[worst]), "p_d": _tolist(c.p_d[worst]), "pdot_d": _tolist(c.pdot_d[worst]),
            "value": _tolist(val[worst]), "reference": _tolist(np.asarray(ref)[worst]),
            "denominator": float(denom), "rel_error": mx,
        }
    return row


def recheck(row: dict, seed: int = 0) -> tuple[float, dict]:
    """Re-run a ``fails`` row's counterexample: ``(relative error, {"value", "reference"})`` at that one state.

    The robot is reloaded by name, Pinocchio recomputed at the stored state,
    and the error divided by the stored denominator (the batch's reference scale).
    """
    ce = row["counterexample"]
    check = find_check(row["eq"], row.get("variant", row["form"]))
    chain = load_paper_robot(row["robot"], seed)
    arr = {k: np.asarray(ce[k], dtype=float)[None] for k in ("q", "v", "a", "tau", "theta_d", "p_d", "pdot_d")}
    ctx = Context(chain, **arr)
    with np.errstate(all="ignore"):
        val, ref, _ = check.fn(ctx)
    val = np.broadcast_to(np.asarray(val, dtype=float), np.shape(ref))
    err = float(np.max(np.abs(val - ref)) / ce["denominator"])
    return err, {"value": val[0], "reference": np.asarray(ref)[0], "p": ctx.p[0]}


def run_equations(*, seed: int = 0, samples: int = 200, robots=None) -> dict:
    """Every check on every robot it applies to: ``{"equations", "robots", "not_evaluated", "seconds"}``."""
    t0 = time.perf_counter()
    names = robot_list() if robots is None else list(robots)
    rows, info = [], []
    for name in names:
        chain = load_paper_robot(name, seed)
        ctx = Context.draw(chain, samples, seed)
        info.append({"name": name, "dof": chain.dof, "serial": chain.is_serial,
                     "source": "random_tree_urdf(index, seed)" if name.startswith("random_tree_") else
                     str(chain.source), "urdf_sha256": chain.urdf_sha256,
                     "joint_types": sorted(set(chain.joint_types)),
                     "point_masses": bool(np.any(np.linalg.matrix_rank(chain.home_inertias) < 6))})
        for check in CHECKS:
            if check.robots(chain):
                rows.append(evaluate(check, ctx))
    return {"equations": rows, "robots": info, "not_evaluated": dict(NOT_EVALUATED),
            "tolerance": TOLERANCE, "samples": samples, "seed": seed, "gains": dict(GAINS),
            "seconds": time.perf_counter() - t0}
