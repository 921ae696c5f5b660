"""The readings of the importer bugs people make: each function proposes the candidates of one catalogue id.

Like :mod:`.readings` (``propose(chain, layout, ctx)`` yields :class:`~.candidate.Candidate` s), for the
mistakes a URDF importer written by hand makes, each a URDF edit or an output transform
(:mod:`.importer_transforms`), fitted only where the value is physical:

* ``joint_rpy_ignored``: a joint origin's ``rpy`` ignored (set to zero), per joint and on every joint;
* ``axis_unnormalised``: an axis that is not a unit vector used as written -- the joint turns ``|a|``
  times its coordinate (:class:`~.importer_transforms.CoordinateScale`); only for the joints whose file axis
  is not unit, the loader's warning quoted as evidence;
* ``mass_unit``: masses read in another unit (grams as kilograms or the reverse: times 1000 or 1/1000),
  the inertia kept or scaled with them, on every link; one link written in grams (times 1000);
* ``inertia_permuted``: two of a link's principal entries ``ixx``, ``iyy``, ``izz`` exchanged (the products
  kept), per link and on every link;
* ``com_frame``: a link's centre of mass taken in the wrong frame -- its inertial placed in the parent
  link's frame (the joint origin dropped for it), or its offset not rotated by the joint origin's ``rpy``;
* ``joint_frozen``: a joint made fixed at zero, its rows and columns zero (proposed where the
  implementation's outputs are zero in that joint's rows);
* ``joint_type``: a revolute (or continuous) joint read as prismatic, or a prismatic one as revolute;
* ``axis_cardinal``: a non-cardinal axis mishandled -- snapped to the nearest coordinate axis, or replaced
  by ``z`` after rotating the joint frame (the child link's frame with it) by the rotation taking ``z`` to the
  axis, or by ``|a|`` rad about it (an angle-axis read from the axis vector itself);
* ``coriolis_factorization``: ``C`` another valid factorization of the velocity terms (``C v`` agrees,
  ``dM/dt - 2 C`` is not skew);
* ``coriolis_scale``: ``C`` scaled (``1/2``: the Christoffel symbols' half missing; ``2``), with the factor.
"""

from __future__ import annotations

import itertools
import math
import warnings
from xml.etree import ElementTree as ET

import numpy as np

from ..model.frames import rpy_matrix
from . import variants as vr
from .._text import quoted
from .candidate import Candidate, link_focus, moving_links, subtree_matters
from .importer_transforms import CoordinateScale, CoriolisScale, Frozen, SameProduct
from .predict import coordinate_joints, dof_axes, single_joints

__all__ = ["joint_rpy_ignored", "axis_unnormalised", "mass_unit", "inertia_permuted", "com_frame", "joint_frozen",
           "joint_type", "axis_cardinal", "coriolis_factorization", "coriolis_scale", "CORIOLIS_FACTORS"]

#: The factors of C an importer's known mistakes give: the half of the Christoffel symbols dropped, or doubled.
CORIOLIS_FACTORS = (2.0, 0.5)
_AXIS_TOL = 1e-6


def _focus(ctx, name: str) -> int:
    return 0 if name in ctx.deviating or not ctx.deviating else 1


def joint_rpy_ignored(chain, layout, ctx):
    edits, names = [], []
    for name, joint in layout.model.joints.items():
        if not any(joint.rpy) or not subtree_matters(layout, joint):
            continue
        e = vr.set_joint_rpy(name, (0.0, 0.0, 0.0))
        edits.append(e)
        names.append(name)
        yield Candidate("joint_rpy_ignored", (name,), f"joint `{name}`'s origin rpy ({_rpy(joint.rpy)}) is ignored",
                        edits=(e,), keys=frozenset({("joint", name)}), priority=_focus(ctx, name))
    if len(edits) > 1:
        yield Candidate("joint_rpy_ignored", tuple(names), f"every joint origin's rpy is ignored ({quoted(names)})",
                        edits=tuple(edits), keys=frozenset(("joint", n) for n in names), priority=0)


def _rpy(rpy) -> str:
    return " ".join(f"{x:.4g}" for x in rpy)


def _file_axes(chain) -> dict:
    """Joint -> its ``<axis xyz>`` as written (not normalised), for the joints that have one."""
    out: dict = {}
    try:
        root = ET.fromstring(chain.urdf_text)
    except ET.ParseError:
        return out
    for el in root:
        if el.tag.rsplit("}", 1)[-1] == "joint" and el.get("type") not in ("fixed", "floating", None):
            ax = next((c for c in el if c.tag.rsplit("}", 1)[-1] == "axis"), None)
            xyz = ax.get("xyz") if ax is not None else None
            if xyz:
                try:
                    out[el.get("name")] = np.array([float(x) for x in xyz.split()])
                except ValueError:
                    continue
    return out


def axis_unnormalised(chain, layout, ctx):
    raw = _file_axes(chain)
    column = {chain.joint_names[j]: chain.v_index[j] for j in single_joints(chain)}
    qcol = {chain.joint_names[j]: chain.q_index[j] for j in single_joints(chain)}
    found = []
    for name, a in raw.items():
        norm = float(np.linalg.norm(a)) if a.shape == (3,) else 1.0
        if name in column and abs(norm - 1.0) > _AXIS_TOL:
            found.append((name, norm))
    for group in ([f] for f in found) if len(found) < 2 else [[f] for f in found] + [found]:
        k, qk = np.ones(chain.nv), np.ones(chain.nq)
        for name, norm in group:
            k[column[name]], qk[qcol[name]] = norm, norm
        names = tuple(n for n, _ in group)
        said = ", ".join(f"`{n}` |a| = {norm:.6g}" for n, norm in group)
        warned = [f"the loader warned: \u201c{' '.join(str(w).split())}\u201d" for w in chain.diagnostics
                  if "not a unit vector" in str(w) and any(f"'{n}'" in str(w) or f'"{n}"' in str(w) for n in names)]
        yield Candidate("axis_unnormalised", names, f"the axis of {'joint' if len(names) == 1 else 'joints'} "
                        f"{quoted(names)} is used as written, not normalised ({said}): the joint turns |a| times "
                        "its coordinate", transforms=(CoordinateScale(k, qk),),
                        keys=frozenset({("coordinates", "scale")}), priority=0, evidence=tuple(warned[:2]))


def _links_with_mass(layout):
    return [(n, link) for n, link in moving_links(layout)]


def _edit_link(link_name, link, mass=None, inertia=None, xyz=None):
    return vr.set_inertial(link_name, link.mass if mass is None else mass, link.com_xyz if xyz is None else xyz,
                           link.com_rpy, link.inertia if inertia is None else inertia)


def mass_unit(chain, layout, ctx):
    links = _links_with_mass(layout)
    if not links:
        return
    for f, unit in ((1e-3, "the masses in kg read as grams (1/1000)"), (1e3, "the masses in grams read as kg (x 1000)")):
        for scaled, how in ((False, "the inertia kept"), (True, "the inertia scaled with them")):
            def edit(n, link, f=f, scaled=scaled):
                return _edit_link(n, link, mass=link.mass * f,
                                  inertia=np.asarray(link.inertia) * f if scaled else None)
            names = [n for n, _ in links]
            yield Candidate("mass_unit", tuple(names), f"every link's mass is in another unit: {unit}, {how}",
                            edits=tuple(edit(n, link) for n, link in links),
                            keys=frozenset(("link", n) for n in names), priority=0)
            for n, link in links:
                if f < 1 or link_focus(layout, ctx, n) or len(links) == 1:    # one link: written in grams
                    continue
                yield Candidate("mass_unit", (n,), f"link `{n}`'s mass is in another unit: {unit} "
                                f"({link.mass:g} -> {link.mass * f:g} kg), {how}", edits=(edit(n, link),),
                                keys=frozenset({("link", n)}), priority=0)


#: The exchanges of two principal entries (positions of ixx, iyy, izz read as each).
_DIAGONALS = tuple(p for p in itertools.permutations(range(3)) if sum(i != j for i, j in enumerate(p)) == 2)
_AXES = "xyz"


def _permuted(I, p) -> np.ndarray:
    J = np.array(I, dtype=float)
    d = np.diag(J)[list(p)]
    J[range(3), range(3)] = d
    return J


def inertia_permuted(chain, layout, ctx):
    links = [(n, link) for n, link in moving_links(layout)
             if np.ptp(np.diag(np.asarray(link.inertia, dtype=float))) > 1e-12 * max(1.0, np.max(np.abs(link.inertia)))]
    for p in _DIAGONALS:
        words = ", ".join(f"i{_AXES[i]}{_AXES[i]} as i{_AXES[j]}{_AXES[j]}" for i, j in enumerate(p) if i != j)
        edits = []
        for n, link in links:
            e = _edit_link(n, link, inertia=_permuted(link.inertia, p))
            edits.append(e)
            yield Candidate("inertia_permuted", (n,), f"link `{n}`'s inertia entries are exchanged ({words}; the "
                            "products of inertia kept)", edits=(e,), keys=frozenset({("link", n)}),
                            priority=link_focus(layout, ctx, n))
        if len(edits) > 1:
            names = [n for n, _ in links]
            yield Candidate("inertia_permuted", tuple(names), f"every link's inertia entries are exchanged ({words})",
                            edits=tuple(edits), keys=frozenset(("link", n) for n in names), priority=0)


def com_frame(chain, layout, ctx):
    model = layout.model
    readings: dict[str, list] = {"parent": [], "unrotated": []}
    for n, link in moving_links(layout):
        jn = layout.parent_joint.get(n)
        if jn is None or model.joints[jn].type == "fixed":
            continue
        joint = model.joints[jn]
        R, p = rpy_matrix(joint.rpy), np.asarray(joint.xyz, dtype=float)
        c = np.asarray(link.com_xyz, dtype=float)
        if any(joint.xyz) or any(joint.rpy):
            readings["parent"].append((n, vr.move_inertial_by(n, model, R.T, -R.T @ p),
                                       f"link `{n}`'s inertial is placed in its parent's frame (joint `{jn}`'s origin "
                                       "dropped for it)"))
        if any(joint.rpy) and np.any(c) and not np.allclose(R.T @ c, c, rtol=0, atol=1e-12):
            readings["unrotated"].append((n, _edit_link(n, link, xyz=R.T @ c),
                                          f"link `{n}`'s centre of mass offset is not rotated by joint `{jn}`'s "
                                          "origin rpy (taken along the parent's axes)"))
    for kind, found in readings.items():
        for n, e, words in found:
            yield Candidate("com_frame", (n,), words, edits=(e,), keys=frozenset({("link", n)}),
                            priority=link_focus(layout, ctx, n))
        if len(found) > 1:
            names = [n for n, _, _ in found]
            words = ("every link's inertial is placed in its parent's frame" if kind == "parent" else
                     "every link's centre of mass offset is not rotated by its joint's origin rpy")
            yield Candidate("com_frame", tuple(names), f"{words} ({quoted(names)})", edits=tuple(e for _, e, _ in found),
                            keys=frozenset(("link", n) for n in names), priority=0)


def joint_frozen(chain, layout, ctx):
    owner = coordinate_joints(chain)
    zero = set()
    for name in ctx.failing:
        ours = ctx.ours.get(name)
        if ours is None:
            continue
        for ax in dof_axes(name):
            x = np.moveaxis(np.asarray(ours, dtype=float), ax, -1)
            flat = np.abs(x.reshape(-1, x.shape[-1]))
            zero |= {int(owner[i]) for i in np.flatnonzero(np.max(flat, axis=0) == 0.0)}
    for j in sorted(zero):
        name = chain.joint_names[j]
        if chain.joint_nv[j] != 1 or name not in layout.model.joints:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                variant = vr.variant_chain(chain, (vr.set_joint_type(name, "fixed"),))
            except Exception:  # noqa: BLE001 - a model the loader refuses without the joint: no reading
                continue
        if variant.dof == 0:
            continue
        kind = layout.model.joints[name].type
        yield Candidate("joint_frozen", (name,), f"{kind} joint `{name}` is frozen (a fixed joint at its zero "
                        "position): its rows and columns are zero", transforms=(Frozen(chain, variant),),
                        keys=frozenset({("joint", name), ("frozen",)}), priority=0,
                        note="the implementation's outputs are zero in that joint's entries")


def joint_type(chain, layout, ctx):
    for name, joint in layout.model.joints.items():
        if joint.type not in ("revolute", "continuous", "prismatic") or not subtree_matters(layout, joint):
            continue
        other = "prismatic" if joint.type != "prismatic" else "revolute"
        yield Candidate("joint_type", (name,), f"{joint.type} joint `{name}` is read as {other}",
                        edits=(vr.set_joint_type(name, other),), keys=frozenset({("joint", name)}),
                        priority=_focus(ctx, name))


def _to_z(a) -> np.ndarray:
    """The rotation taking ``z`` onto the unit vector ``a`` (the smallest one)."""
    z = np.array([0.0, 0.0, 1.0])
    v, c = np.cross(z, a), float(z @ a)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1.0 + c)


def _angle_axis(u, angle) -> np.ndarray:
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * K @ K


def axis_cardinal(chain, layout, ctx):
    raw = _file_axes(chain)
    every: dict = {"snapped": [], "to_z": [], "angle": []}
    for name, joint in layout.model.joints.items():
        a = np.asarray(joint.axis, dtype=float)
        if joint.type in ("fixed", "floating", "planar") or np.count_nonzero(np.abs(a) > 1e-12) < 2:
            continue
        pri = _focus(ctx, name)
        i = int(np.argmax(np.abs(a)))
        snapped = np.zeros(3)
        snapped[i] = math.copysign(1.0, a[i])
        e: tuple[vr.Edit, ...] = (vr.set_axis(name, snapped),)
        every["snapped"].append((name, e))
        yield Candidate("axis_cardinal", (name,), f"joint `{name}`'s non-cardinal axis ({_rpy(a)}) is snapped to the "
                        f"nearest coordinate axis ({_rpy(snapped)})", edits=e, keys=frozenset({("joint", name)}),
                        priority=pri)
        R0 = rpy_matrix(joint.rpy)
        norm = float(np.linalg.norm(raw.get(name, a)))
        for kind, R, words in (("to_z", _to_z(a), "the rotation taking z onto the axis"),
                               ("angle", _angle_axis(a, norm), f"{norm:.4g} rad (the axis vector's norm) about the "
                                                               "axis")):
            e = (vr.set_joint_origin(name, joint.xyz, vr.rpy_from_matrix(R0 @ R)), vr.set_axis(name, (0.0, 0.0, 1.0)))
            every[kind].append((name, e))
            yield Candidate("axis_cardinal", (name,), f"joint `{name}`'s non-cardinal axis ({_rpy(a)}) is replaced by "
                            f"z after rotating the joint frame by {words} (the child link's frame rotated with it)",
                            edits=e, keys=frozenset({("joint", name)}), priority=pri)
    said = {"snapped": "snapped to the nearest coordinate axis",
            "to_z": "replaced by z after rotating the joint frame by the rotation taking z onto the axis",
            "angle": "replaced by z after rotating the joint frame by the axis vector's norm (rad) about it"}
    for kind, found in every.items():
        if len(found) > 1:
            names = [n for n, _ in found]
            yield Candidate("axis_cardinal", tuple(names), f"every non-cardinal joint axis is {said[kind]} "
                            f"({quoted(names)})", edits=tuple(e for _, es in found for e in es),
                            keys=frozenset(("joint", n) for n in names), priority=0)


def coriolis_factorization(chain, layout, ctx):
    if "coriolis_matrix" not in ctx.failing:
        return
    ours, v = np.asarray(ctx.ours["coriolis_matrix"], dtype=float), ctx.inputs["v"]
    C = ctx.ref["coriolis_matrix"]
    note = ""
    try:
        dM = ctx.base.reference.evaluate(ctx.inputs["q"], quantities=("dM_dq",))["dM_dq"]
        Mdot = np.einsum("bijk,bk->bij", dM, v)
        N = Mdot - 2.0 * ours
        skew = float(np.max(np.abs(N + np.swapaxes(N, -1, -2)))) / max(ctx.scale["coriolis_matrix"], 1e-300)
        sym = float(np.max(np.abs(Mdot - ours - np.swapaxes(ours, -1, -2)))) / max(ctx.scale["coriolis_matrix"], 1e-300)
        note = (f"the factorization differs from Pinocchio's: dM/dt - 2 C is not skew-symmetric (|N + N^T| up to "
                f"{skew:.2g} of the scale; dM/dt = C + C^T fails by {sym:.2g})" if skew > ctx.tolerance else
                "the factorization differs from Pinocchio's, and dM/dt - 2 C is skew-symmetric too")
    except Exception:  # noqa: BLE001 - without dM/dq the skew test is not said
        pass
    r = float(np.max(np.abs((ours - C) @ v[..., None]))) / max(ctx.scale["coriolis_matrix"] * float(np.max(np.abs(v))),
                                                                1e-300)
    yield Candidate("coriolis_factorization", (), f"the Coriolis matrix is another factorization of the velocity "
                    f"terms: C v agrees with Pinocchio's (to {r:.1e} of the scale times |v|)",
                    transforms=(SameProduct(),), keys=frozenset({("coriolis",)}), priority=0, note=note)


def coriolis_scale(chain, layout, ctx):
    if "coriolis_matrix" not in ctx.failing:
        return
    c = CoriolisScale.estimate(ctx.base, ctx.fit)
    for f in CORIOLIS_FACTORS:
        words = "the half of the Christoffel symbols missing" if f == 2.0 else "the Christoffel symbols' half applied twice"
        yield Candidate("coriolis_scale", (), f"the Coriolis matrix is scaled by {f:g} ({words})",
                        transforms=(CoriolisScale(f),), keys=frozenset({("coriolis",)}), priority=0)
    if c is not None and np.isfinite(c) and all(not math.isclose(c, f, rel_tol=1e-9) for f in CORIOLIS_FACTORS + (1.0,)):
        yield Candidate("coriolis_scale", (), f"the Coriolis matrix is scaled by {c:.9g} (fitted)",
                        transforms=(CoriolisScale(c),), keys=frozenset({("coriolis",)}), priority=1, fitted=1,
                        admissible=False, inadmissible=f"a factor {c:.6g} of C is none of the known mistakes "
                        f"({', '.join(f'{f:g}' for f in CORIOLIS_FACTORS)})")
