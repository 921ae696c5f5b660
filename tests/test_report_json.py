"""The committed reports' JSON text (``_io.report_json``): the same document, one list item per line."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from phasescrew._io import report_json

LEAVES = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False, allow_infinity=False),
                   st.text(max_size=8))
VALUES = st.recursive(LEAVES, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=5), inner,
                                                                                           max_size=4), max_leaves=12)


@seed(20261224)
@settings(max_examples=200, deadline=None)
@given(st.dictionaries(st.text(max_size=6), VALUES, max_size=6))
def test_the_text_reads_back_as_the_same_document(doc):
    assert json.loads(report_json(doc)) == doc


def test_each_item_of_a_top_level_list_is_one_line():
    doc = {"schema": "x/1", "rows": [{"a": 1, "b": [1, 2]}, {"a": 2, "b": []}], "empty": [], "n": 3}
    lines = report_json(doc).splitlines()
    assert lines[0] == "{"
    assert lines[-1] == "}"
    assert '  {"a":1,"b":[1,2]},' in lines
    assert '  {"a":2,"b":[]}' in lines
    assert ' "empty": [],' in lines
    assert ' "n": 3' in lines


def test_a_nan_is_refused_where_the_report_forbids_it():
    with pytest.raises(ValueError, match="not JSON compliant"):
        report_json({"x": [math.nan]}, allow_nan=False)
