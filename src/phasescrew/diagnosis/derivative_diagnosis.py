"""The diagnosis of a derivative quantity that disagrees with Pinocchio (issue 19, item 4).

:func:`diagnose_derivative` works on the values :func:`~phasescrew.validate` already holds (the
implementation's derivative on the first ``derivative_samples`` states and Pinocchio's) plus a few more
reference evaluations (the terms of ``dtau/dq``, Pinocchio's differences for the step estimate); the
implementation is not called again. It returns diagnosis entries in the form of the value diagnosis
(``hypothesis``, ``target``, ``residual_max_rel_error``, ``explains``, ``evidence``), best first:

* localisation (always first): **by column** -- which coordinates' derivatives are off (the columns whose
  error exceeds the tolerance) -- and, for ``dtau_dq`` and ``dFD_dq``, **by term**: Pinocchio's derivative
  split into the static ``dg/dq``, the ``dM/dq . a`` term and the velocity terms
  ``D_q tau(q, v, 0) - dg/dq``; the term whose omission reproduces the deviation is named;
* ``transposed``: the per-state transpose of the reference (``dM_dq``: every permutation of its three axes);
* ``base_linear_first``: a free base's six columns (and rows) in Pinocchio's ``(v; omega)`` order;
* ``world_frame_tangent``: a free base's columns along the world-frame twist (``q (+) xi`` as
  ``exp(xi) T``), that is Pinocchio's LOCAL columns times ``Ad(T^-1)``;
* ``finite_difference``: forward or central differences of Pinocchio's own values with a step ``h`` among
  ``1e-2 .. 1e-9``; the step that reproduces the deviation is the estimate (an implementation that did not
  declare ``derivative_method = "finite_difference"``);
* ``dropped_dM_dq_term`` / ``dropped_velocity_terms`` / ``dropped_gravity_term``: the term-split above as a
  hypothesis (``dFD_dq``: ``-M^-1`` times the term);
* ``propagated``: the value the derivative differentiates (the registry's ``derivative_of``) fails too, so
  the derivative of that wrong value is expected to be wrong; its top cause is named.

A hypothesis ``explains`` when its residual (the implementation against the hypothesis' prediction, in
the registry's error measure and denominator) is within the tolerance.
"""

from __future__ import annotations

import itertools

import numpy as np

from ..model.record import Chain
from ..reference.quantities import BY_NAME

__all__ = ["diagnose_derivative", "STEPS", "DERIVATIVE_HYPOTHESES"]

#: The finite-difference steps tried by the ``finite_difference`` hypothesis.
STEPS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
#: The hypotheses this module can propose (ids of the diagnosis entries).
DERIVATIVE_HYPOTHESES = ("localization", "transposed", "base_linear_first", "world_frame_tangent",
                         "finite_difference", "dropped_dM_dq_term", "dropped_velocity_terms",
                         "dropped_gravity_term", "propagated")
_STATES = 3          # states of the worst errors used by the costlier hypotheses (step estimate)


def _entry(hypothesis, target, residual, tolerance, evidence) -> dict:
    residual = None if residual is None else float(residual)
    return {"hypothesis": hypothesis, "target": target, "residual_max_rel_error": residual,
            "explains": residual is not None and residual <= tolerance, "evidence": evidence}


def _residual(ours, predicted, scale) -> float:
    """The largest deviation from the prediction over the comparison's denominator (the error measure)."""
    dev = np.abs(np.asarray(ours) - np.asarray(predicted))
    worst = float(np.max(np.where(np.isnan(dev), np.inf, dev))) if dev.size else 0.0
    return worst / scale if scale > 0 else (0.0 if worst == 0.0 else float("inf"))


def _coordinate_names(chain: Chain) -> list[str]:
    names = []
    for j, name in enumerate(chain.joint_names):
        nv = chain.joint_nv[j]
        names += [name] if nv == 1 else [f"{name}#{k}" for k in range(nv)]
    return names


def _free_root(chain: Chain):
    """``(q index, v index)`` of a floating root joint (the free base), or ``None``."""
    for j, t in enumerate(chain.joint_types):
        if t == "floating" and chain.parents[j] < 0 and chain.joint_nv[j] == 6:
            return chain.q_index[j], chain.v_index[j]
    return None


def _localize(chain, name, ours, ref, scale, tolerance) -> tuple[dict, list[int]]:
    """The columns (last axis) whose error exceeds the tolerance."""
    col_err = np.max(np.abs(ours - ref).reshape(-1, ours.shape[-1]), axis=0) / scale
    bad = [int(c) for c in np.flatnonzero(col_err > tolerance)]
    names = _coordinate_names(chain)
    which = [names[c] if c < len(names) else f"#{c}" for c in bad]
    if not bad:
        sentence = "no column exceeds the tolerance alone"
    elif len(bad) == ours.shape[-1]:
        sentence = "every column (every coordinate's derivative) is off"
    else:
        sentence = f"the derivative along {', '.join(which)} is off (column{'s' if len(bad) > 1 else ''} " \
                   f"{', '.join(map(str, bad))}); the others agree"
    worst = int(np.argmax(col_err))
    return _entry("localization", which or None, None, tolerance,
                  f"{name}: {sentence}; worst column {names[worst] if worst < len(names) else worst} "
                  f"({col_err[worst]:.2e} of the scale {scale:.3g})"), bad


def _terms(ref_model, name, inputs, n):
    """Pinocchio's split of ``dtau_dq`` at the first ``n`` states: static, ``dM/dq . a``, velocity terms."""
    q, v, a, tau = (inputs[k][:n] for k in ("q", "v", "a", "tau"))
    d = ref_model.evaluate(q, v, a, tau, quantities=("dg_dq", "dM_dq", "dtau_dq") +
                           (("M_inv",) if name == "dFD_dq" else ()))
    if name == "dFD_dq":                                   # the acceleration of FD, then the same split
        a = ref_model.evaluate(q, v, None, tau, quantities=("forward_dynamics",))["forward_dynamics"]
        d_at = ref_model.evaluate(q, v, a, tau, quantities=("dtau_dq",))
        d["dtau_dq"] = d_at["dtau_dq"]
    static = d["dg_dq"]
    dMa = np.einsum("bijk,bj->bik", d["dM_dq"], a)
    velocity = d["dtau_dq"] - static - dMa
    terms = {"dropped_gravity_term": ("static dg/dq", static), "dropped_dM_dq_term": ("dM/dq . a", dMa),
             "dropped_velocity_terms": ("velocity terms D_q tau(q, v, 0) - dg/dq", velocity)}
    if name == "dFD_dq":                                   # dFD/dq = -M^-1 dtau/dq at a = FD
        terms = {k: (what, -d["M_inv"] @ x) for k, (what, x) in terms.items()}
    return terms


def _world_columns(chain, ref, q):
    """The reference with a free base's columns along the world-frame twist: ``X Ad(T^-1)`` on those columns."""
    root = _free_root(chain)
    qi, vi = root
    quat = q[:, qi + 3:qi + 7] / np.linalg.norm(q[:, qi + 3:qi + 7], axis=1, keepdims=True)
    x, y, z, w = quat.T
    R = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                  np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                  np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)
    p = q[:, qi:qi + 3]
    hat = np.zeros((q.shape[0], 3, 3))
    hat[:, 0, 1], hat[:, 0, 2], hat[:, 1, 2] = -p[:, 2], p[:, 1], -p[:, 0]
    hat[:, 1, 0], hat[:, 2, 0], hat[:, 2, 1] = p[:, 2], -p[:, 1], p[:, 0]
    Rt = np.swapaxes(R, -1, -2)
    adinv = np.zeros((q.shape[0], 6, 6))                     # Ad(T^-1) on (omega; v)
    adinv[:, :3, :3], adinv[:, 3:, 3:], adinv[:, 3:, :3] = Rt, Rt, -Rt @ hat
    out = np.array(ref)
    flat = out.reshape(out.shape[0], -1, out.shape[-1])
    flat[..., vi:vi + 6] = flat[..., vi:vi + 6] @ adinv
    return flat.reshape(out.shape)


def _finite_difference(ref_model, chain, name, ours, inputs, idx, scale, tolerance):
    """The step (and scheme) of differences of Pinocchio's values that best reproduces ``ours`` at states ``idx``."""
    from ..engine import integrate                          # the tangent of the registry (engine < harness)
    spec = BY_NAME[name]
    value = spec.derivative_of
    if value is None or spec.wrt not in ("q", "v"):
        return None
    args = {k: inputs[k][idx] for k in ("q", "v", "a", "tau", "p")}
    wanted = tuple(a for a in BY_NAME[value].arguments if a != "q")

    def f(q, **over):
        kw = {a: over.get(a, args[a]) for a in wanted}
        return ref_model.evaluate(q, quantities=(value,), **kw)[value]

    n = chain.nv
    eye = np.eye(n)
    base = f(args["q"])
    best = None
    for scheme in ("forward", "central"):
        for h in STEPS:
            cols = []
            for c in range(n):
                if spec.wrt == "q":
                    plus = f(integrate(chain, args["q"], h * eye[c]))
                    minus = base if scheme == "forward" else f(integrate(chain, args["q"], -h * eye[c]))
                else:
                    plus = f(args["q"], **{spec.wrt: args[spec.wrt] + h * eye[c]})
                    minus = base if scheme == "forward" else f(args["q"], **{spec.wrt: args[spec.wrt] - h * eye[c]})
                cols.append((plus - minus) / (h if scheme == "forward" else 2 * h))
            fd = np.stack(cols, axis=-1)
            r = _residual(ours[idx], fd, scale)
            if best is None or r < best[0]:
                best = (r, h, scheme)
    r, h, scheme = best
    return _entry("finite_difference", f"{scheme}, h = {h:g}", r, tolerance,
                  f"{name} is reproduced by {scheme} differences of Pinocchio's {value} with step h = {h:g} to "
                  f"{r:.2e} (steps {STEPS[0]:g} .. {STEPS[-1]:g} tried): a finite-difference implementation; "
                  "declare derivative_method = 'finite_difference' and derivative_step to be judged in its band")


def diagnose_derivative(chain: Chain, name: str, ours, ref, inputs: dict, scale: float, tolerance: float, *,
                        ref_model=None, value_results: dict | None = None) -> tuple[dict, ...]:
    """Diagnosis entries of the failing derivative quantity ``name`` (best first; the localisation first).

    ``ours``, ``ref``: ``(n, ...)`` on the first ``n`` states of ``inputs``; ``scale``: the error measure's
    denominator of the comparison; ``ref_model``: the
    :class:`~phasescrew.reference.PinocchioReference` (the term split and the step estimate need it);
    ``value_results``: quantity -> result of the same report (for ``propagated``).
    """
    ours, ref = np.asarray(ours, dtype=float), np.asarray(ref, dtype=float)
    n = ours.shape[0]
    first = {k: np.asarray(inputs[k])[:n] for k in ("q", "v", "a", "tau", "p")}
    local, _ = _localize(chain, name, ours, ref, scale, tolerance)
    found = []
    if ref.ndim == 3:
        found.append(_entry("transposed", name, _residual(ours, np.swapaxes(ref, -1, -2), scale), tolerance,
                            f"{name} against the transpose of Pinocchio's, state by state (rows and columns "
                            "exchanged: the layout [column, row])"))
    else:
        for perm in itertools.permutations((1, 2, 3)):
            if perm != (1, 2, 3):
                r = _residual(ours, np.transpose(ref, (0,) + perm), scale)
                found.append(_entry("transposed", f"{name} axes {perm}", r, tolerance,
                                    f"{name} against Pinocchio's with its axes (i, j, k) in the order "
                                    f"{tuple('ijk'[p - 1] for p in perm)}"))
    root = _free_root(chain)
    if root is not None and BY_NAME[name].wrt == "q":
        vi = root[1]
        order = np.arange(chain.nv)
        order[vi:vi + 6] = np.r_[vi + 3:vi + 6, vi:vi + 3]
        both = ref[..., order][:, order] if ref.ndim == 3 else ref[..., order][:, order][:, :, order]
        for target, swapped in (("free base columns", ref[..., order]), ("free base rows and columns", both)):
            found.append(_entry("base_linear_first", target, _residual(ours, swapped, scale), tolerance,
                                f"{name} against Pinocchio's with the {target} in Pinocchio's (v; omega) order "
                                "instead of phasescrew's (omega; v)"))
        found.append(_entry("world_frame_tangent", "free base",
                            _residual(ours, _world_columns(chain, ref, first["q"]), scale), tolerance,
                            f"{name} against Pinocchio's with the free base's columns along the world-frame twist "
                            "(exp(xi) T instead of T exp(xi): LOCAL columns times Ad(T^-1))"))
    if ref_model is not None and name in ("dtau_dq", "dFD_dq"):
        for hyp, (what, term) in _terms(ref_model, name, first, n).items():
            found.append(_entry(hyp, what, _residual(ours, ref - term, scale), tolerance,
                                f"{name} against Pinocchio's without the {what} term"
                                + (" (through -M^-1)" if name == "dFD_dq" else "")))
    if ref_model is not None:
        err = np.max(np.abs(ours - ref).reshape(n, -1), axis=1)
        idx = np.sort(np.argsort(-err)[:_STATES])
        fd = _finite_difference(ref_model, chain, name, ours, first, idx, scale, tolerance)
        if fd is not None:
            found.append(fd)
    value = BY_NAME[name].derivative_of
    if value_results and value in value_results and value_results[value].status.value == "failed":
        top = value_results[value].diagnosis[0] if value_results[value].diagnosis else None
        cause = f"; its diagnosis: {top['hypothesis']} ({top['evidence']})" if top else ""
        found.append(_entry("propagated", value, None, tolerance,
                            f"the value {value} fails too (max relative error "
                            f"{value_results[value].max_rel_error:.2e}): the derivative of a wrong value is "
                            f"expected to be wrong; fix {value} first{cause}"))
    found.sort(key=lambda e: (not e["explains"], e["hypothesis"] != "propagated",   # then a failing value
                              e["residual_max_rel_error"] or 0.0))
    return (local,) + tuple(found)
