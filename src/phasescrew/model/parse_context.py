"""The context of the URDF parser's errors and warnings: the file, the line of each element, strict mode.

:class:`ParseContext` is shared by the parser's modules (:mod:`.urdf`,
:mod:`.numbers`, :mod:`.xml_safety`, :mod:`.tree`, :mod:`.mimic`): every
:class:`~phasescrew.URDFError` it makes names the file, the line, the URDF
element and its name; every warning is kept in its ``diagnostics`` (an
error in strict mode).
"""

from __future__ import annotations

import warnings

from ..errors import URDFError, URDFValueError, URDFWarning

__all__ = ["ParseContext"]


class ParseContext:
    """Error/warning context: the file name, the line table and the strict flag."""

    def __init__(self, file: str | None, lines: dict[int, int], strict: bool) -> None:
        self.file = file
        self.lines = lines
        self.strict = strict
        self.diagnostics: list[str] = []

    def line(self, el) -> int | None:
        return self.lines.get(id(el)) if el is not None else None

    def error(self, reason: str, el=None, element: str | None = None, name: str | None = None,
              line: int | None = None, kind: type[URDFError] = URDFValueError) -> URDFError:
        """An error at XML element ``el`` (its line) inside URDF ``<element name=...>``.

        When ``el`` is a sub-element (``<inertia>`` of a ``<link>``), its tag
        prefixes the reason.
        """
        if el is not None:
            if element is None:
                element = el.tag
            elif el.tag != element:
                reason = f"<{el.tag}>: {reason}"
            if line is None:
                line = self.line(el)
        return kind(reason, file=self.file, line=line, element=element, name=name)

    def warn(self, reason: str, el=None, element: str | None = None, name: str | None = None,
             line: int | None = None, kind: type[URDFError] = URDFValueError) -> None:
        """A :class:`URDFWarning` (kept in ``diagnostics``); in strict mode a ``kind`` error instead."""
        err = self.error(reason, el, element, name, line)
        if self.strict:
            raise kind(err.reason + " (strict mode)", file=err.file, line=err.line,
                            element=err.element, name=err.name)
        msg = str(err)
        self.diagnostics.append(msg)
        warnings.warn(msg, URDFWarning, stacklevel=4)
