"""What one quantity's chunks of a comparison run leave behind (:class:`Tally`), and the error measure of one batch.

A comparison (:func:`~.comparison.run_comparison`) keeps, per compared quantity, the per-state deviations
``max |ours - ref|`` (divided by the common denominator only at the end, so that the results do not depend on
the chunk size, bit for bit), ``max |ref|``, the non-finite states and the candidates for the worst state. Each
chunk fills a tally of its own (:mod:`.chunks`, in this process or in a worker) that the run's tally merges in
chunk order (:meth:`Tally.merge`): the merge leaves what adding the chunk to the run's tally would.
:func:`compare_values` is the same measure on one batch of values that do not come from a run (frozen ones,
:mod:`phasescrew.corpus`).
"""

from __future__ import annotations

import math

import numpy as np

from .._text import states_text
from ..contract.quantities import STATE_ARRAYS
from ..reference.metrics import natural_floor, summarize
from ..report.result import QuantityResult, Status, WorstState

__all__ = ["Tally", "compare_values"]

_EPS = float(np.finfo(float).eps)


class Tally:
    """What one quantity's chunks leave behind: per-state deviations, ``max|ref|``, non-finite states, the worst.

    ``Tally(samples)`` is a run's tally (states ``0 .. samples - 1``); ``Tally(n, offset=start)`` one chunk's,
    filled by :meth:`add` and merged into the run's by :meth:`merge`, in chunk order.
    """

    def __init__(self, samples: int, offset: int = 0) -> None:
        self.offset = int(offset)
        self.deviation = np.empty(samples)
        self.ref_max = 0.0
        self.bad: list[np.ndarray] = []
        self.dev_max = -math.inf
        self.candidates: list[tuple[float, int, dict, np.ndarray, np.ndarray]] = []   # (dev, index, inputs, ours, ref)
        self.first_bad: tuple | None = None
        self.ref_nan = False
        self.first_nonzero: int | None = None     # the index of the first state with a non-zero deviation
        self.extra: dict[int, tuple] = {}     # state 0 and the first state with a non-zero deviation

    def add(self, start: int, ours: np.ndarray, ref: np.ndarray, inputs: dict, kept: tuple | None = None) -> None:
        """One chunk; ``kept``: the values to record for the worst state instead of ``(ours, ref)`` (a pose's part)."""
        n = ours.shape[0]
        o, r = ours.reshape(n, -1), np.asarray(ref, dtype=float).reshape(n, -1)
        if kept is not None:
            ours, ref = kept
        diff = np.abs(o - r)
        diff = np.where(np.isnan(diff), np.inf, diff)       # a NaN never passes (the error measure's rule)
        dev = np.max(diff, axis=1) if diff.shape[1] else np.zeros(n)
        self.deviation[start - self.offset:start - self.offset + n] = dev
        if r.size:
            top_ref = float(np.max(np.abs(r)))
            self.ref_nan |= math.isnan(top_ref)
            self.ref_max = max(self.ref_max, top_ref) if not math.isnan(top_ref) else self.ref_max
        record = lambda i: (float(dev[i]), start + int(i), {a: inputs[a][i].copy() for a in STATE_ARRAYS},  # noqa: E731
                            ours[i].copy(), np.array(ref[i], dtype=float))
        if start == 0 and n:
            self.extra[0] = record(0)
        nonzero = np.flatnonzero(dev != 0.0)
        if nonzero.size and self.first_nonzero is None:          # the worst when the denominator is 0
            self.first_nonzero = start + int(nonzero[0])
            self.extra[self.first_nonzero] = record(int(nonzero[0]))
        bad = ~np.isfinite(o).all(axis=1)
        if bad.any():
            idx = np.flatnonzero(bad) + start
            self.bad.append(idx)
            if self.first_bad is None:
                i = int(idx[0]) - start
                self.first_bad = (int(idx[0]), {a: inputs[a][i].copy() for a in STATE_ARRAYS}, ours[i].copy(),
                                  np.array(ref[i], dtype=float))
        # Keep the states that can be the first largest error once divided by the common denominator:
        # within a few ulps of the largest deviation so far, one state per distinct value.
        top = float(np.max(dev)) if n else -math.inf
        self._keep(top, [record(int(j)) for j in self._distinct(dev, top)])

    def _distinct(self, dev: np.ndarray, top: float) -> list[int]:
        """Indices (in order) of the first state of each distinct deviation that can join the candidates."""
        if not (top >= self.dev_max * (1 - 8 * _EPS) or math.isnan(top)):
            return []
        floor = max(self.dev_max, top) * (1 - 8 * _EPS)
        seen = {c[0] for c in self.candidates if c[0] >= floor}
        out = []
        for j in np.flatnonzero(dev >= floor):
            d = float(dev[j])
            if d not in seen:
                seen.add(d)
                out.append(int(j))
        return out

    def _keep(self, top: float, records: list) -> None:
        """``records`` (index order, one per distinct deviation) offered to the candidates after a chunk of
        largest deviation ``top``: the candidates left are those within a few ulps of the largest so far."""
        if not (top >= self.dev_max * (1 - 8 * _EPS) or math.isnan(top)):
            return
        self.dev_max = max(self.dev_max, top)
        floor = self.dev_max * (1 - 8 * _EPS)
        self.candidates = [c for c in self.candidates if c[0] >= floor]
        seen = {c[0] for c in self.candidates}
        for c in records:
            if c[0] >= floor and c[0] not in seen:
                seen.add(c[0])
                self.candidates.append(c)

    def merge(self, part: Tally) -> None:
        """Add a chunk's own tally (``Tally(n, offset=start)`` after its :meth:`add`), in chunk order."""
        n = part.deviation.shape[0]
        self.deviation[part.offset - self.offset:part.offset - self.offset + n] = part.deviation
        self.ref_nan |= part.ref_nan
        self.ref_max = max(self.ref_max, part.ref_max)
        self.extra.update({i: r for i, r in part.extra.items() if i == 0})
        if self.first_nonzero is None and part.first_nonzero is not None:
            self.first_nonzero = part.first_nonzero
            self.extra[part.first_nonzero] = part.extra[part.first_nonzero]
        self.bad.extend(part.bad)
        if self.first_bad is None:
            self.first_bad = part.first_bad
        self._keep(part.dev_max, part.candidates)

    def finish(self, name: str, mass_scale: float, tolerance: float, samples: int) -> tuple[QuantityResult,
                                                                                           np.ndarray]:
        # max(max|ref|, floor), NaN when some reference value is NaN (as the error measure computes it at once)
        denom = math.nan if self.ref_nan else max(self.ref_max, natural_floor(name, mass_scale))
        dev = self.deviation
        if denom == 0.0:
            err = np.where(dev == 0.0, 0.0, np.inf)
        else:
            err = dev / denom
        with np.errstate(invalid="ignore"):          # percentiles of inf errors (NaN output) are nan
            s = summarize(err, tolerance)
        bad = np.concatenate(self.bad) if self.bad else np.empty(0, dtype=int)
        non_finite = int(bad.size)
        if non_finite:
            assert self.first_bad is not None       # set with the first non-finite state
            w, inputs, ours, ref = self.first_bad
        else:
            w = s["worst_index"]
            kept = {c[1]: c for c in self.candidates} | self.extra
            if w not in kept:              # cannot happen: the largest error is among the states kept
                raise RuntimeError(f"internal error: the worst state {w} of {name} was not kept")
            _, _, inputs, ours, ref = kept[w]
        reason = None
        if non_finite:                       # which states, unless it is all of them
            which = f" ({states_text(bad)})" if non_finite < samples else ""
            reason = f"non-finite in {non_finite} of {samples} states{which}"
        passed = s["passed"] and non_finite == 0
        vacuous = bool(passed and self.ref_max == 0.0 and not self.ref_nan and not np.any(dev))   # 0 vs 0 everywhere
        return QuantityResult(Status.PASSED if passed else Status.FAILED, reason=reason,
                              max_rel_error=s["max_rel_error"], median_rel_error=s["median_rel_error"],
                              p99_rel_error=s["p99_rel_error"], scale=denom,
                              worst_state=WorstState(int(w), inputs, ours, ref), non_finite_states=non_finite,
                              vacuous=vacuous), err

    def over(self, start: int, n: int, name: str, tolerance: float, mass_scale: float) -> np.ndarray:
        """The states ``start .. start + n - 1`` whose deviation may exceed the tolerance at the scale this tally
        has seen (``max|ref|`` so far, the floor of ``mass_scale``; the final scale is no smaller): their indices
        within the chunk."""
        dev = self.deviation[start - self.offset:start - self.offset + n]
        scale = max(self.ref_max, natural_floor(name, mass_scale))
        return np.flatnonzero(np.isfinite(dev) & (dev > tolerance * scale))


def compare_values(name: str, ours, ref, inputs: dict, mass_scale: float,
                   tolerance: float) -> tuple[QuantityResult, np.ndarray]:
    """One quantity's result on one batch of states, with the error measure of every comparison run.

    For reference values that do not come from a run (frozen ones, :mod:`phasescrew.corpus`): ``ours`` and
    ``ref`` are ``(B, ...)`` arrays on the states ``inputs`` (``q, v, a, tau, p``), ``mass_scale`` is
    ``max|M_ref|`` (the floors of the denominators). Returns the result and the per-state errors ``(B,)``.
    """
    ours = np.asarray(ours, dtype=float)
    n = int(ours.shape[0])
    tally = Tally(n)
    tally.add(0, ours, ref, inputs)
    return tally.finish(name, mass_scale, tolerance, n)
