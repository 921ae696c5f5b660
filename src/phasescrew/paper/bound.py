"""The numerical bound of the paper's verdict: the engine's error as a function of the number of joints.

Seeded random *serial* chains of ``n = 1, 2, 4, ..., 128`` revolute joints
(:func:`random_serial_urdf`: random axes, joint origins and rpy, masses,
centres of mass and positive-definite rotational inertias that satisfy the
triangle inequality), several chains per ``n`` and a batch of random states
each (:func:`~phasescrew.reference.metrics.draw_states`). For each quantity -- the mass
matrix ``M`` (eqs. 34-35), gravity ``g`` (eqs. 40-41), inverse dynamics ``tau``
(eq. 41) and the momentum rate ``p_dot`` (eq. 48, which solves ``M v = p``) --
the worst relative error against Pinocchio
(:func:`~phasescrew.reference.metrics.relative_errors` with
:func:`~phasescrew.reference.metrics.natural_floor`) over all chains and states of each
``n``. A least-squares line through ``log(err/eps) = log c + k log n`` over the
``n`` with a nonzero worst error gives the trend; ``c_bound`` is the smallest
constant with the fitted ``k`` that puts every point on or under the line, so
the stated ``error <= c_bound n^k eps`` holds on every measured point.

``p_dot`` inherits ``cond(M) eps`` from the solve, and ``cond(M)`` of these
chains grows quickly with ``n``; the rows carry the largest ``cond(M)`` seen
and two more fits are reported for ``p_dot``: of ``err / (cond(M) eps)`` and over
``n >= 8`` alone (one power law does not describe both ends).
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

from .. import engine as dyn
from .._io import atomic_savefig
from ..errors import InvalidInputError
from ..model.load import load_urdf
from ..model.random_urdf import NumpyDraw, random_urdf
from ..reference.metrics import draw_states, natural_floor, relative_errors
from ..reference.pinocchio import PinocchioReference
from ..contract.quantities import select

__all__ = ["N_VALUES", "QUANTITIES", "random_serial_urdf", "fit_power_law", "measure", "run_bound"]

N_VALUES = (1, 2, 4, 8, 16, 32, 64, 128)
QUANTITIES = select("mass_matrix", "gravity_torque", "inverse_dynamics", "momentum_rate")
EPS = float(np.finfo(float).eps)



def random_serial_urdf(n: int, rng: np.random.Generator, name: str = "random_serial") -> str:
    """URDF text of a serial chain of ``n`` revolute joints drawn from ``rng``.

    The robots of :func:`~phasescrew.model.random_urdf.random_urdf` (its
    distributions: random unit axes, origins and inertial frames, masses in
    ``[0.2, 3]`` kg, positive-definite, physically realisable inertias).
    """
    return random_urdf(NumpyDraw(rng), n, serial=True, joint_types=("revolute",), name=name)


def fit_power_law(n, err, eps: float = EPS) -> dict:
    """Least squares ``log(err/eps) = log c + k log n`` over the points with ``err > 0``.

    Returns ``c``, ``k`` (the fit), ``c_bound`` (smallest constant with that ``k``
    bounding every used point), ``points`` (the ``n`` used) and ``excluded``
    (``n`` with a zero error, where the log is undefined).
    """
    n = np.asarray(n, dtype=float)
    err = np.asarray(err, dtype=float)
    use = err > 0
    if np.count_nonzero(use) < 2:
        raise InvalidInputError("need at least two points with a nonzero error to fit c n^k eps")
    x, y = np.log(n[use]), np.log(err[use] / eps)
    A = np.stack([np.ones_like(x), x], axis=1)
    (logc, k), *_ = np.linalg.lstsq(A, y, rcond=None)
    c_bound = float(np.exp(np.max(y - k * x)))
    return {"c": float(np.exp(logc)), "k": float(k), "c_bound": c_bound,
            "points": [int(v) for v in n[use]], "excluded": [int(v) for v in n[~use]]}


def _errors(chain, ref, st) -> dict:
    q, v, a, tau = st["q"], st["v"], st["a"], st["tau"]
    M_ref = ref.mass_matrix(q)
    scale = float(np.max(np.abs(M_ref)))
    p = (M_ref @ v[..., None])[..., 0]            # the same momentum goes to both sides
    pairs = {
        "mass_matrix": (dyn.mass_matrix(chain, q), M_ref),
        "gravity_torque": (dyn.gravity_torque(chain, q), ref.gravity_torque(q)),
        "inverse_dynamics": (dyn.inverse_dynamics(chain, q, v, a), ref.inverse_dynamics(q, v, a)),
        "momentum_rate": (dyn.momentum_rate(chain, q, p, tau), ref.momentum_rate(q, p, tau)),
    }
    out = {}
    for name, (ours, want) in pairs.items():
        err, _ = relative_errors(ours, want, natural_floor(name, scale))
        out[name] = float(np.max(err))
    out["cond_M"] = float(np.max(np.linalg.cond(M_ref)))
    return out


def measure(n_values=N_VALUES, *, chains: int = 4, states: int = 24, seed: int = 0) -> list[dict]:
    """Worst errors per ``(n, quantity)``: rows ``{"n", "quantity", "max_rel_error", "cond_M_max", ...}``.

    Chain ``c`` of size ``n`` comes from ``default_rng([seed, n, c])``, its states
    from ``draw_states(n, states, seed=seed + 1000 n + c)``.
    """
    rows = []
    for n in n_values:
        worst = {q: 0.0 for q in QUANTITIES}
        cond = 0.0
        t0 = time.perf_counter()
        for c in range(chains):
            text = random_serial_urdf(n, np.random.default_rng([seed, n, c]), name=f"random_serial_{n}_{c}")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                chain = load_urdf(text)
            ref = PinocchioReference(chain)
            e = _errors(chain, ref, draw_states(n, states, seed=seed + 1000 * n + c))
            for q in QUANTITIES:
                worst[q] = max(worst[q], e[q])
            cond = max(cond, e["cond_M"])
        secs = time.perf_counter() - t0
        for q in QUANTITIES:
            rows.append({"n": int(n), "quantity": q, "max_rel_error": worst[q], "cond_M_max": cond,
                         "chains": chains, "states_per_chain": states, "seconds": round(secs, 3)})
    return rows


def _figure(path, rows, fit) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 6))
    markers = {"mass_matrix": "o", "gravity_torque": "s", "inverse_dynamics": "^", "momentum_rate": "D"}
    label = {"mass_matrix": "M", "gravity_torque": "g", "inverse_dynamics": "τ (RNEA)",
             "momentum_rate": "ṗ (solves M v = p)"}
    ns = sorted({r["n"] for r in rows})
    xs = np.geomspace(min(ns), max(ns), 50)
    for i, q in enumerate(QUANTITIES):
        pts = [(r["n"], r["max_rel_error"]) for r in rows if r["quantity"] == q]
        n, e = np.array(pts).T
        color = f"C{i}"
        shown = e > 0
        ax.loglog(n[shown], e[shown], markers[q], color=color, ms=7, label=f"{label[q]}: worst error")
        if q in fit:
            f = fit[q]
            ax.loglog(xs, f["c"] * xs ** f["k"] * EPS, "-", color=color, lw=1,
                      label=f"  fit {f['c']:.2g}·n^{f['k']:.2f}·ε")
            ax.loglog(xs, f["c_bound"] * xs ** f["k"] * EPS, "--", color=color, lw=0.8,
                      label=f"  bound {f['c_bound']:.2g}·n^{f['k']:.2f}·ε")
            if "large_n" in f:
                h = f["large_n"]
                xl = np.geomspace(8, max(ns), 20)
                ax.loglog(xl, h["c_bound"] * xl ** h["k"] * EPS, "-.", color=color, lw=0.9,
                          label=f"  bound n≥8: {h['c_bound']:.2g}·n^{h['k']:.2f}·ε")
    cond = [max(r["cond_M_max"] for r in rows if r["n"] == n) for n in ns]
    ax.loglog(ns, np.array(cond) * EPS, "x:", color="gray", label="cond(M)·ε (largest)")
    ax.axhline(EPS, color="k", lw=0.6, ls=":")
    ax.set_xlabel("number of joints n (random serial chains)")
    ax.set_ylabel("worst relative error vs Pinocchio")
    ax.set_title("Numerical error of the engine against Pinocchio, by chain length")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7.5, ncol=2, loc="upper left")
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)


def run_bound(out_dir, *, seed: int = 0, quick: bool = False) -> dict:
    """Measure, fit and plot (``bound.png``); returns ``{"bounds", "fit", "figures", "setup"}``.

    ``bounds``: rows ``{"n", "quantity", "max_rel_error", "cond_M_max", ...}``; ``fit``:
    ``{quantity: {"c", "k", "c_bound", "statement", "points", "excluded"}}`` where
    ``statement`` is ``"error <= c_bound·n^k·eps"`` (holds on every point); for
    ``momentum_rate`` also ``"per_cond"``, the same fit of ``error / cond(M)``, and
    ``"large_n"``, the fit over ``n >= 8`` only.
    ``quick``: n up to 16, 2 chains of 6 states.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    n_values = (1, 2, 4, 8, 16) if quick else N_VALUES
    chains, states = (2, 6) if quick else (5, 32)
    t0 = time.perf_counter()
    rows = measure(n_values, chains=chains, states=states, seed=seed)
    fit = {}
    for q in QUANTITIES:
        pts = [(r["n"], r["max_rel_error"]) for r in rows if r["quantity"] == q]
        n, e = np.array(pts).T
        try:
            f = fit_power_law(n, e)
        except ValueError as exc:
            fit[q] = {"c": None, "k": None, "c_bound": None, "statement": f"no fit: {exc}"}
            continue
        f["statement"] = f"error <= {f['c_bound']:.3g}·n^{f['k']:.3g}·eps (least-squares c = {f['c']:.3g})"
        if q == "momentum_rate":
            cond = np.array([r["cond_M_max"] for r in rows if r["quantity"] == q])
            g = fit_power_law(n, e / cond)
            g["statement"] = (f"error <= {g['c_bound']:.3g}·n^{g['k']:.3g}·cond(M)·eps "
                              f"(least-squares c = {g['c']:.3g})")
            f["per_cond"] = g
            big = n >= 8
            if np.count_nonzero(big & (e > 0)) >= 2:
                h = fit_power_law(n[big], e[big])
                h["statement"] = (f"for n >= 8: error <= {h['c_bound']:.3g}·n^{h['k']:.3g}·eps "
                                  f"(least-squares c = {h['c']:.3g})")
                f["large_n"] = h
        fit[q] = f
    _figure(out_dir / "bound.png", rows, fit)
    setup = {
        "n_values": list(n_values), "chains_per_n": chains, "states_per_chain": states, "eps": EPS,
        "chains": "random_serial_urdf(n, default_rng([seed, n, c])), revolute joints",
        "states": "draw_states(n, states, seed + 1000 n + c); p = M_ref v for p_dot",
        "error": "metrics.relative_errors with natural_floor; worst over chains and states",
        "fit": "least squares of log(err/eps) on log n over the n with err > 0; c_bound = max over those "
               "points of err/(n^k eps)",
        "seconds": round(time.perf_counter() - t0, 2),
    }
    return {"bounds": rows, "fit": fit, "figures": ["bound.png"], "setup": setup}
