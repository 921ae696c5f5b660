"""Delta debugging over a URDF: the smallest file on which the same disagreement persists.

:func:`reduce_robot` checks the robot as given (its *baseline*: the failing quantity and the diagnosis shown
for it, :class:`~.check.Signature`), then runs the passes of :mod:`.edits` in order, again while one of them
changes the file. Each pass is a ``ddmin`` over its candidates (Zeller and Hildebrandt, 2002): all of them
at once, then halves, quarters, ... down to single edits; a group is kept when the harness finds the same
disagreement on the edited file (:class:`~.check.Checker`), and every kept group is one step of the log.
Links are removed level by level from the root (hierarchical delta debugging, Misherghi and Su, 2006).

Deterministic for a seed: the seed draws the comparison's states; the candidates are tried in document order,
so the same file, implementation and seed give the same steps and the same reduced file. Bounded in time:
no check starts after ``max_seconds`` (the one under way finishes); the reduction then stops with the last
file kept, and says so (``stopped``).
"""

from __future__ import annotations

import math
import time
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..errors import InvalidInputError, URDFWarning
from ..compare import implementation_label, provided
from ..report.result import Status
from ..model.registry import resolve_robot
from ..reference.quantities import DERIVATIVE_NAMES, NAMES
from .check import Checker, Outcome
from .document import Document
from .edits import PASSES, Edit, apply, candidates, ladder, numbers

__all__ = ["reduce_robot", "Reduction", "Step", "MAX_SECONDS", "SAMPLES", "NothingToReduce", "OtherDiagnosis"]

#: The default time bound of one reduction (seconds).
MAX_SECONDS = 300.0
#: States per check (the diagnosis uses them all; its default is 32).
SAMPLES = 16


class NothingToReduce(Exception):
    """The implementation agrees with Pinocchio on the quantity asked for (or on every quantity): a message."""


class OtherDiagnosis(InvalidInputError):
    """The robot's disagreement is not diagnosed as the hypothesis the caller expected (``expect``)."""


@dataclass(frozen=True)
class Step:
    """One kept group of edits: its pass, the edits, the file's size after it and when it was kept."""

    number: int
    pass_name: str
    edits: tuple
    links: int
    joints: int
    moving: int
    size: int
    seconds: float

    def summary(self, shown: int = 3) -> str:
        words = [e.describe() for e in self.edits]
        more = f"; and {len(words) - shown} more" if len(words) > shown else ""
        return "; ".join(words[:shown]) + more


@dataclass(frozen=True)
class Reduction:
    """The result of :func:`reduce_robot`.

    ``before`` and ``after``: the harness's outcome on the original file (as read and re-written without
    comments) and on the reduced one, each with the :class:`~.check.Signature` of the disagreement;
    ``steps``: the kept groups in order; ``checks``: candidates checked; ``refusals``: why the others were
    refused, counted; ``stopped``: why the search ended early (``None`` when it reached a fixed point).
    """

    robot: str
    implementation: Any
    label: str
    quantity: str
    original: str
    text: str
    before: Outcome
    after: Outcome
    steps: tuple
    checks: int
    refusals: dict
    seconds: float
    stopped: str | None
    settings: dict = field(default_factory=dict)

    @property
    def counts(self) -> tuple[int, int, int]:
        """``(links, joints, moving joints)`` of the reduced file."""
        return Document(self.text).counts()

    @property
    def original_counts(self) -> tuple[int, int, int]:
        return Document(self.original).counts()


def _value_quantities(implementation, quantity: str | None) -> tuple:
    names = provided(implementation)
    chosen = tuple(k for k in NAMES if k in names)
    if quantity is not None and quantity in DERIVATIVE_NAMES:
        chosen += (quantity,)
    return chosen


class _Search:
    def __init__(self, checker: Checker, doc: Document, deadline: float, t0: float, on_check) -> None:
        self.checker, self.doc, self.deadline, self.t0 = checker, doc, deadline, t0
        self.on_check = on_check
        self.steps: list[Step] = []
        self.refusals: Counter = Counter()
        self.stopped: str | None = None
        self.pass_name = ""
        self.visited = {doc.text()}          # every file kept so far: never gone back to (no cycle)

    def out_of_time(self) -> bool:
        if self.stopped is None and time.perf_counter() >= self.deadline:
            self.stopped = (f"the time limit ({self.deadline - self.t0:.0f} s) was reached in the {self.pass_name} "
                            "pass; the file is the last one that kept the disagreement")
        return self.stopped is not None

    def _try(self, edits) -> bool:
        cand = self.doc.copy()
        apply(cand, edits)
        text = cand.text()
        if text == self.doc.text():
            return True                                   # nothing left to do for these edits
        if text in self.visited:
            self.refusals["it is a file kept before (no cycle)"] += 1
            return False
        out = self.checker.run(text)
        if self.on_check is not None:
            self.on_check(self.pass_name, self.checker.checks, len(self.steps), self.doc.counts())
        if not out.kept:
            self.refusals[str(out.refused)] += 1
            return False
        self.doc = cand
        self.visited.add(text)
        links, joints, moving = cand.counts()
        self.steps.append(Step(len(self.steps) + 1, self.pass_name, tuple(edits), links, joints, moving,
                               len(text.encode("utf-8")), time.perf_counter() - self.t0))
        return True

    def ddmin(self, edits: list[Edit]) -> set:
        """Keep as many of ``edits`` as the disagreement allows; the kept ones (by position)."""
        remaining = list(range(len(edits)))
        kept: set = set()
        n = 1
        while remaining and not self.out_of_time():
            size = math.ceil(len(remaining) / n)
            chunks = [remaining[i:i + size] for i in range(0, len(remaining), size)]
            progress = False
            for chunk in chunks:
                if self.out_of_time():
                    break
                if self._try([edits[i] for i in chunk]):
                    kept.update(chunk)
                    remaining = [i for i in remaining if i not in chunk]
                    progress = True
            if not progress:
                if n >= len(remaining):
                    break
                n = min(2 * n, len(remaining))
            else:
                n = max(1, min(n, len(remaining)))
        return kept

    def run_pass(self, name: str) -> None:
        self.pass_name = name
        if name == "subtrees":
            level = 1
            while not self.out_of_time():
                edits = candidates(self.doc, name, level)
                if not edits and level > max((self.doc.depth(n) for n in self.doc.links()), default=0):
                    break
                self.ddmin(edits)
                level += 1
        elif name == "numbers":
            values = {(owner, f): ladder(value, kind) for owner, f, kind, value in numbers(self.doc)}
            done: set = set()
            for level in range(4):
                edits = [Edit("number", owner, f, v[level]) for (owner, f), v in values.items()
                         if (owner, f) not in done and level < len(v)]
                kept = self.ddmin(edits)
                done.update((edits[i].target, edits[i].field) for i in kept)
                if self.out_of_time():
                    break
        else:
            self.ddmin(candidates(self.doc, name))


def reduce_robot(robot, implementation, *, quantity: str | None = None, samples: int = SAMPLES, seed: int = 0,
                 tolerance: float = 1e-9, max_seconds: float = MAX_SECONDS,
                 on_check: Callable | None = None, among: tuple | None = None,
                 expect: str | None = None) -> Reduction:
    """Reduce ``robot`` (a name, a URDF path or text, a Chain) to a small URDF on which ``implementation``
    disagrees with Pinocchio in the same way.

    ``quantity``: the disagreement to keep (default: the first failing quantity in the registry's order);
    ``samples``, ``seed``, ``tolerance``: the comparison of every check; ``max_seconds``: the time bound;
    ``on_check(pass, checks, steps, (links, joints, moving))`` after each check (a progress bar); ``among``: the
    quantities the default may be chosen from (those a reproducer script can compute); ``expect``: the
    hypothesis the diagnosis must show on the original (:class:`OtherDiagnosis` when it does not). Raises
    :class:`NothingToReduce` when the quantity (or every quantity) agrees, :class:`InvalidInputError` when it
    is not a disagreement of values (the implementation raised, or does not give it).
    """
    t0 = time.perf_counter()
    if not (max_seconds > 0 and math.isfinite(max_seconds)):
        raise InvalidInputError(f"max_seconds must be a positive number of seconds, got {max_seconds}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        chain = resolve_robot(robot)
    if chain.dof == 0:
        raise InvalidInputError(f"robot {chain.name!r} has no moving joint: nothing to reduce")
    if chain.floating_base or any(m >= 0 for m in chain.mimic_master):
        raise InvalidInputError(f"robot {chain.name!r}: phasescrew reduce works on the fixed-base model with "
                                "independent joints (load it without floating_base and mimic)")
    if quantity is not None and quantity not in NAMES + DERIVATIVE_NAMES:
        raise InvalidInputError(f"unknown quantity {quantity!r}")
    label = implementation_label(implementation)
    quantities = _value_quantities(implementation, quantity)
    if quantity is not None and quantity not in quantities:
        raise InvalidInputError(f"{label} does not give {quantity}: nothing to compare")
    original = Document(chain.urdf_text).text()
    checker = Checker(implementation, quantity, quantities, samples, seed, tolerance)
    first = checker.run(original)
    if first.report is None:
        raise InvalidInputError(f"robot {chain.name!r}: {first.refused}")
    results = first.report.quantities
    if quantity is None:
        failing = [k for k in quantities if results[k].status is Status.FAILED and (among is None or k in among)]
        if not failing:
            if any(results[k].status is Status.FAILED for k in quantities):
                raise InvalidInputError(f"{label} disagrees on {chain.name} only in quantities a reproducer script "
                                        f"cannot compute ({', '.join(k for k in quantities if results[k].status is Status.FAILED)})")
            worst, err = first.report.worst(quantities)
            raise NothingToReduce(f"{label} agrees with Pinocchio on {chain.name} (every quantity it gives, "
                                  f"{samples} states, seed {seed}; largest error {err:.1e} in {worst}, tolerance "
                                  f"{tolerance:g}): nothing to reduce")
        quantity = failing[0]
    r = results[quantity]
    if r.status is Status.PASSED:
        raise NothingToReduce(f"{label} agrees with Pinocchio on {quantity} of {chain.name} (largest error "
                              f"{r.max_rel_error:.1e}, tolerance {tolerance:g}, {samples} states, seed {seed}): "
                              "nothing to reduce")
    if r.status is not Status.FAILED:
        raise InvalidInputError(f"{quantity} of {chain.name}: {r.status.value} ({r.reason}); phasescrew reduce "
                                "reduces a disagreement of values")
    before = checker.baseline(original, quantity)
    if expect is not None and (before.signature is None or before.signature.hypothesis != expect):
        shown = before.signature.phrase() if before.signature is not None else str(before.refused)
        raise OtherDiagnosis(f"{quantity} of {chain.name} on {samples} states: the diagnosis shown is {shown}, "
                             f"not {expect}")
    search = _Search(checker, Document(original), t0 + float(max_seconds), t0, on_check)
    changed = True
    while changed and not search.out_of_time():
        start = search.doc.text()
        for name in PASSES:
            search.run_pass(name)
            if search.out_of_time():
                break
        changed = search.doc.text() != start
    text = search.doc.text()
    after = checker.run(text)
    return Reduction(chain.name, implementation, label, quantity, original, text, before, after, tuple(search.steps),
                     checker.checks, dict(search.refusals), time.perf_counter() - t0, search.stopped,
                     {"samples": samples, "seed": seed, "tolerance": tolerance, "max_seconds": float(max_seconds),
                      "quantities": list(quantities)})
