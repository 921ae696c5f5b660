"""The number grammar of the URDF parser: finite ASCII decimals, three-vectors, bounded magnitudes.

See :mod:`.urdf` ("Numbers") for the rules: a number is validated as text
(:data:`NUMBER`) before conversion, only ASCII whitespace separates
numbers (:data:`SPACES`; any other space is an error naming the character),
and the magnitudes that enter the physics are bounded (:mod:`.checks`).
"""

from __future__ import annotations

import math
import re

from ..errors import URDFValueError
from . import checks
from .parse_context import ParseContext

__all__ = ["NUMBER", "ASCII_SPACE", "SPACES", "read_number", "read_vector", "read_optional_numbers", "space_hint",
           "check_magnitudes"]


# Unambiguous (linear-time) finite decimal: digits[.digits] or .digits, optional exponent. ASCII only.
NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


#: the whitespace that separates numbers (XML's, plus form feed and vertical tab); no other space counts
ASCII_SPACE = " \t\n\r\f\v"


SPACES = re.compile("[ \t\n\r\f\v]+")


def read_number(text: str | None, ctx: ParseContext, el, attr: str, element: str, name: str | None) -> float:
    if text is None:
        raise ctx.error(f"missing attribute {attr!r}", el, element, name, kind=URDFValueError)
    t = text.strip(ASCII_SPACE)
    if not NUMBER.fullmatch(t):
        raise ctx.error(f"{attr}={text!r} is not a finite decimal number{space_hint(text)}", el, element, name,
                        kind=URDFValueError)
    value = float(t)
    if not math.isfinite(value):
        raise ctx.error(f"{attr}={text!r} is not finite", el, element, name, kind=URDFValueError)
    return value


def read_vector(el, attr: str, ctx: ParseContext, element: str, name: str | None, default=None,
            count: int = 3) -> tuple[float, ...]:
    text = el.get(attr) if el is not None else None
    if text is None:
        if default is None:
            raise ctx.error(f"missing attribute {attr!r}", el, element, name, kind=URDFValueError)
        return tuple(default)
    parts = SPACES.split(text.strip(ASCII_SPACE)) if text.strip(ASCII_SPACE) else []
    if len(parts) != count:
        raise ctx.error(f"{attr}={text!r} must hold {count} numbers, it holds {len(parts)}{space_hint(text)}", el,
                        element, name, kind=URDFValueError)
    out = []
    for p in parts:
        if not NUMBER.fullmatch(p):
            raise ctx.error(f"{attr}={text!r}: {p!r} is not a finite decimal number{space_hint(p)}", el, element,
                            name, kind=URDFValueError)
        out.append(read_number(p, ctx, el, attr, element, name))
    return tuple(out)


def read_vector3(el, attr: str, ctx: ParseContext, element: str, name: str | None,
                 default=None) -> tuple[float, float, float]:
    """:func:`read_vector` of three numbers, as a 3-tuple (an origin's ``xyz``/``rpy``, an axis)."""
    x, y, z = read_vector(el, attr, ctx, element, name, default)
    return x, y, z


def space_hint(text: str) -> str:
    """`` (it holds the non-ASCII space U+00A0; only ASCII spaces separate numbers)`` or ``""``."""
    odd = next((c for c in text if c.isspace() and c not in ASCII_SPACE), None)
    return "" if odd is None else f" (it holds the non-ASCII space U+{ord(odd):04X}; only ASCII spaces separate numbers)"


def read_optional_numbers(el, attrs, ctx: ParseContext, element: str, name: str) -> dict[str, float]:
    out = {}
    if el is not None:
        for attr in attrs:
            if el.get(attr) is not None:
                out[attr] = read_number(el.get(attr), ctx, el, attr, element, name)
    return out


def check_magnitudes(ctx: ParseContext, el, element: str, name: str, **attrs) -> None:
    """The per-number bounds of :mod:`.checks` on ``attr=(quantity, values)`` read from ``el``.

    The first refused attribute is an error; otherwise the first doubtful
    one is a warning (one per element: six doubtful inertia entries are one
    finding).
    """
    problems = [(attr, checks.magnitude_problem(quantity, values)) for attr, (quantity, values) in attrs.items()]
    found = sorted(((not f[0], attr, f[1]) for attr, f in problems if f is not None), key=lambda x: x[0])
    if el is not None and found:
        doubt, attr, reason = found[0]
        if not doubt:
            raise ctx.error(f"{attr}={el.get(attr)!r}: {reason}", el, element, name, kind=URDFValueError)
        ctx.warn(f"{attr}={el.get(attr)!r}: {reason}", el, element, name)
