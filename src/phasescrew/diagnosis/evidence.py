"""Evidence besides the outputs: what the loader and the peer said about the file, and what the peer is known to do.

Three sources, each quoted in the evidence sentence of the readings it
supports (:mod:`.catalogue` attaches them; :mod:`.search` ranks a reading
with evidence before an equally good one without):

* **the loader's warnings** (``chain.diagnostics``, :mod:`phasescrew.model.urdf`):
  an inertia that is not positive semi-definite or breaks the triangle
  inequality, on a named link; and, checked here on the parsed file, a link
  of mass 0 with a non-zero rotational inertia (a body the loader accepts --
  Pinocchio takes it as written -- and that peers repair). These links are
  the priors of the inertia repairs (:mod:`.repairs`): their readings are
  proposed first, and only for them;
* **the peer's own messages** (``messages``: lines it printed or logged while
  it loaded the file and computed; :func:`capture_messages` collects what it
  logs through :mod:`logging`, an isolated run what it prints): a line that
  names a link of the file is a prior for that link;
* **a known behaviour of the peer** (``known``: hypothesis id -> sentence,
  the ``KNOWN_BEHAVIOURS`` table of the peer's adapter module, read once with its other declarations,
  :class:`phasescrew.contract.Declared`): a reading of that id is the peer's documented or established
  behaviour.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from ..report.messages import capture_messages

import numpy as np

__all__ = ["Priors", "priors", "flagged_links", "capture_messages", "names_link"]

#: The loader's warnings about one link's inertia: ``...: <link name='arm'>: <inertia>: <reason>``.
_LOADER_INERTIA = re.compile(r"<link name=(['\"])(?P<name>.*?)\1>: <inertia>: (?P<reason>.*)$")
#: A mass below this (kg) is zero for the check of a massless link with a rotational inertia.
MASS_ZERO = 0.0


@dataclass(frozen=True)
class Priors:
    """What points at a cause before any reading is evaluated (module docstring)."""

    links: dict = field(default_factory=dict)       # link -> sentences quoting why it is doubtful
    messages: tuple = ()                            # the peer's message lines
    known: dict = field(default_factory=dict)       # hypothesis id -> the peer's known behaviour
    peer: str = "the implementation"

    def for_links(self, names) -> tuple:
        """The evidence sentences about the links ``names`` (loader, check, the peer's lines naming them)."""
        out = []
        for n in names:
            out.extend(self.links.get(n, ()))
            for line in self.messages:
                if names_link(line, n):
                    out.append(f"{self.peer} said: \u201c{_short(line)}\u201d")
        return tuple(dict.fromkeys(out))

    def for_hypothesis(self, hypothesis: str) -> tuple:
        """The known behaviours of the peer that are this reading (every part of a combination)."""
        ids = hypothesis.split("+")
        if not all(h in self.known for h in ids):
            return ()
        return tuple(f"a known behaviour of {self.peer} (its adapter's KNOWN_BEHAVIOURS): {self.known[h]}"
                     for h in ids)


def names_link(line: str, name: str) -> bool:
    """The line names the link ``name`` as a word of its own (``link2`` in "for link: link2", not in "link20")."""
    return re.search(r"(?<![\w.-])" + re.escape(name) + r"(?![\w.-])", str(line)) is not None


def _short(line: str, n: int = 200) -> str:
    line = " ".join(str(line).split())
    return line if len(line) <= n else line[:n - 3] + "..."


def flagged_links(chain, layout) -> dict:
    """Link -> the sentences saying why its inertia is doubtful (the loader's warnings, a massless inertia).

    Only links that move (a fixed base's root and what is welded to it do
    not enter the dynamics).
    """
    out: dict = {}
    for msg in getattr(chain, "diagnostics", ()):
        m = _LOADER_INERTIA.search(str(msg))
        if m and layout.moving(m.group("name")):
            out.setdefault(m.group("name"), []).append(f"the loader warned: \u201c{_short(m.group('reason'))}\u201d")
    for name, link in layout.model.links.items():
        if not (link.has_inertial and layout.moving(name)) or link.mass > MASS_ZERO:
            continue
        inertia = np.asarray(link.inertia, dtype=float)
        if np.any(inertia != 0):
            out.setdefault(name, []).append(
                f"link `{name}` has mass 0 and a non-zero rotational inertia (largest entry "
                f"{float(np.max(np.abs(inertia))):.3g} kg m^2): no rigid body")
    return {k: tuple(v) for k, v in out.items()}


def priors(chain, layout, messages=(), known=None, peer: str | None = None) -> Priors:
    """The :class:`Priors` of one diagnosis."""
    lines = tuple(str(x).strip() for x in (messages or ()) if str(x).strip())
    return Priors(flagged_links(chain, layout), lines, dict(known or {}), peer or "the implementation")
