"""A diagnosis entry (:class:`phasescrew.report.Finding`): typed fields, and the JSON object of the schema.

Oracles: the key order and the optional keys of ``phasescrew.validate/1``'s ``hypothesis`` object; the mapping
view equals ``to_dict()``; a dict entry and its finding are shown alike by every renderer.
"""

from __future__ import annotations

import json

from phasescrew._io import jsonable
from phasescrew.report import Finding
from phasescrew.report.result import QuantityResult, Status
from phasescrew.report.shown import cause_sentence

ENTRY = {"hypothesis": "gravity", "target": None, "residual_max_rel_error": 2.5e-16, "explains": False,
         "closest": True, "evidence": "closest, does not explain: gravity reversed", "reason": "then E_p fails"}


def test_a_finding_writes_the_schemas_object_in_its_order_with_optional_keys_only_where_set():
    f = Finding.of(ENTRY)
    assert list(f.to_dict()) == list(ENTRY)
    assert f.to_dict() == ENTRY
    bare = Finding("localization", ["j1"], None, False, "j1 is off")
    assert list(bare.to_dict()) == ["hypothesis", "target", "residual_max_rel_error", "explains", "evidence"]
    assert bare == {"hypothesis": "localization", "target": ["j1"], "residual_max_rel_error": None,
                    "explains": False, "evidence": "j1 is off"}


def test_a_finding_reads_as_its_json_object_and_renders_as_the_dict_does():
    f = Finding.of(ENTRY)
    assert f["hypothesis"] == "gravity"
    assert f.get("reason") == "then E_p fails"
    assert f.get("missing") is None
    assert dict(f) == ENTRY
    assert set(f) == set(ENTRY)
    assert len(f) == len(ENTRY)
    assert f.with_evidence("; more").evidence.endswith("; more")
    assert f.evidence == ENTRY["evidence"]
    a = QuantityResult(Status.FAILED, diagnosis=(f,))
    b = QuantityResult(Status.FAILED, diagnosis=(ENTRY,))
    assert json.dumps(jsonable(a.to_dict())) == json.dumps(jsonable(b.to_dict()))
    assert cause_sentence(a.diagnosis) == cause_sentence(b.diagnosis) != ""
