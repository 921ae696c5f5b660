"""The test of every reduction step: on the candidate URDF, is it still the same disagreement?

A step is kept only when the comparison itself says so (:func:`~phasescrew.compare.validate.report_of` of one
:func:`~phasescrew.compare.run_comparison`, the diagnosis included): the quantity still fails, and

* the diagnosis shown for it (:func:`phasescrew.report.shown.shown`, what every renderer shows: the first
  entry that explains) is the same hypothesis, naming only links or joints it named before (a subset: a
  reduced file has fewer names; a hypothesis that named nothing, e.g. ``precision`` or ``gravity``, names
  nothing still); or
* it was unexplained and stays unexplained, deviating in the same joints or a subset of them (the
  localization).

A candidate that phasescrew cannot load, on which the implementation raises or refuses the robot, or whose
quantity passes, is refused with that reason; so is one on which the loader warns of something it did not
warn of on the original (an inertia that breaks the triangle inequality, an axis that is not a unit vector:
:func:`warning_kinds`), so that a reduced file is as physical as the one it came from. What the
implementation prints at the C level (PyBullet's importer warnings) is captured, kept with the outcome,
never shown.
"""

from __future__ import annotations

import hashlib
import re
import time
import warnings
from dataclasses import dataclass, field
from typing import Any

from ..errors import PhasescrewError, URDFWarning
from ..compare import run_comparison
from ..compare.validate import report_of
from ..report.result import Report, Status
from ..report.shown import UNEXPLAINED, shown
from ..model.load import load_urdf
from ..model.record import Chain
from ..reference import captured_output

__all__ = ["Signature", "Outcome", "Checker", "shown_entry", "Refusal", "warning_kinds"]


def warning_kinds(diagnostics) -> frozenset:
    """The loader's warnings without their places, names and numbers: what kind of thing each one says."""
    out = set()
    for msg in diagnostics:
        text = re.sub(r"^[^<]*", "", str(msg))             # the file and line before the element
        text = re.sub(r"'[^']*'", "''", text)
        out.add(re.sub(r"[-+]?\d[\d.]*(e[-+]?\d+)?", "#", text))
    return frozenset(out)


def shown_entry(entries) -> dict | None:
    """The entry behind what every renderer shows of a diagnosis (:func:`phasescrew.report.shown.shown`): the first
    that explains, else the unexplained one (``None`` for a derivative's list, which has no such entry)."""
    s = shown(entries)
    if s is None:
        return None
    return next((e for e in entries or () if e.get("hypothesis") == s.hypothesis
                 and bool(e.get("explains")) == s.explains), None)


def _names(words: str) -> frozenset:
    """The names of :attr:`Shown.target` (``"a, b"``)."""
    return frozenset(n for n in words.split(", ") if n) if words else frozenset()


@dataclass(frozen=True)
class Signature:
    """What identifies a disagreement: the failing ``quantity``, the ``hypothesis`` shown for it (or
    ``"unexplained"``), the names it ``targets`` (for an unexplained one, the deviating joints), its evidence
    sentence and the quantity's largest error."""

    quantity: str
    hypothesis: str
    targets: frozenset
    evidence: str
    max_rel_error: float
    explains: bool

    def same_as(self, before: Signature) -> str | None:
        """``None`` when this is the disagreement ``before`` was; else why not, in words."""
        if self.hypothesis != before.hypothesis:
            return f"the diagnosis became {self.hypothesis}"
        if before.targets and not (self.targets and self.targets <= before.targets):
            return f"the diagnosis names {', '.join(sorted(self.targets)) or 'nothing'}"
        if not before.targets and self.targets:
            return f"the diagnosis names {', '.join(sorted(self.targets))}"
        return None

    def phrase(self) -> str:
        names = f" [{', '.join(sorted(self.targets))}]" if self.targets else ""
        return f"{self.hypothesis}{names}"


class Refusal(str):
    """Why a candidate was refused (a short reason, counted in the reduction's log)."""


@dataclass(frozen=True)
class Outcome:
    """The check of one candidate: ``signature`` when the quantity fails, ``refused`` (why it is not the same
    disagreement, ``None`` when it is), the ``report``, what the implementation ``printed``, ``seconds``."""

    refused: Refusal | None
    signature: Signature | None = None
    report: Report | None = None
    chain: Chain | None = None
    printed: str = ""
    seconds: float = 0.0

    @property
    def kept(self) -> bool:
        return self.refused is None


@dataclass
class Checker:
    """Runs the harness on candidate URDF texts with one implementation (memoised by text).

    ``quantity``: the disagreement's (``None`` until :meth:`baseline`: every failing quantity is diagnosed);
    ``quantities``: what is compared (the diagnosis needs the passing
    quantities too: they rule out the hypotheses that would break them); ``samples``, ``seed``,
    ``tolerance``: the comparison's. ``target``: the original's signature once known (:meth:`baseline`).
    """

    implementation: Any
    quantity: str | None
    quantities: tuple
    samples: int = 16
    seed: int = 0
    tolerance: float = 1e-9
    target: Signature | None = None
    warnings: frozenset | None = None
    checks: int = 0
    seconds: float = 0.0
    _memo: dict = field(default_factory=dict, repr=False)

    def run(self, text: str) -> Outcome:
        """The outcome of ``text`` (compared with :attr:`target` when set)."""
        key = hashlib.sha256(text.encode("utf-8")).hexdigest()
        if key in self._memo:
            return self._memo[key]
        t0 = time.perf_counter()
        out = self._run(text)
        out = Outcome(out.refused, out.signature, out.report, out.chain, out.printed, time.perf_counter() - t0)
        self.checks += 1
        self.seconds += out.seconds
        self._memo[key] = out
        return out

    def _run(self, text: str) -> Outcome:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", URDFWarning)
                chain = load_urdf(text)
        except (PhasescrewError, ValueError) as exc:
            return Outcome(Refusal(f"phasescrew cannot load it ({type(exc).__name__})"))
        if chain.dof == 0:
            return Outcome(Refusal("no moving joint left"))
        new = warning_kinds(chain.diagnostics) - (self.warnings or frozenset())
        if self.warnings is not None and new:
            return Outcome(Refusal("the loader warns: " + sorted(new)[0].split(": ")[-1][:60]), chain=chain)
        printed: list[str] = []
        try:
            with captured_output() as printed:
                run = run_comparison(chain, self.implementation, quantities=self.quantities, samples=self.samples,
                                     seed=self.seed, tolerance=self.tolerance)
                quick = report_of(run, self.implementation, diagnose=False)
                names = (self.quantity,) if self.quantity else self.quantities
                failing = any(quick.quantities[k].status is Status.FAILED for k in names)
                report = report_of(run, self.implementation) if failing else quick
        except PhasescrewError as exc:
            return Outcome(Refusal(f"the implementation refuses it ({type(exc).__name__})"), chain=chain,
                           printed="".join(printed))
        return self.judge(Outcome(None, None, report, chain, "".join(printed)))

    def signature(self, report: Report) -> Signature | Refusal:
        """The disagreement of :attr:`quantity` in ``report``, or why there is none."""
        assert self.quantity is not None
        result = report.quantities[self.quantity]
        if result.status is Status.ERROR:
            return Refusal("the implementation raises on it")
        if result.status is Status.SKIPPED:
            return Refusal(f"{self.quantity} is not compared")
        if result.status is not Status.FAILED:
            return Refusal(f"{self.quantity} agrees")
        said = shown(result.diagnosis)
        assert result.max_rel_error is not None         # a failed comparison has its error
        if said is None:
            return Signature(self.quantity, UNEXPLAINED, frozenset(), "not diagnosed", float(result.max_rel_error),
                             False)
        return Signature(self.quantity, said.hypothesis, _names(said.target), " ".join(said.sentence().split()),
                         float(result.max_rel_error), said.explains)

    def judge(self, out: Outcome) -> Outcome:
        """``out`` with its signature and verdict (against :attr:`target`), once :attr:`quantity` is known."""
        if out.report is None or not self.quantity:
            return out
        sig = self.signature(out.report)
        if isinstance(sig, Refusal):
            return Outcome(sig, None, out.report, out.chain, out.printed, out.seconds)
        refused = None if self.target is None else sig.same_as(self.target)
        return Outcome(Refusal(refused) if refused else None, sig, out.report, out.chain, out.printed, out.seconds)

    def baseline(self, text: str, quantity: str) -> Outcome:
        """Take the disagreement of ``quantity`` on ``text`` (the original, checked by :meth:`run` already or
        now) as the one every step must keep."""
        self.quantity = quantity
        key = hashlib.sha256(text.encode("utf-8")).hexdigest()
        out = self.judge(self._memo[key] if key in self._memo else self.run(text))
        if out.chain is not None:
            self.warnings = warning_kinds(out.chain.diagnostics)
        if out.signature is not None:
            self.target = out.signature
        self._memo = {key: out}
        return out
