"""The display formatters of ``phasescrew._text``: the exact texts the messages and reports have always written."""

from phasescrew._text import listed, names_plus, names_text, quoted, sci, states_text


def test_sci_writes_each_precision_and_the_missing_and_zero_forms():
    assert sci(1.23456e-9, 2) == "1.23e-09"
    assert sci(1.23456e-9, 1, missing="—") == "1.2e-09"
    assert sci(3e-13, 0, zero="0") == "3e-13"
    assert sci(0.0, 0, zero="0") == "0"
    assert sci(0.0, 2) == "0.00e+00"
    assert sci(None, 2) == "-"
    assert sci(None, 1, missing="—") == "—"
    assert sci("not computed", 2) == "not computed"


def test_lists_are_cut_after_the_limit_with_the_count_left_out():
    assert names_text(["a", "b"]) == "'a', 'b'"
    assert names_text([f"j{i}" for i in range(12)], 10).endswith("'j9' and 2 more (12 in all)")
    assert quoted(["x", "y"]) == "`x`, `y`"
    assert quoted("abcdefgh") == "`a`, `b`, `c`, `d`, `e`, `f` and 2 more"
    assert names_plus(["p", "q", "r"], 2) == "p, q (+1 more)"
    assert names_plus([]) == ""
    assert listed([1, 2, 3], 5, last=" and ") == "1, 2 and 3"


def test_states_are_counted_in_words():
    assert states_text([3]) == "state 3"
    assert states_text([3, 17]) == "states 3 and 17"
    assert states_text([3, 17, 40]) == "states 3, 17 and 40"
    assert states_text(range(17)) == "states 0, 1, 2, 3, 4 and 12 more"
