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
import os
import platform
import re
import time
import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from .._io import file_stem
from .._version import __version__
from ..errors import InvalidInputError, MJCFError, URDFError, URDFWarning
from ..model.record import Chain, with_armature
from ..model.options import LoadOptions
from ..model.registry import resolve_robot
from ..reference import loader_notes
from ..reference.pinocchio import pinocchio_version
from ..contract.quantities import BY_NAME, NAMES
from ..diagnosis.api import diagnose_values, unsupported
from ..diagnosis.derivative_diagnosis import derivative_findings
from ..diagnosis.file_reading import reading_findings
from ..report.plots import preload
from ..report.result import Report, SettingsSection, Status, TimingsSection
from .comparison import Comparison, checked_settings, run_comparison
from .protocol import exception_text
from .settings import RunSettings, run_settings
from .verdicts import (arbitrate_solves, conditioning, diagnosis_dtype, floating_base_hint, precision_verdicts,
                       vacuous_reason, verdict_dtype)

__all__ = ["validate", "report_of", "DEFAULT_ROBOTS", "checked_settings", "load_robot_spec", "report_stems",
           "loaded_chain"]

#: fixed-base arms of example-robot-data (no humanoids, quadrupeds, hands or flying bases).
DEFAULT_ROBOTS = (
    "paper_1dof", "paper_2dof", "double_pendulum", "finger_edu", "kinova", "panda", "so100", "so101",
    "talos_left_arm", "ur3", "ur5", "ur10", "xarm7", "z1",
)


def _loader_notes(chain: Chain) -> list[str]:
    """What Pinocchio did with a file our loader warned about (``phasescrew.loader_notes``, if present; a URDF's
    only: on MJCF Pinocchio's own reading is the ``pinocchio-mjcf`` peer's row)."""
    if not chain.diagnostics or chain.source_format != "urdf":
        return []
    try:
        return [str(n) for n in loader_notes.pinocchio_notes(chain.source, text=chain.urdf_text or None)]
    except Exception as exc:  # noqa: BLE001 - a note must never break a report
        return [f"could not tell what Pinocchio did with this file ({exception_text(exc)})"]


def validate(robot: Chain | str | os.PathLike, implementation: Any = None, *, settings: RunSettings | None = None,
             options: LoadOptions | None = None, diagnose: bool = True, **keywords: Any) -> Report:
    """Compare ``implementation`` with Pinocchio on ``settings.samples`` random states of ``robot``.

    ``robot``: a :class:`~phasescrew.Chain`, a robot name, a URDF path or URDF
    text (see :func:`~phasescrew.model.registry.resolve_robot`), loaded with ``options``
    (:class:`~phasescrew.model.LoadOptions`: ``strict``, ``floating_base`` -- a free joint ``root_joint`` at the
    root, checked against Pinocchio's free-flyer model --, ``mimic`` -- mimic joints coupled to their masters --,
    ``package_paths``, ``xacro_args``, ``gravity``; the report's ``robot`` says which base and mimic model was
    validated). ``implementation``: anything following the protocol of
    :mod:`phasescrew.compare.protocol` (a module, an object, an object with
    ``prepare(chain)``, or a class constructed with the chain); ``None`` is
    phasescrew's engine (:mod:`phasescrew.engine`). ``settings``: a
    :class:`~phasescrew.compare.RunSettings` (default 1000 states from seed 0, tolerance ``1e-9``); the keywords
    of either (``samples=200``, ``floating_base=True``, ...) build or amend them, checked once.

    ``settings.quantities``: restrict the check to these API names (default: all that the implementation
    provides). The error measure is :data:`~phasescrew.reference.metrics.ERROR_MEASURE`;
    a quantity passes when its largest per-state error is ``<= tolerance``
    and every output is finite. The same arguments give the same ``robot``
    and ``quantities``, bit for bit. ``isolate``: run the implementation in a
    child process (:mod:`.isolate`; Pinocchio stays here), so that a crash or
    a hang becomes the ``error`` of the quantity it happened in; ``timeout``
    (seconds for the whole robot, isolated runs only) ends a hang.

    ``armature``: ``"model"`` includes the model's armature in M (the reference's ``model.armature`` and the
    engine's, :func:`phasescrew.model.with_armature`), ``"zero"`` none; ``None`` (default) takes the chain as
    it is (every loader loads it with zero armature).

    ``diagnose`` (default on): when a quantity fails, say why -- each failing
    quantity's ``diagnosis`` lists the causes found by
    :func:`phasescrew.diagnose` on the values already computed (the
    implementation is not run again; a passing robot costs nothing, a
    failing one at most :data:`~phasescrew.diagnosis.TIME_BUDGET`
    seconds); ``diagnostics["diagnosis"]`` says what was searched.

    The derivative quantities (``dtau_dq``, ..., ``dpdot_dp``) are in the report when the implementation
    provides them or ``quantities`` names them; they are compared on the first ``derivative_samples``
    states (default :data:`~.derivative_checks.DERIVATIVE_SAMPLES`, at most ``samples``), each with the
    ``method`` the implementation declares and the verdict used (:mod:`.derivative_checks`).

    The frame-level quantities (``frame_poses``, ``frame_jacobian_local``, ...) are compared on ``frames`` (URDF
    link names; default the root link and every leaf link, :attr:`~phasescrew.Chain.default_frames`), listed in
    the report's ``settings.frames``.

    ``jobs``: split the states into their chunks over up to that many forked processes, Pinocchio's reference
    and the implementation alike (:mod:`.chunks`); the report is that of ``jobs=1``, bit for bit (timings
    aside: they sum the processes' seconds). A run of one chunk (:func:`.comparison.chunk_states`, about
    64 MiB of arrays) and an ``isolate`` run stay in one process. While the workers run, this process imports
    what drawing the report's figures needs (:func:`phasescrew.report.plots.preload`), which it would else do
    after them.
    """
    settings, options = run_settings(settings, options, keywords)
    chain = loaded_chain(robot, options, settings, "validate")
    if implementation is None:
        from .. import engine as implementation
    comparison = run_comparison(chain, implementation, settings=settings, meanwhile=preload)
    return report_of(comparison, implementation, strict=options.strict, diagnose=diagnose)


def loaded_chain(robot: Chain | str | os.PathLike, options: LoadOptions, settings: RunSettings, what: str) -> Chain:
    """The robot of an entry point: loaded with ``options``, with ``settings.armature``, at least one moving joint."""
    chain = resolve_robot(robot, options=options)
    if settings.armature is not None:
        chain = with_armature(chain, settings.armature)
    if chain.dof == 0:
        raise InvalidInputError(f"robot {chain.name!r} has no moving joint: nothing to {what}")
    return chain


def report_of(comparison: Comparison, implementation: Any = None, *, strict: bool = False,
              diagnose: bool = True) -> Report:
    """The :class:`Report` of a :class:`~.comparison.Comparison` (and, when some quantity fails and ``diagnose``
    is on, its diagnosis on the values already computed: the implementation is not run again). The settings
    the report names are the comparison's (:attr:`~.comparison.Comparison.settings`); what the implementation
    declares, its :attr:`~.comparison.Comparison.declared`."""
    chain, results, notes = comparison.chain, dict(comparison.results), list(comparison.notes)
    notes += [f"reader: {n}" for n in chain.notes]
    dtype = verdict_dtype(comparison)
    results = arbitrate_solves(comparison, precision_verdicts(comparison, results, dtype))
    for k, engine_name in comparison.backends.items():       # phasescrew's engine: which of its engines computed
        if k in results:
            results[k] = dataclasses.replace(results[k], backend=engine_name)
    hint = floating_base_hint(chain)
    if hint:
        notes.append(hint)
    t2 = time.perf_counter()
    searched = _diagnosis(comparison, results, notes) if diagnose else None
    t_diag = time.perf_counter() - t2
    return Report(
        robot={"name": chain.name, "source": str(chain.source), "sha256": chain.urdf_sha256,
               "dof": chain.dof, "joint_names": list(chain.joint_names), **_model_description(chain)},
        settings=_settings_section(comparison, strict, implementation, results),
        versions={"phasescrew": __version__, "pinocchio": pinocchio_version(), "numpy": np.__version__,
                  "python": platform.python_version()},
        quantities=results,
        diagnostics={"loader_warnings": list(chain.diagnostics), "pinocchio_notes": _loader_notes(chain),
                     "notes": notes, "max_condition_number": comparison.max_condition_number,
                     "singular_joints": list(chain.singular_joints), "diagnosis": searched,
                     "conditioning": conditioning(comparison, dtype), "vacuous": vacuous_reason(chain, results),
                     "floating_base_hint": hint},
        passed=all(r.passed for r in results.values() if r.status is not Status.SKIPPED),
        timings=TimingsSection(implementation=comparison.timings.implementation,
                               pinocchio=comparison.timings.pinocchio, diagnosis=t_diag),
        errors=dict(comparison.errors),
    )


def _diagnosis(comparison: Comparison, results: dict, notes: list) -> dict | None:
    """The failing quantities' diagnosis entries written into ``results`` (a peer that reads the file itself: its
    declared reading, :mod:`phasescrew.diagnosis.file_reading`; else :func:`diagnose_values`), then the
    derivatives'; returns what was searched (the report's ``diagnostics.diagnosis``), ``None`` when nothing was."""
    chain, declared = comparison.chain, comparison.declared
    searched, found = None, None
    failing = any(results[k].status is Status.FAILED for k in NAMES if k in results)   # values: their diagnosis
    if failing and declared.reading is not None and chain.source_format != "urdf":
        for k, entries in reading_findings(declared.reading, chain, comparison.values, comparison.inputs, results,
                                           comparison.tolerance).items():
            results[k] = dataclasses.replace(results[k], diagnosis=tuple(entries))
    elif failing and unsupported(chain):
        notes.append(f"no diagnosis of the failing quantities: {unsupported(chain)}")
    elif failing:
        found = diagnose_values(chain, comparison.values, comparison.reference, comparison.inputs, results,
                                comparison.tolerance, implementation=comparison.implementation,
                                messages=list(comparison.messages), known=declared.known_behaviours,
                                dtype=diagnosis_dtype(comparison))
        for k, entries in found.findings.items():
            results[k] = dataclasses.replace(results[k], diagnosis=entries)
        searched = {"states": found.states, **found.search,
                    "localization": {k: v["sentence"] for k, v in found.localization.items()}, "parts": found.parts}
    if comparison.derivatives is not None and comparison.derivatives.reference:   # by column, term, frame
        for k, entries in derivative_findings(chain, comparison.derivatives, results,
                                              found.causes if found is not None else {}).items():
            results[k] = dataclasses.replace(results[k], diagnosis=entries)
    return searched


def _settings_section(comparison: Comparison, strict: bool, implementation: Any, results: dict) -> SettingsSection:
    """The report's ``settings`` (what was run), in the order every report writes them."""
    s = comparison.settings
    return {"samples": comparison.samples, "seed": comparison.seed, "tolerance": comparison.tolerance,
            "strict": bool(strict), "implementation": comparison.implementation,
            "quantities": list(comparison.requested), "isolate": bool(s.isolate),
            "timeout": None if s.timeout is None else float(s.timeout), **_backend_setting(implementation, s),
            **({} if comparison.derivative_samples is None else {"derivative_samples": comparison.derivative_samples}),
            **({"frames": list(comparison.frames)} if _frame_level(results) else {})}


def _frame_level(results: dict) -> bool:
    """Some frame-level quantity was compared (the report then names its frame set)."""
    return any(BY_NAME[k].per_frame and r.status is not Status.SKIPPED for k, r in results.items())


def _backend_setting(implementation: Any, settings: RunSettings) -> dict:
    """``{"backend": ...}`` when phasescrew's own engine was validated: the setting (``"auto"``, ``"compiled"``
    or ``"numpy"``); each compared quantity's ``backend`` says which engine computed it."""
    from .. import engine
    return {"backend": settings.backend or engine.get_backend()} if implementation is engine else {}


def _model_description(chain: Chain) -> dict:
    """Which model was validated: ``base`` ("fixed" or "floating"), ``mimic`` (coupled joints) and, when
    they differ from ``dof``, ``nq``/``nv``; nothing new for a fixed-base chain of independent 1-DoF joints."""
    out: dict = {"base": "floating" if chain.floating_base else "fixed"}
    if chain.nq != chain.dof:
        out["nq"] = chain.nq
    coupled = [chain.joint_names[j] for j, m in enumerate(chain.mimic_master) if m >= 0]
    if coupled:
        out["mimic"] = coupled
    if chain.source_format != "urdf":
        out["format"] = chain.source_format
    if chain.has_armature:
        out["armature"] = "model"
    return out


def load_robot_spec(spec: str, strict: bool = False, floating_base: bool = False, mimic: bool = False, *,
                    options: LoadOptions | None = None, armature: str = "zero") -> Chain:
    """A robot named on a command line (a name, a URDF, xacro or MJCF path), loaded for a report set
    (``armature``: :func:`phasescrew.model.with_armature`'s setting, ``--armature``).

    The loader's warnings are not shown (each report lists them); a
    :class:`~phasescrew.errors.URDFError` on a file says on the same line
    what Pinocchio's loader does with it; a robot without a moving joint is
    an :class:`InvalidInputError`. ``options`` (the CLI's ``--package-path``, ``--xacro-arg``, ...) is
    amended by the flags given. Shared by ``validate`` and ``conformance``.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", URDFWarning)     # the report lists them (chain.diagnostics)
            chain = resolve_robot(spec, options=options, strict=strict or None, floating_base=floating_base or None,
                                  mimic=mimic or None)
    except URDFError as exc:
        # Say what Pinocchio's loader would have done with the file we reject, on the same line.
        if exc.file and Path(exc.file).is_file() and not str(exc.file).lower().endswith(".xacro") \
                and not isinstance(exc, MJCFError):
            notes = [re.sub(r" \(phasescrew rejects it: .*\)$", "", n) for n in loader_notes.pinocchio_notes(exc.file)
                     if not n.startswith("Pinocchio notes unavailable")]
            if notes:
                raise URDFError(f"{exc.reason} [what Pinocchio does: {'; '.join(notes)}]", file=exc.file, line=exc.line,
                                element=exc.element, name=exc.name) from None
        raise
    if chain.dof == 0:
        raise InvalidInputError(f"robot {spec!r} has no moving joint: nothing to validate")
    return with_armature(chain, armature)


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
