"""The harness: check a dynamics implementation against Pinocchio on random states.

:func:`validate` draws ``samples`` states from ``seed``
(:func:`phasescrew.reference.draw_states`: ``q`` uniform in ``[-pi, pi]``,
``v, a, tau`` standard normal, ``(samples, dof)``), evaluates every quantity
the implementation provides (the protocol of :mod:`.protocol`) and
Pinocchio's value of it (:meth:`phasescrew.reference.PinocchioReference.evaluate`),
and summarises the error (:data:`phasescrew.reference.metrics.ERROR_MEASURE`) in a
:class:`~.result.Report`.
"""

from __future__ import annotations

import dataclasses
import math
import os
import platform
import re
import time
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._io import file_stem
from .._version import __version__
from ..errors import InvalidInputError, URDFError, URDFWarning
from ..model.chain import Chain
from ..model.registry import resolve_robot
from ..reference import loader_notes
from ..reference.pinocchio import PinocchioReference, pinocchio_version
from ..reference.precision import DEFAULT_DTYPE, agrees_at_precision, precision_band
from ..reference.quantities import NAMES
from .comparison import Comparison, checked_settings, extra_base, run_comparison
from .diagnose.api import diagnose_values, unsupported
from .diagnose.derivatives import diagnose_derivative
from .diagnose.evidence import known_behaviours
from .protocol import exception_text
from .result import Report, Status

__all__ = ["validate", "report_of", "DEFAULT_ROBOTS", "checked_settings", "load_robot_spec", "report_stems"]

#: fixed-base arms of example-robot-data (no humanoids, quadrupeds, hands or flying bases).
DEFAULT_ROBOTS = (
    "paper_1dof", "paper_2dof", "double_pendulum", "finger_edu", "kinova", "panda", "so100", "so101",
    "talos_left_arm", "ur3", "ur5", "ur10", "xarm7", "z1",
)


def _loader_notes(chain: Chain) -> list[str]:
    """What Pinocchio did with a file our loader warned about (``phasescrew.loader_notes``, if present)."""
    if not chain.diagnostics:
        return []
    try:
        return [str(n) for n in loader_notes.pinocchio_notes(chain.source, text=chain.urdf_text or None)]
    except Exception as exc:  # noqa: BLE001 - a note must never break a report
        return [f"could not tell what Pinocchio did with this file ({exception_text(exc)})"]


def validate(robot: Chain | str | os.PathLike, *, samples: int = 1000, seed: int = 0, tolerance: float = 1e-9,
             implementation: Any = None, strict: bool = False, quantities: Sequence[str] | None = None,
             isolate: bool = False, timeout: float | None = None, floating_base: bool = False, mimic: bool = False,
             diagnose: bool = True, derivative_samples: int | None = None, jobs: int = 1) -> Report:
    """Compare ``implementation`` with Pinocchio on ``samples`` random states of ``robot``.

    ``robot``: a :class:`~phasescrew.Chain`, a robot name, a URDF path or URDF
    text (see :func:`~phasescrew.model.registry.resolve_robot`; ``strict``,
    ``floating_base`` and ``mimic`` go to the loader: a free joint
    ``root_joint`` at the root, checked against Pinocchio's free-flyer model,
    and mimic joints coupled to their masters; the report's ``robot`` says
    which base and mimic model was validated). ``implementation``: anything following the protocol of
    :mod:`phasescrew.harness.protocol` (a module, an object, an object with
    ``prepare(chain)``, or a class constructed with the chain); ``None`` is
    phasescrew's engine (:mod:`phasescrew.engine`). ``quantities``: restrict
    the check to these API names (default: all that the implementation
    provides). The error measure is :data:`~phasescrew.reference.metrics.ERROR_MEASURE`;
    a quantity passes when its largest per-state error is ``<= tolerance``
    and every output is finite. The same arguments give the same ``robot``
    and ``quantities``, bit for bit. ``isolate``: run the implementation in a
    child process (:mod:`.isolate`; Pinocchio stays here), so that a crash or
    a hang becomes the ``error`` of the quantity it happened in; ``timeout``
    (seconds for the whole robot, isolated runs only) ends a hang.

    ``diagnose`` (default on): when a quantity fails, say why -- each failing
    quantity's ``diagnosis`` lists the causes found by
    :func:`phasescrew.diagnose` on the values already computed (the
    implementation is not run again; a passing robot costs nothing, a
    failing one at most :data:`~phasescrew.harness.diagnose.TIME_BUDGET`
    seconds); ``diagnostics["diagnosis"]`` says what was searched.

    The derivative quantities (``dtau_dq``, ..., ``dpdot_dp``) are in the report when the implementation
    provides them or ``quantities`` names them; they are compared on the first ``derivative_samples``
    states (default :data:`~.derivative_checks.DERIVATIVE_SAMPLES`, at most ``samples``), each with the
    ``method`` the implementation declares and the verdict used (:mod:`.derivative_checks`).

    ``jobs``: split the states into their chunks over up to that many forked processes, Pinocchio's reference
    and the implementation alike (:mod:`.chunks`); the report is that of ``jobs=1``, bit for bit (timings
    aside: they sum the processes' seconds). A run of one chunk (:func:`.comparison.chunk_states`, about
    64 MiB of arrays) and an ``isolate`` run stay in one process.
    """
    samples, seed, tolerance = checked_settings(samples, seed, tolerance)
    if timeout is not None and not (isolate and float(timeout) > 0):
        raise InvalidInputError(f"timeout must be a positive number of seconds, with isolate=True; got {timeout}")
    chain = resolve_robot(robot, strict=strict, floating_base=floating_base, mimic=mimic)
    if chain.dof == 0:
        raise InvalidInputError(f"robot {chain.name!r} has no moving joint: nothing to validate")
    if implementation is None:
        from .. import engine as implementation
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)) or jobs < 1:
        raise InvalidInputError(f"jobs must be a positive integer, got {jobs!r}")
    comparison = run_comparison(chain, implementation, quantities=quantities, samples=samples, seed=seed,
                                tolerance=tolerance, isolate=isolate, timeout=timeout,
                                derivative_samples=derivative_samples, jobs=int(jobs))
    return report_of(comparison, implementation, strict=strict, isolate=isolate, timeout=timeout,
                     diagnose=diagnose)


def report_of(comparison: Comparison, implementation: Any = None, *, strict: bool = False, isolate: bool = False,
              timeout: float | None = None, diagnose: bool = True) -> Report:
    """The :class:`Report` of a :class:`~.comparison.Comparison` (and, when some quantity fails and ``diagnose``
    is on, its diagnosis on the values already computed: the implementation is not run again)."""
    chain, results, notes = comparison.chain, dict(comparison.results), list(comparison.notes)
    results = precision_verdicts(results, getattr(implementation, "DTYPE", DEFAULT_DTYPE), chain.nv,
                                 comparison.solve_amplification)
    for k, engine_name in comparison.backends.items():       # phasescrew's engine: which of its engines computed
        if k in results:
            results[k] = dataclasses.replace(results[k], backend=engine_name)
    t2 = time.perf_counter()
    searched = None
    failing = any(results[k].status is Status.FAILED for k in NAMES if k in results)   # values: their diagnosis
    if diagnose and failing and unsupported(chain):
        notes.append(f"no diagnosis of the failing quantities: {unsupported(chain)}")
    elif diagnose and failing:
        found = diagnose_values(chain, comparison.values, comparison.reference, comparison.inputs, results,
                                comparison.tolerance, implementation=comparison.implementation,
                                messages=list(comparison.messages), known=known_behaviours(implementation))
        for k, entries in found.findings.items():
            results[k] = dataclasses.replace(results[k], diagnosis=entries)
        searched = {"states": found.states, **found.search,
                    "localization": {k: v["sentence"] for k, v in found.localization.items()}, "parts": found.parts}
    failing_derivatives = [k for k in comparison.derivatives.get("reference", {})
                           if results[k].status is Status.FAILED]
    if diagnose and failing_derivatives:      # localised by column and term, with the derivatives' hypotheses
        d, ref_model = comparison.derivatives, PinocchioReference(chain)
        for k in failing_derivatives:
            results[k] = dataclasses.replace(results[k], diagnosis=diagnose_derivative(
                chain, k, d["values"][k], d["reference"][k], d["inputs"], results[k].scale, results[k].tolerance,
                ref_model=ref_model, value_results=results))
    t_diag = time.perf_counter() - t2
    return Report(
        robot={"name": chain.name, "source": str(chain.source), "sha256": chain.urdf_sha256,
               "dof": chain.dof, "joint_names": list(chain.joint_names), **_model_description(chain)},
        settings={"samples": comparison.samples, "seed": comparison.seed, "tolerance": comparison.tolerance,
                  "strict": bool(strict), "implementation": comparison.implementation,
                  "quantities": list(comparison.requested), "isolate": bool(isolate),
                  "timeout": None if timeout is None else float(timeout), **_backend_setting(implementation),
                  **({} if comparison.derivative_samples is None
                     else {"derivative_samples": comparison.derivative_samples})},
        versions={"phasescrew": __version__, "pinocchio": pinocchio_version(), "numpy": np.__version__,
                  "python": platform.python_version()},
        quantities=results,
        diagnostics={"loader_warnings": list(chain.diagnostics), "pinocchio_notes": _loader_notes(chain),
                     "notes": notes, "max_condition_number": comparison.max_condition_number,
                     "singular_joints": list(chain.singular_joints), "diagnosis": searched},
        passed=bool(comparison.passed),
        timings={**comparison.timings, "diagnosis": t_diag},
        errors=dict(comparison.errors),
    )


def precision_verdicts(results: dict, dtype, dof: int, condition) -> dict:
    """``results`` with the precision verdict of :mod:`phasescrew.reference.precision` on every compared one.

    Each passed or failed result records ``dtype`` and its band ``precision_tolerance``; a failed one with
    finite output and ``max_rel_error`` within the band gets ``agrees_at_precision`` (it stays failed).
    """
    dtype = str(np.dtype(dtype))
    out = dict(results)
    for k, r in results.items():
        if r.status not in (Status.PASSED, Status.FAILED):
            continue
        band = precision_band(dtype, k, dof, condition.get(k, math.inf) if isinstance(condition, dict) else condition)
        within = (r.status is Status.FAILED and r.non_finite_states == 0 and extra_base(r) is None
                  and agrees_at_precision(r.max_rel_error, band))
        out[k] = dataclasses.replace(r, dtype=dtype, precision_tolerance=band, agrees_at_precision=within)
    return out


def _backend_setting(implementation) -> dict:
    """``{"backend": ...}`` when phasescrew's own engine was validated: the setting (``"auto"``, ``"compiled"``
    or ``"numpy"``); each compared quantity's ``backend`` says which engine computed it."""
    from .. import engine
    return {"backend": engine.get_backend()} if implementation is engine else {}


def _model_description(chain: Chain) -> dict:
    """Which model was validated: ``base`` ("fixed" or "floating"), ``mimic`` (coupled joints) and, when
    they differ from ``dof``, ``nq``/``nv``; nothing new for a fixed-base chain of independent 1-DoF joints."""
    out: dict = {"base": "floating" if chain.floating_base else "fixed"}
    if chain.nq != chain.dof:
        out["nq"] = chain.nq
    coupled = [chain.joint_names[j] for j, m in enumerate(chain.mimic_master) if m >= 0]
    if coupled:
        out["mimic"] = coupled
    return out


def load_robot_spec(spec: str, strict: bool = False, floating_base: bool = False, mimic: bool = False) -> Chain:
    """A robot named on a command line (a name or a URDF path), loaded for a report set.

    The loader's warnings are not shown (each report lists them); a
    :class:`~phasescrew.errors.URDFError` on a file says on the same line
    what Pinocchio's loader does with it; a robot without a moving joint is
    an :class:`InvalidInputError`. Shared by ``validate`` and ``conformance``.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", URDFWarning)     # the report lists them (chain.diagnostics)
            chain = resolve_robot(spec, strict=strict, floating_base=floating_base, mimic=mimic)
    except URDFError as exc:
        # Say what Pinocchio's loader would have done with the file we reject, on the same line.
        if exc.file and Path(exc.file).is_file():
            notes = [re.sub(r" \(phasescrew rejects it: .*\)$", "", n) for n in loader_notes.pinocchio_notes(exc.file)
                     if not n.startswith("Pinocchio notes unavailable")]
            if notes:
                raise URDFError(f"{exc.reason} [what Pinocchio does: {'; '.join(notes)}]", file=exc.file, line=exc.line,
                                element=exc.element, name=exc.name) from None
        raise
    if chain.dof == 0:
        raise InvalidInputError(f"robot {spec!r} has no moving joint: nothing to validate")
    return chain


def report_stems(specs: Iterable[str]) -> list[str]:
    """The file stem of each robot's report set: its name (a file's stem for a URDF path), ``/`` as ``__``,
    made unique with ``-2``, ``-3``, ... and never ``index`` (the index's stem)."""
    out, seen = [], set()
    for spec in specs:
        spec = str(spec)
        base = file_stem(Path(spec).stem if spec.lower().endswith((".urdf", ".xml")) else spec)
        stem, k = base, 2
        while stem in seen or stem == "index":
            stem, k = f"{base}-{k}", k + 1
        seen.add(stem)
        out.append(stem)
    return out
