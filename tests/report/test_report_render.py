"""What the reports say about failing, erroring and non-finite quantities (Markdown, HTML, figures, index).

The implementations are phasescrew's engine with one known change, so what
the report must say follows from the change: a function that raises is an
``error`` with its message; a gravity torque with one joint's sign flipped
deviates most in that joint's entry, by ``2 |g_j|``; NaN in some states is
counted.
"""

from __future__ import annotations

import itertools
import json
import types

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.compare.protocol import QUANTITIES
from phasescrew.report import plots
from phasescrew.report import render as rp
from phasescrew.reference.quantities import VALUE_FUNCTIONS

SAMPLES = 30


def _engine(**overrides):
    return types.SimpleNamespace(**{k: overrides.get(k, getattr(engine, k)) for k in VALUE_FUNCTIONS})


def _raises(chain, q, v):
    raise RuntimeError("coriolis is not implemented for this robot")


def _gravity_j1_flipped(chain, q):
    g = engine.gravity_torque(chain, q).copy()
    g[..., 1] *= -1.0
    return g


def _nan_in_three(chain, q):
    M = engine.mass_matrix(chain, q).copy()
    M[:3, 0, 0] = np.nan
    return M


@pytest.fixture(scope="module")
def report():
    impl = _engine(coriolis_matrix=_raises, gravity_torque=_gravity_j1_flipped, mass_matrix=_nan_in_three)
    return ps.validate("ur5", samples=SAMPLES, implementation=impl)


def test_an_error_is_shown_with_its_message_and_never_as_a_number(report):
    md, html = rp.to_markdown(report), rp.to_html(report)
    row = next(line for line in md.splitlines() if line.startswith("| coriolis_matrix |"))
    assert "| error |" in row
    assert "RuntimeError: coriolis is not implemented for this robot" in row
    assert "inf" not in row
    assert "RuntimeError: coriolis is not implemented for this robot" in html
    assert report.to_dict()["quantities"]["coriolis_matrix"]["max_rel_error"] is None
    worst, _ = report.worst()
    assert worst != "coriolis_matrix"
    index_row = rp.summary_table([report])[1]
    assert index_row[3] != "coriolis_matrix"
    assert index_row[7] == "coriolis_matrix"


def test_the_worst_entry_is_named_by_its_joint_with_both_values(report):
    chain = ps.load_robot("ur5")
    e = report.quantities["gravity_torque"]
    w = e.worst_state
    label, ours, ref = w.entry("gravity_torque", chain.joint_names)
    assert label == f"g[{chain.joint_names[1]}]"          # the flipped joint deviates by 2 |g_1|
    assert ours == pytest.approx(-ref, rel=1e-12)
    assert ref != 0
    md = rp.to_markdown(report)
    assert f"state {w.index}: g[{chain.joint_names[1]}] = {ours:.6g} vs {ref:.6g}" in md
    M_label, _, _ = report.quantities["mass_matrix"].worst_state.entry("mass_matrix", chain.joint_names)
    assert M_label == f"M[{chain.joint_names[0]}, {chain.joint_names[0]}]"


def test_times_tolerance_and_non_finite_counts(report):
    md = rp.to_markdown(report)
    head = next(line for line in md.splitlines() if line.startswith("| quantity |"))
    assert "x tolerance" in head
    assert "non-finite" in head
    e = report.quantities["gravity_torque"]
    row = next(line for line in md.splitlines() if line.startswith("| gravity_torque |")).split(" | ")
    assert float(row[3]) == pytest.approx(e.max_rel_error / 1e-9, rel=0.06)
    m_row = next(line for line in md.splitlines() if line.startswith("| mass_matrix |")).split(" | ")
    assert m_row[6] == "3"
    assert report.quantities["mass_matrix"].non_finite_states == 3


def test_the_top_explanation_is_a_sentence_in_markdown_and_html():
    r = ps.validate("ur5", samples=SAMPLES,
                    implementation=types.SimpleNamespace(prepare=lambda c: ps.load_urdf(c.urdf_text,
                                                                                       gravity=(0, 0, 9.81)),
                                                         **{k: getattr(engine, k) for k in VALUE_FUNCTIONS}))
    md, html = rp.to_markdown(r), rp.to_html(r)
    for text in (md, html):
        assert "Diagnosis" in text
        assert "agrees with Pinocchio to" in text
        assert "once gravity is reversed" in text
    row = next(line for line in md.splitlines() if line.startswith("| gravity_torque |"))
    assert row.rstrip(" |").endswith("gravity")                        # the cause column


def test_histograms_share_one_axis_and_skip_nothing_visible(report):
    fig = plots.histogram_figure(report)
    (ax,) = fig.axes                                        # one axes: every row on the same log x-axis
    assert ax.get_xscale() == "log"
    compared = [k for k in QUANTITIES if report.quantities[k].status in ("passed", "failed")]
    rows = [t.get_text().split(":")[0] for t in ax.get_yticklabels()]
    assert rows == compared                                 # one row per compared quantity, registry order
    failed = {t.get_text().split(":")[0] for t in ax.get_yticklabels() if t.get_color() == "firebrick"}
    assert failed == {k for k in compared if report.quantities[k].status == "failed"}
    assert "coriolis_matrix (error)" in ax.get_xlabel()


def test_each_rows_bars_rise_from_its_baseline_to_its_largest_bin_in_its_status_colour(report):
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import to_rgba
    fig = plots.histogram_figure(report)
    (bars,) = [c for c in fig.axes[0].collections if isinstance(c, PolyCollection)]
    compared = [k for k in QUANTITIES if report.quantities[k].status in ("passed", "failed")]
    assert len(bars.get_paths()) == len(compared)
    for i, (k, path, colour) in enumerate(zip(compared, bars.get_paths(), bars.get_facecolors())):
        base = len(compared) - 1 - i                        # the first row on top
        x, y = path.vertices[:, 0], path.vertices[:, 1]
        assert y.min() == pytest.approx(base)
        assert y.max() == pytest.approx(base + 0.85)
        assert np.unique(x).size == 49                      # the 48 bins' edges, shared by every row
        want = "steelblue" if report.quantities[k].status == "passed" else "indianred"
        assert tuple(colour) == pytest.approx(to_rgba(want))


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_index_plot_labels_do_not_overlap():
    """Several robots of the same dof and about the same error: one tick each, no two labels overlap."""
    reports = [ps.validate(name, samples=8, diagnose=False) for name in ("ur3", "ur5", "ur10", "so100", "paper_2dof",
                                                                         "double_pendulum")]
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    fig = plots.dof_figure(reports)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    ax = fig.axes[0]
    boxes = [t.get_window_extent(renderer) for t in ax.get_xticklabels() if t.get_text()]
    assert len(boxes) == len(reports)
    assert not any(_overlap(a, b) for a, b in itertools.combinations(boxes, 2))


def test_index_names_robots_by_their_files_stems(report):
    rows = rp.summary_table([report], ["my_ur5"])
    assert rows[1][0] == "my_ur5"
    d = rp.index_dict([report], ["my_ur5"])
    assert d["robots"][0]["errors"] == ["coriolis_matrix"]
    json.dumps(d, allow_nan=False)
