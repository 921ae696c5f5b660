"""``diagnose``: run the implementation once, compare, and diagnose (:func:`.api.diagnose_values`).

Kept apart from :mod:`.api` so that :mod:`phasescrew.harness.validate`
(whose :func:`~phasescrew.harness.validate.compare` and
:func:`~phasescrew.harness.validate.implementation_values` this uses) can
call :func:`.api.diagnose_values` without an import cycle.
"""

from __future__ import annotations

import numpy as np

from ...errors import InvalidInputError
from ...model.registry import resolve_robot
from ...reference.metrics import draw_states
from ...reference.pinocchio import PinocchioReference
from ...reference.quantities import BY_NAME, HAMILTONIAN, NAMES
from ..protocol import implementation_label
from .api import DEFAULT_SAMPLES, TIME_BUDGET, Diagnosis, diagnose_values, unsupported
from .evidence import capture_messages, known_behaviours

__all__ = ["diagnose"]


def diagnose(robot, implementation=None, *, quantities=None, samples: int = DEFAULT_SAMPLES, seed: int = 0,
             tolerance: float = 1e-9, strict: bool = False, values: dict | None = None,
             time_budget: float = TIME_BUDGET, floating_base: bool = False, mimic: bool = False) -> Diagnosis:
    """Why ``implementation`` disagrees with Pinocchio on ``robot``: a ranked list of causes per failing quantity.

    ``robot``, ``implementation``, ``quantities``, ``seed``, ``tolerance``,
    ``strict``, ``floating_base``, ``mimic``: as for :func:`~phasescrew.validate` (``implementation=None``
    is phasescrew's engine). The implementation is run once, on ``samples``
    states drawn from ``seed`` (:func:`~phasescrew.reference.draw_states`;
    ``p = M_ref v``) -- or not at all when ``values`` gives its arrays on
    those states (quantity -> ``(samples, ...)``). ``time_budget``: seconds
    the search may take before it stops and says so
    (``Diagnosis.search["stopped"]``). See the module docstring for the
    entries.
    """
    from ..validate import checked_settings, compare, implementation_values
    samples, seed, tolerance = checked_settings(samples, seed, tolerance)
    chain = resolve_robot(robot, strict=strict, floating_base=floating_base, mimic=mimic)
    if chain.dof == 0:
        raise InvalidInputError(f"robot {chain.name!r} has no moving joint: nothing to diagnose")
    if unsupported(chain):
        raise InvalidInputError(f"robot {chain.name!r}: {unsupported(chain)}")
    if implementation is None and values is None:
        from ... import engine as implementation
    wanted = tuple(NAMES if quantities is None else quantities)
    unknown = [k for k in wanted if k not in NAMES]
    if unknown:
        raise InvalidInputError(f"unknown quantities {unknown}; known: {', '.join(NAMES)}")
    todo = [k for k in NAMES if k in wanted and not (chain.singular_joints and k in HAMILTONIAN)]
    st = draw_states(chain, samples, seed)
    reference = PinocchioReference(chain)
    try:
        ref = reference.evaluate(st["q"], st["v"], st["a"], st["tau"], quantities=todo)
    except np.linalg.LinAlgError:
        todo = [k for k in todo if k not in HAMILTONIAN]
        ref = reference.evaluate(st["q"], st["v"], st["a"], st["tau"], quantities=todo)
    inputs = {"q": st["q"], "v": st["v"], "a": st["a"], "tau": st["tau"], "p": ref["p"]}
    logged: list[str] = []                   # what the implementation logs while it runs: evidence
    if values is not None:
        ours = {}
        for k, v in values.items():
            if k not in todo:
                continue
            ours[k] = np.asarray(v, dtype=float)
            expected = BY_NAME[k].result_shape(samples, chain.dof)
            if ours[k].shape != expected:
                raise InvalidInputError(f"values[{k!r}] has shape {ours[k].shape}, expected {expected} "
                                        f"({samples} states of {chain.dof} joints)")
        label = implementation_label(implementation) if implementation is not None else "given values"
    else:
        with capture_messages() as logged:
            ours = implementation_values(implementation, chain, todo, inputs)
        label = implementation_label(implementation)
    mass_scale = float(np.max(np.abs(ref["mass_matrix"])))
    results = {k: compare(k, ours[k], ref[k], inputs, mass_scale, tolerance)[0] for k in todo if k in ours}
    return diagnose_values(chain, ours, ref, inputs, results, tolerance, implementation=label, samples=samples,
                           time_budget=time_budget, messages=logged, known=known_behaviours(implementation))
