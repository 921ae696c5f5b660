"""One entry of a quantity's diagnosis: :class:`Finding`, the typed record every diagnosis writes and every renderer reads.

The diagnosis of values (:mod:`phasescrew.diagnosis.api`), of derivatives
(:mod:`phasescrew.diagnosis.derivative_diagnosis`) and of a peer's own reading of a file
(:mod:`phasescrew.diagnosis.file_reading`) each give a failing quantity a list of findings, best first;
:func:`.shown.shown` decides what a person reads of it, :meth:`.result.QuantityResult.to_dict` writes it into
the JSON report (the ``hypothesis`` object of schema ``phasescrew.validate/1``). A finding is also read as the
mapping of that JSON object (``finding["hypothesis"]``, ``finding.get("reason")``, ``dict(finding)``), so that
code written against the earlier dict entries keeps working; its fields are the typed form.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

__all__ = ["Finding", "Target"]

#: What a finding names: one name, several, or nothing.
Target = str | list[str] | None


@dataclass(frozen=True, eq=False)
class Finding(Mapping):
    """One hypothesis about a failing quantity and what the outputs say of it.

    ``hypothesis``: the catalogue's id (or ``"unexplained"``, ``"localization"``, a derivative's own ids);
    ``target``: the joints, links or names it concerns; ``residual_max_rel_error``: the quantity's largest
    relative error once the hypothesis is applied (``None``: not computed); ``explains``: it brings the
    quantity within the tolerance and every fitted value is physical; ``evidence``: one sentence;
    ``closest``: a reading that does not explain (``None``: the entry does not say, as the derivatives'
    entries); ``reason``: why it does not explain, in words (``None``: not said); ``rank``: the derivative
    diagnosis' ordering key (not part of the JSON).
    """

    hypothesis: str
    target: Target
    residual_max_rel_error: float | None
    explains: bool
    evidence: str
    closest: bool | None = None
    reason: str | None = None
    rank: int = field(default=0, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """The JSON object, its keys in the schema's order (``closest`` and ``reason`` only where set)."""
        out: dict[str, Any] = {"hypothesis": self.hypothesis, "target": self.target,
                               "residual_max_rel_error": self.residual_max_rel_error, "explains": self.explains}
        if self.closest is not None:
            out["closest"] = self.closest
        out["evidence"] = self.evidence
        if self.reason is not None:
            out["reason"] = self.reason
        return out

    def with_evidence(self, more: str) -> Finding:
        """The same finding with ``more`` appended to its evidence sentence."""
        return replace(self, evidence=self.evidence + more)

    # the mapping of the JSON object (read-only)
    def __getitem__(self, key: str) -> Any:
        return self.to_dict()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.to_dict())

    def __len__(self) -> int:
        return len(self.to_dict())

    @classmethod
    def of(cls, entry: Mapping[str, Any]) -> Finding:
        """A finding from its JSON object (or a finding itself)."""
        if isinstance(entry, Finding):
            return entry
        return cls(str(entry["hypothesis"]), entry.get("target"), entry.get("residual_max_rel_error"),
                   bool(entry.get("explains")), str(entry.get("evidence", "")), entry.get("closest"),
                   entry.get("reason"))
