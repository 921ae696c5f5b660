"""The search: evaluate the catalogue's candidates on the reference, rank them, combine the best.

For one robot: the implementation's values ``ours`` and the reference's
``ref`` on a set of states, the failing and the passing quantities. Each
candidate's prediction (:mod:`.predict`) is compared with ``ours`` for every
quantity the implementation gave, with the error measure of the reports
(``max |ours - predicted| / D``, ``D`` the validation's denominator):

* it **reconciles** a quantity when that residual is within the tolerance
  (for ``precision``: from :data:`~.localize.FLOAT32_FLOOR` to the band
  the implementation's dtype allows for that quantity, the verdict's band:
  :func:`phasescrew.reference.precision.precision_band` for the recursions,
  ``SearchContext.bands``, and for a quantity that solves with ``M`` every
  state within the tolerance plus its own bound, ``SearchContext.state_bands``
  (:func:`~.api.precision_bands`), and the localization found no sign,
  scale or offset pattern in it, nor in a failing quantity the candidate
  leaves: rounding is the whole implementation's, not one quantity's);
* it **contradicts** a passing quantity when it would make it fail.

Ranking, for each failing quantity: first the candidates that reconcile it,
then by how many of the robot's failing quantities each reconciles together
minus how many passing ones it contradicts (a flipped gravity and a reversed
motion subspace both negate ``g``, only one also explains ``tau``), then by
the residual -- except that among the candidates that reconcile a quantity
the residuals are rounding noise, and the simpler comes first
(:attr:`Evaluated.simplicity`: fewer parts, evidence besides the outputs --
a loader warning, the peer's message, its known behaviour -- no exception
for the Jacobian, fewer fitted parameters, fewer names).

Physically admissible fits only: a candidate whose fitted value is out of
its physical range (a negative armature or mass, a gravity of no standard
magnitude, a negative principal moment) may reconcile a quantity but never
*explains* it (:meth:`Evaluated.explains`); it is listed as a closest
reading, and a search never stops on it.

Combinations: when no single candidate reconciles every failing quantity,
a greedy forward search: each of the :data:`BASES` best singles is paired
with every other single that helps (reduces an error or reconciles a
quantity), then each of the :data:`BASES` best pairs is extended by one
more, up to :data:`MAX_PARTS` parts and :data:`MAX_COMBINATIONS`
evaluations; the search stops at the first set that reconciles every failing
quantity, at the time budget, or at the bound -- and says which.

The Jacobian: when a candidate's only contradiction is the space Jacobian
(it agrees as written), the candidate is kept as "in the dynamics only": the
implementation computes its Jacobian on another path than its dynamics
(Robotics Toolbox's ``jacob0`` reads the file right while its ``rne`` does
not).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..model.record import Chain
from .candidate import Candidate, combine
from .catalogue import candidates
from .localize import FLOAT32_BAND, FLOAT32_FLOOR
from .predict import Armature, EnergyOffset, ReferencePredictor, free_coordinates
from .readings import FIT_RTOL_ARMATURE
from .variants import Layout, variant_chain

__all__ = ["SearchContext", "Evaluated", "run_search", "predictor", "BASES", "MAX_COMBINATIONS", "MAX_PARTS"]

#: The best sets of each size that the combination search extends by one more hypothesis.
BASES = 3
#: Readings naming several joints or links ("every link's ...") may help only together: the :data:`BASES` that
#: reduce the errors most are also paired with up to this many others of them.
WIDE = 80
#: At most this many combinations are evaluated ...
MAX_COMBINATIONS = 600
#: ... of at most this many candidates each.
MAX_PARTS = 3
#: Localization patterns that are not rounding: ``precision`` never reconciles them.
STRUCTURED = ("sign", "scale", "offset", "entries_negated")
#: The kinematic quantity, often computed on another path than the dynamics (see :func:`evaluate`).
KINEMATICS = "space_jacobian"


@dataclass
class SearchContext:
    """Everything the search needs about one robot, the implementation's values and the reference's."""

    chain: Chain
    inputs: dict                 # q, v, a, tau, p: (B, dof)
    ours: dict                   # name -> (B, ...) the implementation's values (finite or not)
    ref: dict                    # name -> (B, ...) Pinocchio's values at the same states
    scale: dict                  # name -> the error measure's denominator D
    failing: tuple
    passing: tuple
    tolerance: float
    patterns: dict = field(default_factory=dict)     # failing quantity -> the localization's pattern
    deviating: tuple = ()
    deepest: str | None = None
    layout: Layout | None = None
    base: ReferencePredictor | None = None
    pinocchio_order: tuple = ()
    sign_estimate: np.ndarray | None = None
    sign_estimate_relative: bool = False
    perm_estimate: tuple | None = None
    gravity_estimate: float | None = None
    energy_offset: float | None = None
    home_energy: float | None = None
    armature_estimate: np.ndarray | None = None
    bands: dict = field(default_factory=dict)        # quantity -> the precision band of ``dtype`` (``precision``)
    state_bands: dict = field(default_factory=dict)  # solve quantity -> per state, the verdict's limit at ``dtype``
    dtype: str = "float32"                           # the precision the ``precision`` hypothesis names
    extended: dict = field(default_factory=dict)     # quantity -> "first"/"last": returned for nv + 6 coordinates
    priors: object = None        # :class:`~.evidence.Priors`: flagged links, the peer's messages and known behaviours

    @property
    def fit(self) -> dict:
        return {"ours": self.ours, "inputs": self.inputs}


@dataclass
class Evaluated:
    """One candidate's residual per quantity and what it reconciles and contradicts."""

    candidate: Candidate
    residuals: dict
    reconciled: tuple
    contradicted: tuple
    limit: float
    split: bool = False          # holds for the dynamics only, the Jacobian as written (see evaluate)

    @property
    def simplicity(self) -> tuple:
        """Ties between equally good candidates: fewer parts, evidence besides the outputs, no exception for the
        Jacobian, fewer fitted parameters, fewer names -- the simpler explanation first."""
        c = self.candidate
        return (c.size, not c.evidence, self.split, int(c.fitted), len(c.target), c.priority)

    @property
    def score(self) -> int:
        return len(self.reconciled) - len(self.contradicted)

    def explains(self, name: str) -> bool:
        """Reconciles ``name``, contradicts no passing quantity, and every fitted value is physical."""
        return name in self.reconciled and not self.contradicted and self.candidate.admissible

    def improvement(self, ctx: SearchContext) -> float:
        """Sum over the failing quantities of ``log10(error / residual)``, each clipped at 0 and at 16."""
        total = 0.0
        for n in ctx.failing:
            e0, r = _error0(ctx, n), self.residuals.get(n, math.inf)
            if math.isfinite(e0) and e0 > 0 and r < e0:
                total += min(16.0, math.log10(e0 / max(r, 1e-300)))
        return total


def _residual(ours, pred, scale: float) -> float:
    if pred is None:
        return math.inf
    ours = np.asarray(ours, dtype=float)
    pred = np.asarray(pred, dtype=float)
    if ours.shape != pred.shape:
        return math.inf
    d = np.abs(ours - pred)
    d = np.where(np.isnan(d), np.inf, d)
    m = float(np.max(d)) if d.size else 0.0
    return m / scale if scale > 0 else (0.0 if m == 0 else math.inf)


def _states_within(ctx: SearchContext, name: str, pred) -> bool:
    """Every state's residual of a solve quantity within its own limit (``ctx.state_bands``: the tolerance plus
    that state's bound, the verdict's per-state rule)."""
    limit = ctx.state_bands[name]
    if pred is None or np.shape(pred) != np.shape(ctx.ours[name]) or np.shape(pred)[0] != limit.shape[0]:
        return False
    d = np.abs(np.asarray(ctx.ours[name], dtype=float) - np.asarray(pred, dtype=float)).reshape(limit.shape[0], -1)
    d = np.where(np.isnan(d), np.inf, d)
    per = np.max(d, axis=1) if d.shape[1] else np.zeros(limit.shape[0])
    D = ctx.scale[name]
    return bool(np.all(per <= limit * D)) if D > 0 else bool(np.all(per == 0))


def _error0(ctx: SearchContext, name: str) -> float:
    return _residual(ctx.ours[name], ctx.ref[name], ctx.scale[name])


# --------------------------------------------------------------------------- estimates for the proposals

def prepare(ctx: SearchContext, localization: dict) -> None:
    """Fill the context's layout, base predictor and the estimates the proposals use."""
    chain = ctx.chain
    ctx.layout = Layout.of(chain)
    ctx.base = ReferencePredictor(chain, chain, seed=(ctx.inputs, ctx.ref))
    dev: list[str] = []
    deepest = None
    for name in ctx.failing:
        loc = localization.get(name)
        if loc and loc["deviating"]:
            dev.extend(d for d in loc["deviating"] if d not in dev)
            if deepest is None and len(loc["deviating"]) < len(loc["joint_errors"] or ()):
                deepest = loc["deepest_joint"]
    ctx.deviating, ctx.deepest = tuple(dev), deepest
    reference = ctx.base.reference
    ctx.pinocchio_order = tuple(list(reference.model.names)[1:])
    ours, ref = ctx.ours, ctx.ref
    # The coordinate maps act on the 1-DoF joints' coordinates only: a free base's 6 are kept (+1, in place).
    free = free_coordinates(chain)
    ones = np.flatnonzero(~free)
    if "gravity_torque" in ours and np.all(np.isfinite(ours["gravity_torque"])):
        og, rg = ours["gravity_torque"], ref["gravity_torque"]
        corr = np.sum(og * rg, axis=0)
        ctx.sign_estimate = np.where((corr < 0) & ~free, -1.0, 1.0)
        rr = float(np.sum(rg * rg))
        ctx.gravity_estimate = float(np.sum(og * rg) / rr) if rr > 0 else None
        ctx.perm_estimate = _embed(_match(og[:, ones], rg[:, ones]), ones, chain.dof)
    elif "mass_matrix" in ours and np.all(np.isfinite(ours["mass_matrix"])):
        s = _relative_signs(ours["mass_matrix"], ref["mass_matrix"])
        # anchored at coordinate 0: on a free base that is the free joint's, whose signs are kept
        ctx.sign_estimate, ctx.sign_estimate_relative = np.where(free, 1.0, s), not np.any(free)
        ctx.perm_estimate = _embed(_match(np.diagonal(ours["mass_matrix"], axis1=-2, axis2=-1)[:, ones],
                                          np.diagonal(ref["mass_matrix"], axis1=-2, axis2=-1)[:, ones]),
                                   ones, chain.dof)
    if ctx.gravity_estimate is None and "potential_energy" in ours:
        oe, re_ = ours["potential_energy"], ref["potential_energy"]
        rr = float(np.sum(re_ * re_))
        ctx.gravity_estimate = float(np.sum(oe * re_) / rr) if rr > 0 else None
    if {"potential_energy", "hamiltonian"} & set(ctx.failing):
        ctx.energy_offset = EnergyOffset.estimate(ctx.base, ctx.fit)
        home = reference.evaluate(reference.neutral()[None], quantities=("potential_energy",))
        ctx.home_energy = float(home["potential_energy"][0])
    if {"mass_matrix", "inverse_dynamics"} & set(ours):
        ctx.armature_estimate = Armature.estimate(ctx.base, ctx.fit, (~free).astype(float))


def _embed(sigma, ones, n: int) -> tuple | None:
    """A permutation of the coordinates ``ones`` (positions within them) as one of all ``n``, the others kept."""
    if sigma is None:
        return None
    out = list(range(n))
    for i, j in enumerate(sigma):
        out[int(ones[i])] = int(ones[j])
    return tuple(out)


def _relative_signs(Mo, Mr) -> np.ndarray:
    """Signs ``s`` with ``Mo ~ D Mr D`` (``s_0 = +1``), spread along the strongest correlations."""
    corr = np.sum(Mo * Mr, axis=0)
    n = corr.shape[0]
    s = np.zeros(n)
    s[0] = 1.0
    while np.any(s == 0):
        known = np.flatnonzero(s != 0)
        unknown = np.flatnonzero(s == 0)
        sub = np.abs(corr[np.ix_(known, unknown)])
        i, j = np.unravel_index(int(np.argmax(sub)), sub.shape)
        if sub[i, j] == 0:
            s[unknown] = 1.0
            break
        s[unknown[j]] = s[known[i]] * np.sign(corr[known[i], unknown[j]])
    return s


def _match(ours, ref) -> tuple | None:
    """The permutation ``sigma`` with ``ours[..., i] ~ ref[..., sigma[i]]`` (greedy on the largest deviation)."""
    n = ours.shape[-1]
    cost = np.max(np.abs(ours[..., :, None] - ref[..., None, :]), axis=0)
    sigma = [-1] * n
    used = set()
    for flat in np.argsort(cost, axis=None):
        i, j = divmod(int(flat), n)
        if sigma[i] < 0 and j not in used:
            sigma[i] = j
            used.add(j)
    return tuple(sigma) if sorted(sigma) == list(range(n)) else None


# --------------------------------------------------------------------------- evaluation

def predictor(ctx: SearchContext, cand: Candidate):
    """``(predict, candidate)``: the candidate's predictor, and the candidate made inadmissible when an armature it
    estimates on its own variant (a combination re-estimates it) is negative at some joint."""
    if cand.edits or cand.gravity is not None:
        variant = variant_chain(ctx.chain, cand.edits, cand.gravity)
        predict = ReferencePredictor(ctx.chain, variant, frames=ctx.inputs.get("frames"))
    else:
        assert ctx.base is not None            # prepare(ctx) made it
        predict = ctx.base
    for t in cand.transforms:
        if isinstance(t, Armature) and t.a is None:
            a = t.estimate(predict, ctx.fit, t.mask)
            t = Armature(a, t.mask)
            floor = FIT_RTOL_ARMATURE * max(ctx.scale.get("mass_matrix", 1.0), 1e-300)
            if a is not None and cand.admissible and np.any(a < -floor):
                cand = dataclasses.replace(cand, admissible=False, inadmissible=(
                    "a rotor inertia is never negative (estimated with the rest of the reading: "
                    + ", ".join(f"{a[i]:.4g}" for i in np.flatnonzero(a < -floor)) + " kg m^2)"))
        predict = t.wrap(predict, ctx.fit)
    return predict, cand


def evaluate(ctx: SearchContext, cand: Candidate) -> Evaluated | str:
    """The candidate's residuals, or why its variant could not be evaluated (the loader or Pinocchio refused it).

    The failing quantities first; the passing ones (what the candidate
    would contradict) only when it reconciles one of the failing: a
    candidate that reconciles nothing is ranked by how much it reduces the
    errors alone. ``precision`` reconciles an error within the float32 band
    only when the localization found no structure in it (no sign, scale or
    offset pattern: those are not rounding).
    """
    try:
        predict, cand = predictor(ctx, cand)
        pred = predict(ctx.inputs, ctx.failing)
    except Exception as exc:  # noqa: BLE001 - a variant the loader or Pinocchio refuses is a hypothesis that cannot hold
        return _refusal(cand, exc)
    single = "precision" in cand.hypothesis.split("+")
    band = {n: ctx.bands.get(n, FLOAT32_BAND) for n in ctx.failing + ctx.passing}
    limit = max([ctx.tolerance] + [band[n] for n in ctx.failing]) if single else ctx.tolerance
    res = {n: _residual(ctx.ours[n], pred.get(n), ctx.scale[n]) for n in ctx.failing}
    within = {n: _states_within(ctx, n, pred.get(n)) for n in ctx.failing if single and n in ctx.state_bands}

    # Float32 rounding is the whole implementation's: a failing quantity with a structured deviation (a constant
    # offset, a scale, ...) that the candidate leaves is evidence against it, for every quantity.
    blocked = single and any(ctx.patterns.get(n) in STRUCTURED and res[n] > ctx.tolerance for n in ctx.failing)

    free_added = "floating_base" in cand.hypothesis.split("+")

    def agrees(n: str, r: float) -> bool:
        if n in ctx.extended and not free_added:
            return False                 # returned for nv + 6 coordinates: only a free base added reconciles it
        near = within.get(n, False) if n in ctx.state_bands else r <= band[n]
        # A band of the whole scale or more (a solve at a state where M's conditioning leaves that dtype no
        # correct digit) admits any value: rounding is then no explanation of anything, only of what is known.
        informative = band[n] < 1.0
        return r <= ctx.tolerance or (single and not blocked and FLOAT32_FLOOR <= r and near and informative
                                      and ctx.patterns.get(n) not in STRUCTURED)
    reconciled = tuple(n for n in ctx.failing if agrees(n, res[n]))
    if not reconciled or not ctx.passing:
        return Evaluated(cand, res, reconciled, (), limit)
    try:
        more = predict(ctx.inputs, ctx.passing)
    except Exception as exc:  # noqa: BLE001 - as above
        return _refusal(cand, exc)
    res.update({n: _residual(ctx.ours[n], more.get(n), ctx.scale[n]) for n in ctx.passing})
    within.update({n: _states_within(ctx, n, more.get(n)) for n in ctx.passing if single and n in ctx.state_bands})
    contradicted = tuple(n for n in ctx.passing if not agrees(n, res[n]))
    if contradicted == (KINEMATICS,):
        # The Jacobian agrees as written while the dynamics follow the hypothesis: the implementation computes
        # its Jacobian on another path than its dynamics. Say so, and keep the Jacobian as written.
        res[KINEMATICS] = _error0(ctx, KINEMATICS)
        cand = dataclasses.replace(cand, phrase=cand.phrase + ", in the dynamics only (the implementation's "
                                   "Jacobian follows the file)")
        return Evaluated(cand, res, reconciled, (), limit, split=True)
    return Evaluated(cand, res, reconciled, contradicted, limit)


def _refusal(cand: Candidate, exc: Exception) -> str:
    return f"{cand.hypothesis} ({cand.phrase}): {type(exc).__name__}: {' '.join(str(exc).split())[:200]}"


def _rank_key(ev: Evaluated, ctx: SearchContext):
    return (-ev.score, -ev.improvement(ctx)) + ev.simplicity


def _complete(ev: Evaluated, ctx: SearchContext) -> bool:
    return len(ev.reconciled) == len(ctx.failing) and not ev.contradicted and ev.candidate.admissible


@dataclass
class SearchResult:
    evaluated: list = field(default_factory=list)
    singles_total: int = 0
    singles_tried: int = 0
    combinations_tried: int = 0
    explained_all: bool = False
    stopped: str | None = None        # why the search stopped short (time budget, bound), or None
    refused: list = field(default_factory=list)   # variants that could not be evaluated, with the reason
    seconds: float = 0.0


def _combine(ctx: SearchContext, done: list, out: SearchResult, deadline: float, time_budget: float) -> None:
    """Greedy forward search: the :data:`BASES` best sets so far, each extended by every single that helps; for
    pairs, also the best readings of several names with up to :data:`WIDE` others (module docstring)."""
    singles = sorted((ev for ev in done if ev.reconciled or ev.improvement(ctx) > 0), key=lambda ev: _rank_key(ev, ctx))
    if len(singles) < 2:
        out.stopped = (f"no single hypothesis reconciles every failing quantity, and {len(singles) or 'none'} "
                       f"{'reduces' if len(singles) == 1 else 'reduce'} an error: nothing to combine")
        return
    parts = [ev.candidate for ev in singles]
    # Readings that apply everywhere ("every link ...", several names) may help only together: pair them first.
    wide = [ev.candidate for ev in sorted((ev for ev in done if len(ev.candidate.target) > 1),
                                          key=lambda ev: (-ev.improvement(ctx), -len(ev.candidate.target)))]
    bases = [ev.candidate for ev in singles[:BASES]]
    seen = set()
    last = 0.0
    for _size in range(2, MAX_PARTS + 1):
        level = []
        pending = [(a, b) for a in wide[:BASES] for b in wide[:WIDE]] if _size == 2 else []
        pending += [(base, c) for base in bases for c in parts]
        for base, c in pending:
            members = base.parts or (base,)
            if any(c is m for m in members):
                continue
            key = frozenset(id(m) for m in members + (c,))
            if key in seen:
                continue
            seen.add(key)
            combo = combine(base, c)
            if combo is None:
                continue
            if out.combinations_tried >= MAX_COMBINATIONS:
                out.stopped = (f"bound reached: {MAX_COMBINATIONS} combinations (of up to {MAX_PARTS} hypotheses) "
                               "tried, none reconciles every failing quantity")
                return
            if time.perf_counter() + last > deadline:
                out.stopped = f"time budget of {time_budget:.3g} s spent after {out.combinations_tried} combinations"
                return
            t = time.perf_counter()
            ev = evaluate(ctx, combo)
            last = time.perf_counter() - t
            out.combinations_tried += 1
            if isinstance(ev, str):
                out.refused.append(ev)
                continue
            done.append(ev)
            level.append(ev)
            if _complete(ev, ctx):
                out.explained_all = True
                return
        if not level:
            break
        level.sort(key=lambda ev: _rank_key(ev, ctx))
        bases = [ev.candidate for ev in level[:BASES]]
    out.stopped = (f"no single hypothesis and no combination of up to {MAX_PARTS} ({out.combinations_tried} tried) "
                   "reconciles every failing quantity")


def run_search(ctx: SearchContext, *, time_budget: float) -> SearchResult:
    """Evaluate every single candidate (localized ones first), then bounded combinations (module docstring)."""
    t0 = time.perf_counter()
    deadline = t0 + float(time_budget)
    out = SearchResult()
    singles = candidates(ctx.chain, ctx.layout, ctx)
    out.singles_total = len(singles)
    done: list[Evaluated] = []
    last = 0.0
    for c in singles:
        if time.perf_counter() + last > deadline:
            out.stopped = (f"time budget of {time_budget:.3g} s spent after {out.singles_tried} of {len(singles)} "
                           "single hypotheses")
            break
        t = time.perf_counter()
        ev = evaluate(ctx, c)
        last = time.perf_counter() - t
        out.singles_tried += 1
        if isinstance(ev, str):
            out.refused.append(ev)
        else:
            done.append(ev)
    out.explained_all = any(_complete(ev, ctx) for ev in done)
    if not out.explained_all and out.stopped is None:
        _combine(ctx, done, out, deadline, time_budget)
    out.evaluated = done
    out.seconds = time.perf_counter() - t0
    return out
