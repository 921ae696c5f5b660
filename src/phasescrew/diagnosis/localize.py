"""Localization: where in a quantity the implementation departs from Pinocchio, and in what pattern.

From the implementation's values and the reference's (never re-running
either), per failing quantity:

* **per joint**: the largest error, relative to the quantity's scale ``D``
  (the error measure's denominator), over the row and the column of each
  joint (``M``, ``C``), its entry (``g``, ``tau``, ...) or its column
  (``J``) -- a joint of several coordinates (a free base's 6) over all its
  rows and columns, as one joint; a coupled mimic joint has no rows of its
  own (its master's carry it) and is not listed; the deviating joints
  (over the tolerance), the first from the
  root (fewest moving ancestors) and the deepest. A fault in one joint's
  axis shows in that joint's row and column; a fault in a link's inertia in
  the rows of the joints that carry it (its body's joint and every
  ancestor), so the deepest deviating joint points at the link's body;
* **pattern**: the sign flipped (``ours = -ref``), a constant scale
  (``ours = c ref``), a constant offset over the states, joint rows negated
  (``ours_j = -ref_j``, the rest equal), rounding level of float32
  (``<= FLOAT32_BAND``), or unstructured;
* **parts** (:func:`parts`): for ``tau`` and ``h``, which of
  ``tau = M a + (h - g) + g`` deviates -- the inertial part, the velocity
  terms or the static (gravity) part -- from the implementation's own
  ``M``, ``h``, ``g`` when it gives them.

Every number is a ``max`` over the states and entries of
``|ours - ref| / D``, the measure of the reports.
"""

from __future__ import annotations

import numpy as np

from .predict import coordinate_joints, dof_axes

__all__ = ["localize", "parts", "joint_errors", "joint_depths", "per_joint", "FLOAT32_EPS", "FLOAT32_BAND", "FLOAT32_FLOOR"]

FLOAT32_EPS = float(np.finfo(np.float32).eps)
#: An error up to 64 float32 epsilons of the quantity's scale is "at rounding level of float32".
FLOAT32_BAND = 64 * FLOAT32_EPS
#: ... and from 1/16 of one: smaller errors are double precision (conditioning), not float32 rounding.
FLOAT32_FLOOR = FLOAT32_EPS / 16


def joint_depths(chain) -> list[int]:
    """Per joint, how many moving joints are between it and the root (0 for a joint on the base)."""
    depth = []
    for j in range(len(chain.joint_names)):
        d, p = 0, chain.parents[j]
        while p >= 0:
            d, p = d + 1, chain.parents[p]
        depth.append(d)
    return depth


def _dev(ours, ref, scale: float) -> np.ndarray:
    d = np.abs(np.asarray(ours, dtype=float) - np.asarray(ref, dtype=float))
    d = np.where(np.isnan(d), np.inf, d)
    return d / scale if scale > 0 else np.where(d == 0, 0.0, np.inf)


def joint_errors(name: str, ours, ref, scale: float) -> np.ndarray | None:
    """``(dof,)``: the largest relative deviation in each joint's row/column/entry; ``None`` for scalars."""
    axes = dof_axes(name)
    if not axes:
        return None
    d = _dev(ours, ref, scale)
    out = None
    for ax in axes:
        other = tuple(i for i in range(d.ndim) if i != d.ndim + ax)
        e = np.max(d, axis=other) if other else d
        out = e if out is None else np.maximum(out, e)
    return out


def per_joint(chain, per_coordinate) -> np.ndarray:
    """``(joints,)``: the largest of each joint's coordinates' values (``(nv,)`` in)."""
    owner = coordinate_joints(chain)
    out = np.zeros(len(chain.joint_names))
    np.maximum.at(out, owner, np.asarray(per_coordinate, dtype=float))
    return out


def _label(chain, i: int) -> str:
    """Velocity coordinate ``i``: its joint's name (with the coordinate within it, for a multi-DoF joint)."""
    j = int(coordinate_joints(chain)[i])
    n = chain.joint_names[j]
    return f"`{n}`" if chain.joint_nv[j] == 1 else f"`{n}`[{i - chain.v_index[j]}]"


def _pattern(name: str, ours, ref, scale: float, tolerance: float) -> tuple[str, str]:
    """``(kind, phrase)``: the shape of ``ours - ref`` (see the module docstring)."""
    ours = np.asarray(ours, dtype=float)
    ref = np.asarray(ref, dtype=float)
    B = ref.shape[0]
    if not np.all(np.isfinite(ours)):
        bad = int(np.count_nonzero(~np.isfinite(ours.reshape(B, -1)).all(axis=1)))
        return "non-finite", f"not finite in {bad} of {B} states"
    err = float(np.max(_dev(ours, ref, scale)))
    if float(np.max(_dev(ours, -ref, scale))) <= tolerance:
        return "sign", "the sign is flipped (ours = -ref)"
    rr = float(np.sum(ref * ref))
    if rr > 0:
        c = float(np.sum(ours * ref) / rr)
        if float(np.max(_dev(ours, c * ref, scale))) <= tolerance:
            return "scale", f"a constant scale: ours = {c:.9g} ref"
    diff = (ours - ref).reshape(B, -1)
    spread = (np.max(diff, axis=0) - np.min(diff, axis=0)) / scale if scale > 0 else np.inf
    if B > 1 and float(np.max(spread)) <= tolerance:
        off = diff[0]
        what = f"{off[0]:.6g}" if off.size == 1 else f"up to {float(np.max(np.abs(off))):.3g}"
        return "offset", f"a constant offset over the states ({what})"
    axes = dof_axes(name)
    if len(axes) == 1 and axes[0] == -1:
        neg = np.max(_dev(ours, -ref, scale).reshape(B, -1, ref.shape[-1]), axis=(0, 1))
        pos = np.max(_dev(ours, ref, scale).reshape(B, -1, ref.shape[-1]), axis=(0, 1))
        flipped = np.flatnonzero((neg <= tolerance) & (pos > tolerance))
        if flipped.size and np.all((neg <= tolerance) | (pos <= tolerance)):
            return "entries_negated", "negated entries " + ", ".join(str(int(i)) for i in flipped)
    if FLOAT32_FLOOR <= err <= FLOAT32_BAND:
        return "precision", f"at rounding level of float32 ({err:.1e}, unstructured)"
    return "unstructured", "no sign, scale or offset pattern"


def localize(chain, name: str, ours, ref, scale: float, tolerance: float) -> dict:
    """Where and how ``ours`` departs from ``ref`` for quantity ``name`` (see the module docstring).

    Returns ``{"quantity", "max_rel_error", "joint_errors" (joint -> error, or
    None for a scalar), "deviating", "first_joint", "deepest_joint",
    "pattern", "sentence"}``.
    """
    ours = np.asarray(ours, dtype=float)
    ref = np.asarray(ref, dtype=float)
    err = float(np.max(_dev(ours, ref, scale))) if ref.size else 0.0
    per = joint_errors(name, ours, ref, scale)
    names = chain.joint_names
    rows = [j for j, n in enumerate(chain.joint_nv) if n > 0]      # joints with coordinates of their own
    n_joints = len(rows)
    if per is not None:
        per = per_joint(chain, per)
    depth = joint_depths(chain)
    deviating = [] if per is None else [names[j] for j in rows if per[j] > tolerance]
    first = min(deviating, key=lambda n: (depth[chain.index(n)], chain.index(n))) if deviating else None
    deepest = max(deviating, key=lambda n: (depth[chain.index(n)], -chain.index(n))) if deviating else None
    kind, phrase = _pattern(name, ours, ref, scale, tolerance)
    if kind == "entries_negated" and per is not None:
        idx = [int(s) for s in phrase.split("entries ", 1)[1].split(", ")]
        phrase = "the entries of joint(s) " + ", ".join(_label(chain, i) for i in idx) + " are negated, the rest agree"
    where = ""
    if per is not None:
        if not deviating:
            where = "no single joint's entries exceed the tolerance"
        elif len(deviating) == n_joints:
            where = f"every joint's entries deviate (largest at `{names[int(np.argmax(per))]}`)"
        else:
            where = ("deviates in the entries of " + ", ".join(f"`{n}`" for n in deviating)
                     + f" (first from the root `{first}`, deepest `{deepest}`)")
    sentence = f"{name}: largest error {err:.1e}; {phrase}" + (f"; {where}" if where else "")
    return {"quantity": name, "max_rel_error": err,
            "joint_errors": None if per is None else {names[j]: float(per[j]) for j in rows},
            "deviating": deviating, "first_joint": first, "deepest_joint": deepest, "pattern": kind,
            "sentence": sentence}


def parts(name: str, ours: dict, ref: dict, inputs: dict, scale: float, tolerance: float) -> str | None:
    """For ``inverse_dynamics`` / ``bias_force``: which part of ``tau = M a + (h - g) + g`` deviates.

    Uses the implementation's own ``M``, ``h``, ``g`` (whichever it gives);
    ``None`` when it gives too few of them to tell.
    """
    if name not in ("inverse_dynamics", "bias_force"):
        return None
    pieces = []
    a = inputs["a"]
    if name == "inverse_dynamics" and "bias_force" in ours:
        inertial = ours[name] - ours["bias_force"]
        pieces.append(("inertial part tau - h = M a", inertial,
                       (ref["mass_matrix"] @ a[..., None])[..., 0]))
    elif name == "inverse_dynamics" and "mass_matrix" in ours:
        pieces.append(("inertial part M a (from its M)", (ours["mass_matrix"] @ a[..., None])[..., 0],
                       (ref["mass_matrix"] @ a[..., None])[..., 0]))
    if "bias_force" in ours and "gravity_torque" in ours and "bias_force" in ref and "gravity_torque" in ref:
        pieces.append(("velocity terms h - g = C v", ours["bias_force"] - ours["gravity_torque"],
                       ref["bias_force"] - ref["gravity_torque"]))
    if "gravity_torque" in ours and "gravity_torque" in ref:
        pieces.append(("static part g", ours["gravity_torque"], ref["gravity_torque"]))
    if len(pieces) < 2:
        return None
    said = []
    for label, x, y in pieces:
        e = float(np.max(_dev(x, y, scale)))
        said.append(f"{label} {'deviates' if e > tolerance else 'agrees'} ({e:.1e})")
    return f"{name}: " + "; ".join(said)
