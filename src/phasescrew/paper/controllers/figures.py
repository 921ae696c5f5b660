"""The figures: the paper's Figures 2, 4 and 5 reproduced, baselines, integrators, convergence."""

from __future__ import annotations

import numpy as np

from ..._io import atomic_savefig
from ._setup import BAND, PAPER_CONTROLLERS, RANDOM_CONTROLLERS

# --------------------------------------------------------------------------- figures

_STYLE = {"theorem1": ("C0", "-"), "theorem2": ("C1", "-"), "pd": ("C2", "--"), "pid": ("C3", "-."),
          "pd_gc": ("C4", ":"), "pd_gc_matched": ("C5", (0, (5, 1, 1, 1)))}
_LABEL = {"theorem1": "Theorem 1 (eq. 49)", "theorem2": "Theorem 2 (eq. 55)", "pd": "PD (Table 2/4)",
          "pid": "PID (Table 2/4)", "pd_gc": "PD + gravity comp.", "pd_gc_matched": "PD + g, K_v M(θ_d)"}


def error_figure(path, res, joint: int, title: str, controllers=PAPER_CONTROLLERS) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    P = res["paper"]
    t = P["t"]
    fig, (ax, axl) = plt.subplots(1, 2, figsize=(12, 4.6))
    for name in controllers:
        r = P["controllers"].index(name)
        e = np.degrees(P["theta_d"][r, joint] - P["theta"][:, r, joint])
        color, ls = _STYLE[name]
        ax.plot(t, e, color=color, ls=ls, lw=1.6, label=_LABEL[name])
        axl.semilogy(t, np.maximum(np.abs(e), 1e-12), color=color, ls=ls, lw=1.3, label=_LABEL[name])
    e0 = abs(np.degrees(P["theta_d"][0, joint]))
    axl.axhline(BAND * e0, color="k", lw=0.8, ls=":", label="2 % band")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"θ̃{joint + 1} = θd{joint + 1} − θ{joint + 1} [deg]")
    axl.set_xlabel("t [s]")
    axl.set_ylabel(f"|θ̃{joint + 1}| [deg] (log)")
    axl.set_ylim(1e-6, 10 * e0)
    ax.set_title("error signals (linear)")
    axl.set_title("same, |error| on a log scale")
    ax.legend(loc="best", fontsize=9)
    axl.legend(loc="lower left", fontsize=8)
    for a in (ax, axl):
        a.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)


def baseline_figure(path, results) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = [("paper_1dof/euler", 0), ("paper_2dof/euler", 0), ("paper_2dof/euler", 1)]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    for ax, (key, j) in zip(axes, panels):
        P = results[key]["paper"]
        for name in ("theorem1", "theorem2", "pid", "pd_gc", "pd_gc_matched"):
            r = P["controllers"].index(name)
            e = np.degrees(np.abs(P["theta_d"][r, j] - P["theta"][:, r, j]))
            color, ls = _STYLE[name]
            ax.semilogy(P["t"], np.maximum(e, 1e-12), color=color, ls=ls, lw=1.4, label=_LABEL[name])
        e0 = abs(np.degrees(P["theta_d"][0, j]))
        ax.axhline(BAND * e0, color="k", lw=0.8, ls=":", label="2 % band")
        ax.set_ylim(1e-6, 10 * e0)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"|θ̃{j + 1}| [deg]")
        ax.set_title(f"{results[key]['robot']}, joint {j + 1}")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower left")
    fig.suptitle("Fair baselines: PD with gravity compensation (same gains; and K_v scaled by M(θd)) "
                 "against Theorems 1-2, paper set-up (Euler)", fontsize=11)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=100)
    plt.close(fig)


def integrator_figure(path, results) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    pairs = [("paper_1dof/euler", "paper_1dof/rk4", 0), ("paper_2dof/euler", "paper_2dof/rk4-fine", 0),
             ("paper_2dof/euler", "paper_2dof/rk4-fine", 1)]
    pairs = [pp for pp in pairs if pp[0] in results and pp[1] in results]
    if not pairs:
        return
    fig, axes = plt.subplots(1, len(pairs), figsize=(5 * len(pairs), 4.4), squeeze=False)
    for ax, (ka, kb, j) in zip(axes[0], pairs):
        A, Bp = results[ka]["paper"], results[kb]["paper"]
        stride = int(round(results[ka]["dt"] / results[kb]["dt"]))
        for name in PAPER_CONTROLLERS:
            r = A["controllers"].index(name)
            ea = A["theta_d"][r, j] - A["theta"][:, r, j]
            eb = Bp["theta_d"][r, j] - Bp["theta"][::stride, r, j]
            m = min(len(ea), len(eb))
            color, ls = _STYLE[name]
            ax.semilogy(A["t"][:m], np.maximum(np.degrees(np.abs(ea[:m] - eb[:m])), 1e-12), color=color,
                        ls=ls, lw=1.2, label=_LABEL[name])
        ax.set_ylim(1e-8, None)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"|θ̃{j + 1} Euler − θ̃{j + 1} RK4| [deg]")
        ax.set_title(f"{results[ka]['robot']} joint {j + 1}: Euler dt={results[ka]['dt']:g} "
                     f"vs RK4 dt={results[kb]['dt']:g}", fontsize=10)
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle("Integrator dependence of the paper set-up (torque held over each step)", fontsize=11)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=100)
    plt.close(fig)


def convergence_figure(path, results) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    keys = [k for k in ("paper_1dof/euler", "paper_2dof/euler", "double_pendulum/random", "ur5/random")
            if k in results and "random" in results[k]]
    fig, axes = plt.subplots(1, len(keys), figsize=(4 * len(keys), 4.2), squeeze=False)
    for ax, key in zip(axes[0], keys):
        rows = results[key]["random"]
        present = [c for c in RANDOM_CONTROLLERS if any(r["controller"] == c for r in rows)]
        for x, ctrl in enumerate(present):
            ratios = np.array([r["ratio"] for r in rows if r["controller"] == ctrl])
            jitter = np.linspace(-0.25, 0.25, ratios.size)
            ax.semilogy(x + jitter, np.maximum(ratios, 1e-16), "o", ms=3, color=_STYLE[ctrl][0], alpha=0.7)
        ax.axhline(BAND, color="k", ls=":", lw=0.9, label="2 % band")
        ax.set_xticks(range(len(present)), [{"theorem1": "Thm 1", "theorem2": "Thm 2", "pd_gc": "PD+g"}[c]
                                             for c in present])
        ax.set_xlim(-0.6, len(present) - 0.4)
        res = results[key]
        ax.set_title(f"{res['robot']} (Euler dt={res['dt']:g}, T={res['horizon']:g} s)", fontsize=9)
        ax.set_ylabel("max|θ̃(T)| / max|θ̃(0)|")
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle("Random starts and targets (100 per robot): final error relative to the initial error", fontsize=11)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=100)
    plt.close(fig)
