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


def assert_matches_pinocchio(robot, implementation=None, *, settings=None, options=None, **keywords):
    """Assert that ``implementation`` agrees with Pinocchio on ``robot``; return the report.

    A thin pytest-friendly wrapper of :func:`phasescrew.validate`, with its signature (``settings``:
    a :class:`~phasescrew.compare.RunSettings`, ``options``: a :class:`~phasescrew.model.LoadOptions`, and
    the keywords of either: ``quantities``, ``tolerance``, ``samples`` (100 by default here), ``seed``,
    ``floating_base``, ``mimic``, ...): the same robot forms, implementation protocol and error measure (per
    state, the largest absolute deviation over the largest ``|ref|`` of the quantity over all states).
    ``quantities`` (API names) must all be provided by the implementation and checkable (a regular mass
    matrix for the four Hamiltonian ones); ``None`` checks every quantity it provides.
    Raises ``AssertionError`` naming each failing quantity, its largest
    relative error, the state where it occurs (``q``, ``v``, ``p``, ...),
    the largest deviating entry, ours against Pinocchio's, and the diagnosis
    every report shows (:func:`phasescrew.report.shown`).
    """
    from ..compare.protocol import ARGUMENTS
    from ..compare.validate import validate
    from ..report.render import tolerance_used
    from ..report.shown import cause_sentence
    from ..compare.settings import run_settings
    settings, options = run_settings(settings, options, keywords, defaults={"samples": 100})
    report = validate(robot, implementation, settings=settings, options=options)
    problems = []
    if settings.quantities is not None:
        for k in settings.quantities:
            e = report.quantities[k]
            if e.status == "skipped":
                problems.append(f"  {k}: not checked: {e.reason}")
    for k in report.failed:
        e = report.quantities[k]
        if e.status == "error":
            problems.append(f"  {k}: {e.reason}")
            continue
        w = e.worst_state
        assert w is not None                      # a failed quantity was compared: it has a worst state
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
            f"({settings.samples} states, seed {settings.seed}; error = max |ours - ref| per state / max |ref| over states, "
            f"joints {', '.join(report.robot['joint_names'])}):\n" + "\n".join(problems))
    return report

