"""The paper's equations, verdict by verdict: literal forms against Pinocchio (eqs. 20-71, A1-A15).

For every equation, every reading of its print (``form``) and every robot,
:func:`run_equations` evaluates the literal form of :mod:`phasescrew.paper.literal`
on random states and compares it with the reference: Pinocchio (RNEA, ABA,
CRBA, Coriolis matrix, energies, joint placements, world velocities and
inertias), or the engine where Pinocchio has no counterpart (the gravity
co-screw). The error is :func:`phasescrew.reference.relative_errors`: worst
absolute deviation over the components of one state divided by the largest
reference magnitude over all states (floored at the quantity's natural
scale, ``max|M|`` for torques, momenta and energies). Verdicts:

* ``holds`` -- worst relative error <= :data:`TOLERANCE` (1e-9);
* ``fails`` -- larger; the worst state is kept as counterexample (state,
  both values, denominator) and :func:`recheck` re-runs it;
* ``undefined`` -- the printed form cannot be evaluated (reason in ``note``).

Robots: the paper's two arms, five fixed-base arms of example-robot-data
(full-rank link inertias, unlike the paper's point masses; ``panda`` is a
tree: two finger joints hang off the wrist) and seeded random trees
(:func:`random_tree_urdf`).
"""

from __future__ import annotations

import time

import numpy as np

from ..reference.metrics import relative_errors
from . import literal as lit
from .checks import CHECKS, GAINS, NOT_EVALUATED, TOLERANCE, Check
from .robot_states import RobotStates
from .outcome import Verdict
from .robots import (
    ARMS,
    PAPER_ROBOTS,
    RANDOM_TREES,
    load_paper_robot,
    random_tree_urdf,
    robot_list,
)

__all__ = ["TOLERANCE", "ARMS", "PAPER_ROBOTS", "RANDOM_TREES", "GAINS", "Check", "CHECKS", "NOT_EVALUATED",
           "random_tree_urdf", "load_paper_robot", "robot_list", "RobotStates", "evaluate", "run_equations",
           "recheck", "find_check", "split_form"]


def find_check(eq: str, form: str) -> Check:
    for c in CHECKS:
        if c.eq == eq and c.form == form:
            return c
    raise LookupError(f"no check for eq. {eq} form {form!r}")


def _tolist(x):
    return np.asarray(x, dtype=float).tolist()


def split_form(form: str) -> dict:
    """``{"form", "reading", "variant"}`` of a check's form string.

    ``form`` is exactly ``"as printed"`` or ``"corrected"``; ``reading`` names which
    reading of an ambiguous print was evaluated (``None`` for the plain print);
    ``variant`` is the full string, unique per equation (the key of :func:`find_check`).
    """
    base = "corrected" if form.startswith("corrected") else "as printed"
    rest = form[len(base):].strip()
    reading = None
    if rest.startswith("(") and rest.endswith(")"):
        reading = rest[1:-1]
        reading = reading[len("reading: "):] if reading.startswith("reading: ") else reading
    elif rest:
        reading = rest
    return {"form": base, "reading": reading, "variant": form}


def evaluate(check: Check, ctx: RobotStates) -> dict:
    """One verdict row ``{"eq", "form", "reading", "variant", "robot", "max_rel_error", "verdict", "note",
    "counterexample"}`` (see :func:`split_form`)."""
    row = {"eq": check.eq, **split_form(check.form), "robot": ctx.chain.name, "max_rel_error": None,
           "verdict": None, "note": check.note, "counterexample": None}
    c = ctx.home() if check.home else ctx
    try:
        with np.errstate(all="ignore"):
            val, ref, floor = check.fn(c)
    except lit.Undefined as exc:
        row["verdict"] = Verdict.UNDEFINED
        row["note"] = f"{exc}. {check.note}"
        return row
    val = np.broadcast_to(np.asarray(val, dtype=float), np.shape(ref))
    errors, denom = relative_errors(val, ref, floor)
    worst = int(np.argmax(errors))
    mx = float(errors[worst])
    row["max_rel_error"] = mx if np.isfinite(mx) else float("inf")
    row["verdict"] = Verdict.HOLDS if mx <= TOLERANCE else Verdict.FAILS
    if row["verdict"] == Verdict.FAILS:
        row["counterexample"] = {
            "state_index": worst,
            "q": _tolist(c.q[worst]), "v": _tolist(c.v[worst]), "a": _tolist(c.a[worst]),
            "tau": _tolist(c.tau[worst]), "p": _tolist(c.p[worst]),
            "theta_d": _tolist(c.theta_d[worst]), "p_d": _tolist(c.p_d[worst]), "pdot_d": _tolist(c.pdot_d[worst]),
            "value": _tolist(val[worst]), "reference": _tolist(np.asarray(ref)[worst]),
            "denominator": float(denom), "rel_error": mx,
        }
    return row


def recheck(row: dict, seed: int = 0) -> tuple[float, dict]:
    """Re-run a ``fails`` row's counterexample: ``(relative error, {"value", "reference"})`` at that one state.

    The robot is reloaded by name, Pinocchio recomputed at the stored state,
    and the error divided by the stored denominator (the batch's reference scale).
    """
    ce = row["counterexample"]
    check = find_check(row["eq"], row.get("variant", row["form"]))
    chain = load_paper_robot(row["robot"], seed)
    arr = {k: np.asarray(ce[k], dtype=float)[None] for k in ("q", "v", "a", "tau", "theta_d", "p_d", "pdot_d")}
    ctx = RobotStates(chain, **arr)
    with np.errstate(all="ignore"):
        val, ref, _ = check.fn(ctx)
    val = np.broadcast_to(np.asarray(val, dtype=float), np.shape(ref))
    err = float(np.max(np.abs(val - ref)) / ce["denominator"])
    return err, {"value": val[0], "reference": np.asarray(ref)[0], "p": ctx.p[0]}


def run_equations(*, seed: int = 0, samples: int = 200, robots=None) -> dict:
    """Every check on every robot it applies to: ``{"equations", "robots", "not_evaluated", "seconds"}``."""
    t0 = time.perf_counter()
    names = robot_list() if robots is None else list(robots)
    rows, info = [], []
    for name in names:
        chain = load_paper_robot(name, seed)
        ctx = RobotStates.draw(chain, samples, seed)
        info.append({"name": name, "dof": chain.dof, "serial": chain.is_serial,
                     "source": "random_tree_urdf(index, seed)" if name.startswith("random_tree_") else
                     "random_free_tree_urdf(index, seed)" if name.startswith("random_free_tree_") else
                     str(chain.source), "urdf_sha256": chain.urdf_sha256,
                     "joint_types": sorted(set(chain.joint_types)),
                     "point_masses": bool(np.any(np.linalg.matrix_rank(chain.home_inertias) < 6))})
        for check in CHECKS:
            if check.robots(chain):
                rows.append(evaluate(check, ctx))
    return {"equations": rows, "robots": info, "not_evaluated": dict(NOT_EVALUATED),
            "tolerance": TOLERANCE, "samples": samples, "seed": seed, "gains": dict(GAINS),
            "seconds": time.perf_counter() - t0}
