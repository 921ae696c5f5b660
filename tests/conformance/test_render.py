"""The conformance tables and heatmap colours, on documents made by hand."""

from __future__ import annotations

from phasescrew.conformance.render import cell_summary, colour, to_html, to_markdown


def _row(peer, robot, quantity, status, err=None, reason=None):
    return {"peer": peer, "robot": robot, "quantity": quantity, "status": status, "max_rel_error": err,
            "median_rel_error": err, "reason": reason, "worst_state": None, "diagnosis": []}


def _doc(rows):
    return {"schema": "phasescrew.conformance/1",
            "settings": {"samples": 3, "seed": 0, "tolerance": 1e-9, "robots": ["r1", "r2"], "peers": ["a", "b"],
                         "isolate": True, "timeout": 10.0},
            "versions": {"phasescrew": "0", "pinocchio": "4", "numpy": "2", "python": "3"}, "error_measure": "e",
            "peers": [{"name": "a", "version": "1", "available": True, "reason": None},
                      {"name": "b", "version": None, "available": False, "reason": "ImportError: no b"}],
            "rows": rows, "timings_s": {"a": {"r1": 0.5}}, "reports": {"a": {"r1": "r1"}}}


def test_cell_summary_counts_failures_errors_and_skips():
    rows = [_row("a", "r1", "mass_matrix", "passed", 1e-15), _row("a", "r1", "gravity_torque", "failed", 0.2),
            _row("a", "r1", "forward_dynamics", "error", reason="boom")]
    s = cell_summary(rows)
    assert s["kind"] == "disagrees"
    assert s["worst"] == 0.2
    assert s["failed"] == ["gravity_torque"]
    assert s["errors"] == ["forward_dynamics"]
    assert cell_summary([_row("a", "r1", "mass_matrix", "skipped", reason="x")])["kind"] == "skipped"
    assert cell_summary([_row("a", "r1", "mass_matrix", "error", reason="x")])["kind"] == "error"
    assert cell_summary([_row("a", "r1", "mass_matrix", "failed", "nan")])["worst"] == float("inf")


def test_markdown_cells_link_to_reports_and_mark_the_unavailable_peer():
    md = to_markdown(_doc([_row("a", "r1", "mass_matrix", "failed", 0.25),
                           _row("a", "r2", "mass_matrix", "passed", 3e-16)]))
    assert "| `r1` | [✗ 2.5e-01 M](a/reports.md) | n/a |" in md
    assert "| `r2` | ✓ 3.0e-16 | n/a |" in md           # no report for r2: no link
    assert "- `a` on `r1`: M 2.5e-01" in md
    assert "ImportError: no b" in md


def test_colours_jump_at_the_tolerance():
    below, above = colour(0.9e-9, 1e-9), colour(1.1e-9, 1e-9)
    green, red = int(below[3:5], 16) > int(below[1:3], 16), int(above[1:3], 16) > int(above[3:5], 16)
    assert green
    assert red
    assert colour(0.0, 1e-9) == colour(1e-30, 1e-9) == "#1a9850"    # floor of the scale
    assert colour(float("inf"), 1e-9) == colour(50.0, 1e-9) == "#a50026"


def test_html_is_self_contained_and_links_cells():
    html = to_html(_doc([_row("a", "r1", "mass_matrix", "passed", 1e-12)]))
    assert 'href="a/index.md"' in html
    assert "<script" not in html
    assert "src=" not in html


def test_html_heatmaps_carry_the_errors_and_list_each_reason_once():
    reason = "PeerRefused: prepare(chain) raised ValueError: a long message of the peer itself"
    doc = _doc([_row("a", "r1", "mass_matrix", "passed", 1e-12), _row("a", "r1", "gravity_torque", "failed", 0.2),
                _row("a", "r2", "mass_matrix", "error", reason=reason),
                _row("a", "r2", "gravity_torque", "error", reason=reason)])
    doc["peers"][1] = {"name": "b", "version": "2", "available": True, "reason": None}
    doc["rows"].append(_row("b", "r1", "mass_matrix", "passed", 3e-16))
    html = to_html(doc)
    assert html.count(reason) == 1                          # once, in the list of errors, not in every heatmap
    assert "error (M g): " + reason in html
    heat = html.split("<h2>gravity_torque (g)</h2>")[1].split("</table>")[0]
    assert "<th>a</th>" in heat
    assert "<th>b</th>" not in heat
    assert "2.0e-01" in heat
    assert "href" not in heat
    cls = heat.split("2.0e-01")[0].rsplit('class="', 1)[1].split('"')[0].split()
    assert cls[0] == "over"
    assert f"td.{cls[1]}{{background:{colour(0.2, 1e-9)}}}" in html
    matrix = html.split("<h2>Every quantity")[1].split("</table>")[0]
    assert 'title="failed: g"' in matrix
    assert 'title="error: M g"' in matrix
