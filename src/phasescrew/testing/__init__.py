"""Public test helpers for phasescrew and for other projects' CI (no hypothesis needed to import it).

* :func:`assert_matches_pinocchio` -- assert that an implementation of the API agrees with Pinocchio on a
  robot (the protocol of :mod:`phasescrew.compare.protocol`);
* :mod:`phasescrew.testing.strategies` -- hypothesis strategies of random URDF trees, chains and states
  (the ``test`` extra);
* :mod:`phasescrew.testing.plugin` -- the pytest plugin (entry point ``phasescrew``): ``pytest
  --phasescrew-implementation MODULE[:CLASS]`` adds one test per robot and quantity.
"""

from __future__ import annotations

import numpy as np

__all__ = ["assert_matches_pinocchio"]

_STRATEGIES = ("urdf_trees", "chains", "states", "ALL_JOINT_TYPES")


def __getattr__(name: str):
    """``from phasescrew.testing import chains`` (the older spelling) still works: the strategies are imported
    from :mod:`phasescrew.testing.strategies` when first asked for (that import needs hypothesis)."""
    if name in _STRATEGIES:
        from . import strategies
        return getattr(strategies, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def assert_matches_pinocchio(robot, implementation=None, quantities=None, tolerance: float = 1e-9, *,
                             samples: int = 100, seed: int = 0, floating_base: bool = False, mimic: bool = False):
    """Assert that ``implementation`` agrees with Pinocchio on ``robot``; return the report.

    A thin pytest-friendly wrapper of :func:`phasescrew.validate` (same
    robot forms, implementation protocol and error measure: per state, the
    largest absolute deviation over the largest ``|ref|`` of the quantity
    over all states). ``quantities`` (API names) must all be provided by the
    implementation and checkable (a regular mass matrix for the four
    Hamiltonian ones); ``None`` checks every quantity it provides.
    ``floating_base`` and ``mimic`` are :func:`phasescrew.validate`'s.
    Raises ``AssertionError`` naming each failing quantity, its largest
    relative error, the state where it occurs (``q``, ``v``, ``p``, ...),
    the largest deviating entry, ours against Pinocchio's, and the diagnosis
    every report shows (:func:`phasescrew.report.shown`).
    """
    from ..compare.protocol import ARGUMENTS
    from ..compare.validate import validate
    from ..report.render import tolerance_used
    from ..report.shown import cause_sentence
    report = validate(robot, samples=samples, seed=seed, tolerance=tolerance, implementation=implementation,
                      quantities=quantities, floating_base=floating_base, mimic=mimic)
    problems = []
    if quantities is not None:
        for k in quantities:
            e = report.quantities[k]
            if e.status == "skipped":
                problems.append(f"  {k}: not checked: {e.reason}")
    for k in report.failed:
        e = report.quantities[k]
        if e.status == "error":
            problems.append(f"  {k}: {e.reason}")
            continue
        w = e.worst_state
        ours, ref = np.asarray(w.ours, dtype=float), np.asarray(w.ref, dtype=float)
        dev = np.abs(ours - ref)
        at = np.unravel_index(int(np.argmax(np.where(np.isnan(dev), np.inf, dev))), dev.shape) if dev.ndim else ()
        where = f"[{', '.join(str(int(i)) for i in at)}]" if at else ""
        inputs = ", ".join(f"{a}={list(w.inputs[a])}" for a in ARGUMENTS[k])
        said = cause_sentence(e.diagnosis)
        problems.append(
            f"  {k}: max relative error {e.max_rel_error:.3e} > {tolerance_used(report, k):.1e} "
            f"(median {e.median_rel_error:.1e}) at state {w.index}: {k}{where} = {float(ours[at]):.17g}, "
            f"Pinocchio {float(ref[at]):.17g}; {inputs}" + (f"\n    diagnosis: {said}" if said else ""))
    if problems:
        raise AssertionError(
            f"robot {report.name!r}: {report.settings['implementation']} differs from Pinocchio "
            f"({samples} states, seed {seed}; error = max |ours - ref| per state / max |ref| over states, "
            f"joints {', '.join(report.robot['joint_names'])}):\n" + "\n".join(problems))
    return report

