"""The reports' figures: PNG bytes from matplotlib's Agg canvas (no pyplot state).

* :func:`histogram_png` -- one report: a histogram of the per-state errors of
  every *compared* quantity (passed or failed; a quantity in error or skipped
  has no values and no row: the figure's footnote names them), one row each
  on one shared log x-axis with the tolerance as a dashed line, non-finite
  states counted at their row's end.
* :func:`dof_png` -- several reports: the worst error of each robot, robots
  along the x-axis in order of their degrees of freedom (one tick per robot,
  labelled ``name (dof)``, so no two labels overlap), failing robots' labels
  in red; a robot whose worst compared error is not finite is drawn at the
  top edge with its own marker, never as a number.
"""

from __future__ import annotations

import io
import math
from typing import TYPE_CHECKING

import numpy as np

from ..contract.quantities import HAMILTONIAN, NAMES as QUANTITIES

if TYPE_CHECKING:
    from .result import Report

__all__ = ["histogram_png", "dof_png", "histogram_figure", "dof_figure", "PLOT_FLOOR", "preload"]

#: Errors below this (exact zeros included) are drawn at this value on the log axes.
PLOT_FLOOR = 1e-18

_DIRECT = tuple(k for k in QUANTITIES if k not in HAMILTONIAN)


def preload() -> None:
    """Import what drawing a figure needs (matplotlib's ``Figure``, its Agg canvas and the ticker), about 0.4 s
    in a fresh process: a parent process does it while its workers evaluate a run's chunks
    (:func:`phasescrew.compare.chunks.outcomes`), instead of after them. Drawing imports them anyway."""
    import matplotlib.backends.backend_agg
    import matplotlib.figure
    import matplotlib.ticker  # noqa: F401 - imported for later


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=fig.dpi)
    return buf.getvalue()


def _decades(ax, which: str, lo: float, hi: float) -> None:
    """Log scale from ``lo`` to ``hi`` with a few plain-text decade labels (mathtext labels are slow to draw)."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator
    (ax.set_xscale if which == "x" else ax.set_yscale)("log")
    (ax.set_xlim if which == "x" else ax.set_ylim)(lo, hi)
    axis = ax.xaxis if which == "x" else ax.yaxis
    a, b = math.ceil(math.log10(lo)), math.floor(math.log10(hi))
    step = max(1, math.ceil((b - a + 1) / 6))
    axis.set_major_locator(FixedLocator([10.0 ** e for e in range(a, b + 1, step)]))
    axis.set_minor_locator(NullLocator())
    axis.set_major_formatter(FuncFormatter(lambda x, _: f"1e{round(math.log10(x)):d}" if x > 0 else "0"))


def histogram_png(report: Report) -> bytes:
    """:func:`histogram_figure` as PNG bytes."""
    return _png(histogram_figure(report))


def dof_png(reports, labels=None) -> bytes:
    """:func:`dof_figure` as PNG bytes."""
    return _png(dof_figure(reports, labels))


def histogram_figure(report: Report):
    """One row per compared quantity: the histogram of its per-state errors, all rows on one shared log x-axis.

    A single matplotlib axes holds every row (a ridgeline: row ``i``'s bars rise from its own baseline, scaled
    to the row's largest bin, whose count is written at the row's right end: ``peak 24 of 50`` states), so the quantities are read
    against one x-axis and one dashed tolerance line, and the figure draws in a fraction of the time sixteen
    separate axes take (it is drawn for every HTML report). Rows follow the registry's order, top to bottom;
    a failing row's label is red; non-finite states are counted at the row's right end.
    """
    from matplotlib.collections import PolyCollection
    from matplotlib.figure import Figure
    tol = report.settings["tolerance"]
    shown = [k for k in QUANTITIES if k in report.errors]
    finite = {k: np.asarray(report.errors[k], dtype=float) for k in shown}
    values = np.concatenate([np.maximum(e[np.isfinite(e)], PLOT_FLOOR) for e in finite.values()] or [np.ones(0)])
    ends = ([float(values.min()), float(values.max())] if values.size else [1.0]) + ([tol] if tol > 0 else [])
    lo, hi = max(min(ends) / 3, PLOT_FLOOR / 3), max(ends) * 3
    bins = np.logspace(math.log10(lo), math.log10(hi), 49)
    n = max(1, len(shown))
    height = 1.3 + 0.42 * n
    fig = Figure(figsize=(11, height), dpi=72)
    ax = fig.subplots()
    fig.subplots_adjust(left=0.2, right=0.87, bottom=0.75 / height, top=1 - 0.5 / height)
    ticks, labels, bases, bars, colors = [], [], [], [], []
    edges = np.repeat(bins, 2)                                       # x of a step outline: x0 x0 x1 x1 ...
    for i, k in enumerate(shown):
        e = report.quantities[k]
        base = float(n - 1 - i)
        err = finite[k]
        ok = err[np.isfinite(err)]
        counts, _ = np.histogram(np.maximum(ok, PLOT_FLOOR), bins=bins)
        top = int(counts.max()) if counts.size else 0
        rise = np.concatenate([[base], np.repeat(base + 0.85 * counts / max(top, 1), 2), [base]])
        bases.append(base)
        bars.append(np.column_stack([edges, rise]))                  # the filled steps from the row's baseline
        colors.append("steelblue" if e.passed else "indianred")
        note = f"peak {top} of {err.size}" + (f"\n{err.size - ok.size} non-finite" if err.size - ok.size else "")
        ax.text(1.01, base + 0.35, note, transform=ax.get_yaxis_transform(), fontsize=8, va="center",
                color="firebrick" if err.size - ok.size else "0.3")
        ticks.append(base + 0.35)
        labels.append(f"{k}: {e.status.value}")
    # Every row's steps in one collection and every baseline in another: one artist each to lay out and draw
    # (a patch per row cost a tenth of a second in a 30-row figure); the axes' limits are set below.
    ax.add_collection(PolyCollection(bars, facecolors=colors, linewidths=0), autolim=False)
    ax.hlines(bases, 0, 1, transform=ax.get_yaxis_transform(), colors="0.85", linewidth=0.5)
    if tol > 0:
        ax.axvline(tol, color="black", linestyle="--", linewidth=1)
    ax.set_ylim(-0.1, n)
    ax.set_yticks(ticks, labels, fontsize=9)
    for label, k in zip(ax.get_yticklabels(), shown):
        if report.quantities[k].status.value == "failed":
            label.set_color("firebrick")
    ax.tick_params(axis="y", length=0)
    ax.tick_params(axis="x", labelsize=8)
    _decades(ax, "x", lo, hi)
    left_out = [f"{k} (error)" for k in QUANTITIES if report.quantities[k].status.value == "error"]
    n_skipped = sum(report.quantities[k].status.value == "skipped" for k in QUANTITIES)
    foot = "relative error per state (log scale, shared); bar heights: states per bin, scaled to each row's largest"
    if left_out or n_skipped:
        foot += "; no row for " + ", ".join(left_out + ([f"{n_skipped} skipped"] if n_skipped else []))
    ax.set_xlabel(foot, fontsize=9)
    fig.suptitle(f"{report.name} ({report.robot['dof']} dof): per-state errors against Pinocchio, "
                 f"{report.settings['samples']} states (errors < {PLOT_FLOOR:g} drawn at {PLOT_FLOOR:g}; "
                 f"dashed: tolerance {tol:g})", fontsize=10)
    return fig


def dof_figure(reports, labels=None):
    """Worst error of each robot (the direct quantities, and the four solving M v = p), robots by dof."""
    from matplotlib.figure import Figure
    reports = list(reports)
    labels = list(labels) if labels is not None else [r.name for r in reports]
    order = sorted(range(len(reports)), key=lambda i: (reports[i].robot["dof"], labels[i]))
    width = max(7.0, 1.2 + 0.42 * len(reports))
    fig = Figure(figsize=(width, 5.2), dpi=80)
    ax = fig.subplots()
    fig.subplots_adjust(left=0.9 / width, right=1 - 0.25 / width, bottom=0.3, top=0.8)
    tol = reports[0].settings["tolerance"] if reports else None
    errs = [e for r in reports for e in (r.worst(_DIRECT)[1], r.worst(HAMILTONIAN)[1])
            if e is not None and math.isfinite(e)]
    lo = min([max(min(errs), PLOT_FLOOR)] + ([tol] if tol else [])) / 10 if errs else 1e-17
    hi = max(errs + ([tol] if tol else []) + [1e-12]) * 10 if errs else 10.0
    lo, hi = max(lo, PLOT_FLOOR / 10), max(hi, lo * 100)
    for names, label, marker in ((_DIRECT, "worst of M, g, C, tau, E_k, E_p, p = M v, J", "o"),
                                 (HAMILTONIAN, "worst of dH_dp, dH_dq, dp/dt, H (solve M v = p)", "^")):
        xs: list[int] = []
        ys: list[float] = []
        bad: list[int] = []
        for x, i in enumerate(order):
            _, err = reports[i].worst(names)
            if err is None:
                continue
            (xs if math.isfinite(err) else bad).append(x)
            if math.isfinite(err):
                ys.append(max(err, PLOT_FLOOR))
        ax.scatter(xs, ys, marker=marker, label=label, alpha=0.8)
        if bad:
            ax.scatter(bad, [hi / 1.5] * len(bad), marker="X", color="firebrick", label=f"{label.split(' (')[0]}: "
                       "non-finite output", clip_on=False)
    _decades(ax, "y", lo, hi)
    if tol:
        ax.axhline(tol, color="black", linestyle="--", linewidth=1, label=f"tolerance {tol:g}")
    ax.set_xticks(range(len(order)))
    ax.set_xticklabels([f"{labels[i]} ({reports[i].robot['dof']})" for i in order], rotation=40, ha="right",
                       fontsize=8)
    for tick, i in zip(ax.get_xticklabels(), order):
        if not reports[i].passed:
            tick.set_color("firebrick")
    ax.set_xlim(-0.6, len(order) - 0.4)
    ax.set_xlabel("robot (degrees of freedom), in order of dof; red: fails (a quantity over the tolerance or in "
                  "error)", fontsize=8)
    ax.set_ylabel("largest relative error over the states")
    fig.suptitle("worst error against Pinocchio, per robot", fontsize=11)
    fig.legend(*ax.get_legend_handles_labels(), loc="upper center", bbox_to_anchor=(0.5, 0.95), ncol=2, fontsize=7,
               frameon=False)
    return fig
