"""What a person reads of a diagnosis: :func:`shown`, the one function every renderer asks.

A quantity's diagnosis is a list of entries, best first (:mod:`.api` for the values, :mod:`.derivatives`
for the derivatives, whose list opens with the ``localization`` entry). What a renderer shows of it -- the
CLI table's and the Markdown's cause column, the Markdown and HTML Diagnosis sections, JUnit and the pytest
plugin's message, :func:`phasescrew.testing.assert_matches_pinocchio`, the conformance matrix's list of
disagreements, ``phasescrew diagnose``'s exit code -- is decided here, once:

* the **first entry that explains** (``explains: true``), whatever its place in the list; the localization
  follows it as context;
* when none explains: **unexplained**, with the localization (where the quantity deviates), and the closest
  entries each with the reason it does not explain, in words ("but then potential_energy would fail (it
  agrees as it is)", "leaves 3.1e-04, over the tolerance 1e-09").

:class:`Shown` is that choice; :func:`cause_label` (a few words: ``"transposed [dtau_dq]"``) and
:func:`cause_sentence` (one sentence) are its two renderings.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["Shown", "shown", "cause_label", "cause_sentence", "target_words", "LOCALIZATION", "UNEXPLAINED",
           "CLOSEST_SHOWN"]

#: The id of the derivative diagnosis' first entry: where the derivative deviates, never a cause.
LOCALIZATION = "localization"
#: The id shown when no entry explains (the value diagnosis' own first entry then has it too).
UNEXPLAINED = "unexplained"
#: How many closest entries an unexplained quantity shows, each with its reason.
CLOSEST_SHOWN = 2


@dataclass(frozen=True)
class Shown:
    """What is shown of one quantity's diagnosis.

    ``hypothesis``: the explaining entry's id, or ``"unexplained"``; ``target``: its names in words (``""``
    when none); ``explains``; ``evidence``: the explaining entry's sentence (or the unexplained entry's);
    ``context``: the localization sentence (``""`` when the list has none of its own); ``closest``: when
    nothing explains, ``(label, reason)`` of the closest entries, best first.
    """

    hypothesis: str
    target: str
    explains: bool
    evidence: str
    context: str = ""
    closest: tuple = ()

    @property
    def label(self) -> str:
        """``"transposed [dtau_dq]"``, ``"unexplained [j2]"``: the id and its names."""
        return self.hypothesis + (f" [{self.target}]" if self.target else "")

    def sentence(self) -> str:
        """One sentence: what explains (then where it deviates), or ``unexplained`` with where and the closest."""
        if self.explains:
            text = self.evidence
            if self.context and self.context not in text:
                text += f"; localization: {self.context}"
            return text
        parts = [self.evidence] if self.evidence else []
        if self.context and self.context not in " ".join(parts):
            parts.append(self.context)
        said = " ".join(parts)
        for label, reason in self.closest:
            if label not in said:
                parts.append(f"closest, does not explain: {label}: {reason}")
        return "; ".join(parts)


def target_words(target) -> str:
    """An entry's ``target`` (a name, a list of names or ``None``) as words."""
    if not target:
        return ""
    return ", ".join(str(t) for t in target) if isinstance(target, (list, tuple)) else str(target)


def _reason(e: Mapping[str, Any]) -> str:
    """Why an entry does not explain, in words (its ``reason``; else its residual)."""
    if e.get("reason"):
        return str(e["reason"])
    r = e.get("residual_max_rel_error")
    return f"leaves {r:.1e}" if isinstance(r, (int, float)) else "not checked"


def shown(entries: Sequence[Mapping[str, Any]] | None) -> Shown | None:
    """What every renderer shows of a quantity's diagnosis ``entries`` (module docstring); ``None`` when empty."""
    if not entries:
        return None
    entries = list(entries)
    local = next((e for e in entries if e.get("hypothesis") == LOCALIZATION), None)
    context = " ".join(str(local.get("evidence", "")).split()) if local is not None else ""
    first = next((e for e in entries if e.get("explains")), None)
    if first is not None:
        return Shown(str(first["hypothesis"]), target_words(first.get("target")), True,
                     " ".join(str(first.get("evidence", "")).split()), context)
    own = next((e for e in entries if e.get("hypothesis") == UNEXPLAINED), None)
    others = [e for e in entries if e.get("hypothesis") not in (UNEXPLAINED, LOCALIZATION)]
    closest = tuple((e["hypothesis"] + (f" [{target_words(e.get('target'))}]" if e.get("target") else ""),
                     " ".join(_reason(e).split())) for e in others[:CLOSEST_SHOWN])
    if own is not None:
        return Shown(UNEXPLAINED, target_words(own.get("target")), False,
                     " ".join(str(own.get("evidence", "")).split()), context, closest)
    where = target_words(local.get("target")) if local is not None else ""
    return Shown(UNEXPLAINED, where, False, "no hypothesis explains it", context, closest)


def cause_label(entries) -> str:
    """The cause column: :attr:`Shown.label` of :func:`shown`, or ``"-"`` when there is no diagnosis."""
    s = shown(entries)
    return "-" if s is None else s.label


def cause_sentence(entries) -> str:
    """``"transposed [dtau_dq]: agrees with ..."``: the label and :meth:`Shown.sentence`; ``""`` when none."""
    s = shown(entries)
    return "" if s is None else f"{s.label}: {s.sentence()}"
