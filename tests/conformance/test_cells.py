"""What a row of ``conformance.json`` keeps of a quantity's result (the rest is in the peer's reports bundle)."""

from __future__ import annotations

from phasescrew.conformance.cells import rows_diagnosis
from phasescrew.report.shown import cause_sentence, shown


def _entry(hypothesis, explains=False, closest=True, evidence="e", reason=None):
    return {"hypothesis": hypothesis, "target": None, "residual_max_rel_error": 1e-3, "explains": explains,
            "closest": closest, "evidence": f"{hypothesis}: {evidence}", **({"reason": reason} if reason else {})}


def test_a_rows_diagnosis_keeps_what_is_shown_and_every_explaining_entry():
    unexplained = [_entry("unexplained", closest=False), _entry("gravity", reason="leaves 1e-3"),
                   _entry("armature", reason="leaves 2e-3"), _entry("axis_sign", reason="leaves 3e-3"),
                   _entry("joint_order", reason="leaves 4e-3")]
    kept = rows_diagnosis(unexplained)
    assert [e["hypothesis"] for e in kept] == ["unexplained", "gravity", "armature"]
    assert shown(kept) == shown(unexplained)
    assert cause_sentence(kept) == cause_sentence(unexplained)
    explained = [_entry("fixed_bodies", True, False), _entry("mass_default", True, False),
                 _entry("gravity", reason="r1"), _entry("armature", reason="r2"), _entry("axis_sign", reason="r3")]
    kept = rows_diagnosis(explained)
    assert [e["hypothesis"] for e in kept] == ["fixed_bodies", "mass_default", "gravity", "armature"]
    assert shown(kept) == shown(explained)
    derivative = [{"hypothesis": "localization", "target": "j1", "residual_max_rel_error": None, "explains": False,
                   "evidence": "where"}] + explained
    assert rows_diagnosis(derivative)[0]["hypothesis"] == "localization"
    assert shown(rows_diagnosis(derivative)) == shown(derivative)
    assert rows_diagnosis([]) == []
