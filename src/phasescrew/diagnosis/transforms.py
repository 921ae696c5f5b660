"""Output transforms for the engines' model defaults: a joint damping, and the free base's velocity representation.

Like those of :mod:`.predict`, each wraps a predictor
(``transform.wrap(predictor, fit) -> predictor``) and predicts what an
implementation returns if the hypothesis holds; parameters left ``None`` are
estimated from the implementation's values (``fit``).

* :class:`Damping`: a viscous joint damping ``D = diag(d)`` (a URDF
  ``<dynamics damping>``, or an engine's default) applied as the passive
  force ``-D v``. In the forward dynamics ``FD' = M^-1 (tau - h - D v) =
  FD - M^-1 D v``; with ``in_inverse`` the inverse dynamics and the bias
  force include it too (``tau' = tau + D v``, ``h' = h + D v``).
  Estimate (least squares per joint, linear in ``d``): from ``tau`` (or
  ``h``) ``d_i = sum (tau'_i - tau_i) v_i / sum v_i^2``; from ``FD``,
  ``M (FD' - FD) = -D v``: ``d_i = -sum (M (FD' - FD))_i v_i / sum v_i^2``.
* :class:`BaseVelocity`: the free base's 6 velocity coordinates (angular
  first, as phasescrew's) read and written in another representation
  ``nu`` than phasescrew's body twist ``v_b = (w_b; v_b)`` (the root frame's
  angular velocity and its origin's velocity, both in the root frame), with
  ``v_b = T(q) nu``:

  - ``"mixed"``: ``nu = (w_world; dp/dt)`` (both in world coordinates,
    the linear one of the root frame's origin): ``T = diag(R^T, R^T)``,
    ``T' nu = (0; -w_b x v_b)``;
  - ``"inertial"``: ``nu = (w_world; v_s)``, the spatial (world) twist,
    ``v_s = dp/dt - w_world x p``: ``T = [[R^T, 0], [-R^T [p]x, R^T]]``,
    ``T' nu = 0`` (the body twist is the spatial twist moved by the body's
    pose, whose rate ``ad_{v_b} v_b`` vanishes).

  With ``T_f = blockdiag(T, 1)`` (the joints' coordinates kept) and power
  invariant (``tau_p = T_f^-T tau``), an implementation in that
  representation returns ``M' = T_f^T M T_f``, ``g' = T_f^T g``,
  ``C' = T_f^T (C T_f + M T_f')``, ``tau'(nu, nu') = T_f^T tau(T_f nu, T_f nu' + T_f' nu)``,
  ``h' = T_f^T (h + M T_f' nu)``, ``FD' = T_f^-1 (FD(T_f nu, T_f^-T tau') - T_f' nu)``,
  ``E_k' = E_k(T_f nu)``, ``p' = T_f^T p(T_f nu)``, ``J' = J T_f``; the
  momentum side (``dH/dq``, ``dH/dp``, ``H``, ``dp/dt``) is not predicted. The frames and the centroidal
  momentum: every Jacobian (a frame's, the centre of mass's, ``A_G``) ``J' = J T_f``, ``Jdot' nu = Jdot v + J
  T_f' nu``; the twists, accelerations, ``h_G`` and its rate are the reference's at ``(T_f nu, T_f nu' + T_f' nu)``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Damping", "BaseVelocity", "REPRESENTATIONS", "base_rotation", "velocity_map"]

#: The free-base velocity representations :class:`BaseVelocity` knows (besides phasescrew's ``"body"``).
REPRESENTATIONS = ("mixed", "inertial")


class Damping:
    """A viscous joint damping ``D = diag(d)`` as a passive force ``-D v`` (module docstring)."""

    key = ("damping",)

    def __init__(self, d=None, mask=None, in_inverse: bool = False) -> None:
        self.d = None if d is None else np.asarray(d, dtype=float)
        self.mask = None if mask is None else np.asarray(mask, dtype=float)
        self.in_inverse = bool(in_inverse)

    @classmethod
    def estimate(cls, predict, fit, mask=None, in_inverse: bool = False) -> np.ndarray | None:
        """Per coordinate, the least-squares damping (``None`` when no quantity it changes was given)."""
        ours, inputs = fit["ours"], fit["inputs"]
        v = inputs["v"]
        vv = np.sum(v * v, axis=0)
        safe = np.where(vv > 0, vv, 1.0)
        d = None
        given = [n for n in (("inverse_dynamics", "bias_force") if in_inverse else ()) if n in ours]
        if given:
            n = given[0]
            base = predict(inputs, (n,))[n]
            if base is not None:
                d = np.sum((ours[n] - base) * v, axis=0) / safe
        elif "forward_dynamics" in ours:
            base = predict(inputs, ("forward_dynamics", "mass_matrix"))
            if base.get("forward_dynamics") is not None:
                r = (base["mass_matrix"] @ (ours["forward_dynamics"] - base["forward_dynamics"])[..., None])[..., 0]
                d = -np.sum(r * v, axis=0) / safe
        if d is None:
            return None
        d = np.where(vv > 0, d, 0.0)
        return d if mask is None else d * mask

    def wrap(self, predict, fit=None):
        d = self.d if self.d is not None else self.estimate(predict, fit, self.mask, self.in_inverse)
        if d is None:
            return lambda inputs, names: {n: None for n in names}
        in_inverse = self.in_inverse

        def damped(inputs, names):
            need = set(names) | ({"mass_matrix"} if "forward_dynamics" in names else set())
            base = predict(inputs, tuple(sorted(need)))
            out: dict[str, np.ndarray | None] = {}
            for n in names:
                x = base.get(n)
                if x is None:
                    out[n] = None
                    continue
                Dv = d * inputs["v"]
                if n == "forward_dynamics":
                    x = x - np.linalg.solve(base["mass_matrix"], Dv[..., None])[..., 0]
                elif n in ("inverse_dynamics", "bias_force") and in_inverse:
                    x = x + Dv
                out[n] = x
            return out
        return damped


def _skew(w) -> np.ndarray:
    """``(..., 3, 3)``: ``[w]x`` with ``[w]x u = w x u``."""
    z = np.zeros(w.shape[:-1])
    x, y, c = w[..., 0], w[..., 1], w[..., 2]
    return np.stack([np.stack([z, -c, y], -1), np.stack([c, z, -x], -1), np.stack([-y, x, z], -1)], -2)


def base_rotation(q) -> tuple[np.ndarray, np.ndarray]:
    """``(R, p)``: ``(..., 3, 3)`` and ``(..., 3)`` of the free base's pose ``q[..., :7] = (x, y, z, qx, qy, qz, qw)``."""
    q = np.asarray(q, dtype=float)
    u = q[..., 3:7] / np.linalg.norm(q[..., 3:7], axis=-1, keepdims=True)
    x, y, z, w = u[..., 0], u[..., 1], u[..., 2], u[..., 3]
    R = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                  np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                  np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)
    return R, q[..., 0:3]


def velocity_map(representation: str, q, nu) -> tuple[np.ndarray, np.ndarray]:
    """``(T, T')``, each ``(..., 6, 6)``: ``v_b = T nu`` and its rate along the motion (module docstring).

    ``nu``: ``(..., 6)``, the base's velocity in ``representation`` (angular first).
    """
    R, p = base_rotation(q)
    Rt = np.swapaxes(R, -1, -2)
    zero = np.zeros_like(Rt)
    if representation == "mixed":
        T = np.concatenate([np.concatenate([Rt, zero], -1), np.concatenate([zero, Rt], -1)], -2)
    elif representation == "inertial":
        T = np.concatenate([np.concatenate([Rt, zero], -1), np.concatenate([-Rt @ _skew(p), Rt], -1)], -2)
    else:
        raise ValueError(f"unknown velocity representation {representation!r}: one of {REPRESENTATIONS}")
    vb = (T @ nu[..., None])[..., 0]
    W = _skew(vb[..., :3])
    dRt = -W @ Rt                                   # d/dt R^T = -[w_b]x R^T
    if representation == "mixed":
        dT = np.concatenate([np.concatenate([dRt, zero], -1), np.concatenate([zero, dRt], -1)], -2)
    else:
        pdot = (R @ vb[..., 3:, None])[..., 0]
        low = W @ Rt @ _skew(p) - Rt @ _skew(pdot)  # d/dt (-R^T [p]x)
        dT = np.concatenate([np.concatenate([dRt, zero], -1), np.concatenate([low, dRt], -1)], -2)
    return T, dT


def _full(T6, nv: int) -> np.ndarray:
    out = np.zeros(T6.shape[:-2] + (nv, nv))
    out[..., :6, :6] = T6
    out[..., range(6, nv), range(6, nv)] = 1.0
    return out


def _mv(A, x):
    return (A @ x[..., None])[..., 0]


class BaseVelocity:
    """The free base's velocity coordinates in ``representation`` instead of the body twist (module docstring).

    The free joint is the chain's first (``root_joint``, velocity coordinates 0..5).
    """

    key = ("base_velocity",)
    PREDICTED = ("mass_matrix", "gravity_torque", "coriolis_matrix", "inverse_dynamics", "bias_force",
                 "forward_dynamics", "kinetic_energy", "potential_energy", "momentum", "space_jacobian", "total_momentum",
                 "frame_poses", "center_of_mass", "com_jacobian", "centroidal_momentum_matrix", "centroidal_momentum",
                 "centroidal_momentum_rate") + tuple(f"{stem}_{ref}" for stem in (
                     "frame_velocity", "frame_jacobian", "frame_jacobian_dot_v", "frame_acceleration",
                     "frame_classical_acceleration") for ref in ("local", "world", "local_world_aligned"))
    #: The matrices whose columns run over the velocity coordinates (``J' = J T``).
    COLUMNS = ("space_jacobian", "com_jacobian", "centroidal_momentum_matrix", "frame_jacobian_local",
               "frame_jacobian_world", "frame_jacobian_local_world_aligned")

    def __init__(self, representation: str) -> None:
        if representation not in REPRESENTATIONS:
            raise ValueError(f"unknown velocity representation {representation!r}: one of {REPRESENTATIONS}")
        self.representation = representation

    def wrap(self, predict, fit=None):
        rep = self.representation

        def represented(inputs, names):
            q, nu = inputs["q"], inputs["v"]
            nv = nu.shape[-1]
            T6, dT6 = velocity_map(rep, q, nu[..., :6])
            T, dT = _full(T6, nv), _full(dT6, nv)
            dT[..., range(6, nv), range(6, nv)] = 0.0
            Tt = np.swapaxes(T, -1, -2)
            v = _mv(T, nu)
            dTv = _mv(dT, nu)
            x = {**inputs, "v": v, "a": _mv(T, inputs["a"]) + dTv,
                 "tau": np.linalg.solve(Tt, inputs["tau"][..., None])[..., 0]}
            want = [n for n in names if n in self.PREDICTED]
            need = set(want) | ({"mass_matrix"} if {"coriolis_matrix", "bias_force"} & set(want) else set())
            need |= {n.replace("_dot_v", "") for n in want if n.startswith("frame_jacobian_dot_v")}
            base = predict(x, tuple(sorted(need))) if need else {}
            out: dict = {n: None for n in names}
            for n in want:
                y = base.get(n)
                if y is None:
                    continue
                if n == "mass_matrix":
                    y = Tt @ y @ T
                elif n == "coriolis_matrix":
                    y = Tt @ (y @ T + base["mass_matrix"] @ dT)
                elif n in ("gravity_torque", "inverse_dynamics", "momentum"):
                    y = _mv(Tt, y)
                elif n == "bias_force":
                    y = _mv(Tt, y + _mv(base["mass_matrix"], dTv))
                elif n == "forward_dynamics":
                    y = np.linalg.solve(T, (y - dTv)[..., None])[..., 0]
                elif n in self.COLUMNS:
                    y = y @ (T[:, None] if y.ndim == 4 else T)       # a frame Jacobian has the frame axis first
                elif n.startswith("frame_jacobian_dot_v"):      # d/dt (J T) nu = Jdot v + J (T' nu)
                    J = base.get(n.replace("_dot_v", ""))
                    y = None if J is None else y + np.einsum("bfij,bj->bfi", J, dTv)
                out[n] = y
            return out
        return represented
