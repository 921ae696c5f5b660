"""The display formatters of the messages and reports: numbers in scientific notation, and lists of names cut
after a few ("``a``, ``b`` and 3 more").

One place for what every layer writes the same way; each function is the form one kind of text uses (a URDF error
names joints with ``repr``, the diagnosis quotes them in backticks, a loader note lists them bare with ``(+N more)``,
a comparison note counts states), built on :func:`listed`. Part of the base layer: imports nothing of phasescrew.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

__all__ = ["sci", "listed", "names_text", "quoted", "names_plus", "states_text"]


def sci(x, digits: int, *, missing: str = "-", zero: str | None = None) -> str:
    """``x`` in scientific notation with ``digits`` digits after the point (``1.23e-09`` for 2).

    ``None`` is ``missing``, a string is shown as it is (a reason in place of a number), and ``0`` is ``zero``
    when given (the diagnosis writes an exact agreement as ``0``, not ``0e+00``).
    """
    if x is None:
        return missing
    if isinstance(x, str):
        return x
    if zero is not None and x == 0:
        return zero
    return f"{x:.{digits}e}"


def listed(items: Iterable, limit: int, *, form: Callable[[object], str] = str, more: str = " and {rest} more",
           last: str | None = None) -> str:
    """The first ``limit`` of ``items`` written by ``form`` and joined by ``", "``, then ``more`` (formatted with
    ``rest``, the items left out, and ``total``) when some are left out. ``last``: the separator before the last
    item of a list shown whole (``" and "``: ``3, 17 and 40``); default ``", "``."""
    items = list(items)
    words = [form(x) for x in items[:limit]]
    if len(items) > limit:
        return ", ".join(words) + more.format(rest=len(items) - limit, total=len(items))
    if last is not None and len(words) > 1:
        return ", ".join(words[:-1]) + last + words[-1]
    return ", ".join(words)


def names_text(items: Iterable, limit: int = 10) -> str:
    """``'a', 'b' and 3 more (5 in all)``: names for a message, at most ``limit`` shown."""
    return listed(items, limit, form=repr, more=" and {rest} more ({total} in all)")


def quoted(names: Iterable, limit: int = 6) -> str:
    """```a`, `b`, ...`` (at most ``limit`` names, then "and N more")."""
    return listed(names, limit, form=lambda n: f"`{n}`")


def names_plus(names: Iterable, limit: int = 6) -> str:
    """``a, b, c (+3 more)``: names as they are, at most ``limit`` shown."""
    return listed(names, limit, more=" (+{rest} more)")


def states_text(bad: Iterable, shown: int = 5) -> str:
    """``states 3, 17 and 40`` / ``states 0, 1, 2, 3, 4 and 12 more``: which states (indices into the draws)."""
    idx = [int(i) for i in bad]
    return ("state " if len(idx) == 1 else "states ") + listed(idx, shown, last=" and ")
