"""The readings of the catalogue: each function proposes the candidates of one hypothesis for a robot.

``propose(chain, layout, ctx)`` yields :class:`~.candidate.Candidate` s of
one catalogue id (the registry, :data:`.catalogue.REGISTRY`, names which
function proposes which id): the URDF edits or output transforms that spell
out one importer's reading of the file -- an axis reversed, an inertial
rotation dropped, fixed bodies re-hung, gravity of another sign or
magnitude, the joints permuted, an armature, single precision. The
inertia repairs a peer makes to inertias it judges invalid are in
:mod:`.repairs`.

On a free base (``floating_base=True``) the URDF variants are loaded with
the same free base; the coordinate transforms (``axis_sign`` in the
projection, ``joint_order``, ``armature``) act on the 1-DoF joints'
coordinates only: the free joint's 6 velocity coordinates are never negated,
permuted or given an armature one by one. With coupled mimic joints
(``mimic=True``) the variants stay coupled and the coordinate maps act on
the independent joints' coordinates (a reversed master reverses its mimic
joints' velocities with it); a URDF edit of a mimic joint (its axis, its
origin) is a variant like any other.

Fitted values are checked against their physical range: a negative
armature, or a gravity whose magnitude is none of :data:`STANDARD_GRAVITY`,
makes the candidate inadmissible (listed, never an explanation).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from ..model.frames import rpy_matrix
from . import variants as vr
from .._text import quoted
from .candidate import Candidate, free_kept, link_focus, moving_links, negative_axis, subtree_matters
from .predict import Armature, Coordinates, EnergyOffset, free_coordinates, single_joints

__all__ = ["axis_sign", "inertial_rotation", "fused_inertia", "inertia_frame", "missing_inertial", "fixed_bodies", "joint_origin",
           "energy_zero", "gravity", "joint_order", "armature", "precision", "STANDARD_GRAVITY",
           "FIT_RTOL_ARMATURE"]

#: An estimated armature below this fraction of max|M| is taken as zero (no armature at that joint).
FIT_RTOL_ARMATURE = 1e-9

#: Gravity magnitudes importers use (m/s^2).
STANDARD_GRAVITY = (9.80665, 9.81, 9.8, 10.0)


def axis_sign(chain, layout, ctx):
    joints = layout.model.joints
    singles = single_joints(chain)
    column = {chain.joint_names[j]: chain.v_index[j] for j in singles}     # the joints with a coordinate of their own
    moving = [n for n in chain.joint_names if n in joints]                 # every joint of the file (mimic ones too)
    focus = set(ctx.deviating)
    kept = free_kept(chain)
    negative_all = [n for n in moving if negative_axis(joints[n].axis)]
    negative = [n for n in negative_all if n in column]
    for n in moving:
        pri = 0 if n in focus else 1
        if n in column:
            d = np.ones(chain.dof)
            d[column[n]] = -1.0
            yield Candidate("axis_sign", (n,), f"joint `{n}`'s axis is reversed in the projection (its motion "
                            f"subspace: velocity coordinate and generalized force negated, the placement kept{kept})",
                            transforms=(Coordinates(sign=d),), keys=frozenset({("coordinates", "sign")}), priority=pri,
                            note=("the implementation loses the sign of this negative joint axis in the dynamics"
                                  if n in negative else ""))
        yield Candidate("axis_sign", (n,), f"joint `{n}`'s axis is reversed in the kinematics (the URDF axis "
                        "negated)", edits=(vr.set_axis(n, -np.asarray(joints[n].axis)),),
                        keys=frozenset({("joint", n)}), priority=pri)
    if len(negative) > 1:
        d = np.ones(chain.dof)
        d[[column[n] for n in negative]] = -1.0
        yield Candidate("axis_sign", tuple(negative), f"the axes of joints {quoted(negative)} (every joint with a "
                        f"negative axis) are reversed in the projection (their motion subspaces{kept})",
                        transforms=(Coordinates(sign=d),), keys=frozenset({("coordinates", "sign")}), priority=0,
                        note="the implementation loses the sign of negative joint axes in the dynamics")
    if len(negative_all) > 1:
        yield Candidate("axis_sign", tuple(negative_all), f"the axes of joints {quoted(negative_all)} (every joint with a "
                        "negative axis) are reversed in the kinematics",
                        edits=tuple(vr.set_axis(n, -np.asarray(joints[n].axis)) for n in negative_all),
                        keys=frozenset(("joint", n) for n in negative_all), priority=0,
                        note="the implementation reads negative joint axes as positive")
    est = ctx.sign_estimate
    if est is not None and np.count_nonzero(est < 0) > 1:
        owner = {i: n for n, i in column.items()}
        for d in ([est, -est] if ctx.sign_estimate_relative else [est]):
            flipped = [owner[i] for i in range(chain.dof) if d[i] < 0 and i in owner]
            if not flipped or sorted(flipped) == sorted(negative) or len(flipped) == chain.dof and chain.dof == 1:
                continue
            yield Candidate("axis_sign", tuple(flipped), f"the axes of joints {quoted(flipped)} are reversed in the "
                            f"projection (signs estimated from the outputs{kept})",
                            transforms=(Coordinates(sign=d),), keys=frozenset({("coordinates", "sign")}), priority=0)


def inertial_rotation(chain, layout, ctx):
    targets = []
    for name, link in moving_links(layout, with_mass=False):
        I = np.asarray(link.inertia)
        if not np.any(link.com_rpy) or np.allclose(I, I[0, 0] * np.eye(3), rtol=0, atol=1e-15 * max(1.0, abs(I[0, 0]))):
            continue
        targets.append((name, link))
    ignored = {n: vr.set_inertial(n, l.mass, l.com_xyz, (0, 0, 0), l.inertia) for n, l in targets}
    transposed = {n: vr.set_inertial(n, l.mass, l.com_xyz, vr.rpy_from_matrix(rpy_matrix(l.com_rpy).T), l.inertia)
                  for n, l in targets}
    for n, _ in targets:
        pri = link_focus(layout, ctx, n)
        yield Candidate("inertial_rotation", (n,), f"link `{n}`'s inertial rpy is ignored", edits=(ignored[n],),
                        keys=frozenset({("link", n)}), priority=pri)
        yield Candidate("inertial_rotation", (n,), f"link `{n}`'s inertial rotation is applied transposed",
                        edits=(transposed[n],), keys=frozenset({("link", n)}), priority=pri)
    if len(targets) > 1:
        names = [n for n, _ in targets]
        keys = frozenset(("link", n) for n in names)
        yield Candidate("inertial_rotation", tuple(names), f"every link's inertial rpy is ignored ({quoted(names)})",
                        edits=tuple(ignored.values()), keys=keys, priority=0)
        yield Candidate("inertial_rotation", tuple(names), f"every link's inertial rotation is applied transposed "
                        f"({quoted(names)})", edits=tuple(transposed.values()), keys=keys, priority=0)


def fused_inertia(chain, layout, ctx):
    """A body fixed to a moving one, fused into it with its inertia rotated wrongly: with ``R`` the rotation of its
    inertial frame in the moving body's frame (the fixed joints' rpy, then the inertial rpy), the fused rotational
    inertia is ``R I R^T`` (only bodies whose fixed joints rotate: an inertial rpy alone is ``inertial_rotation``'s); the readings take ``I`` unrotated, the symmetric part of ``R I`` (which is also that
    of ``I R^T``: the half-rotated product, made symmetric), or ``R^T I R`` (the rotation inverted)."""
    readings = (("unrotated (I taken in the moving body's frame as written)", lambda R, I: I),
                ("as the symmetric part of R I (= that of I R^T) instead of R I R^T", lambda R, I: 0.5 * (R @ I + I @ R.T)),
                ("with the rotation inverted (R^T I R instead of R I R^T)", lambda R, I: R.T @ I @ R))
    found = []
    for name, link in moving_links(layout):
        R_fix, _, crossed = layout.fixed_offset(name)
        I = np.asarray(link.inertia, dtype=float)
        R = R_fix @ rpy_matrix(link.com_rpy)
        if not crossed or np.allclose(I, I[0, 0] * np.eye(3), rtol=0, atol=1e-15 * max(1.0, abs(I[0, 0]))) \
                or np.allclose(R_fix, np.eye(3), rtol=0, atol=1e-12):
            continue                     # no fixed joint that rotates: inertial_rotation's readings
        found.append((name, link, R_fix, R, I, crossed))
    scale = lambda I: 1e-12 * max(1.0, float(np.max(np.abs(I))))  # noqa: E731
    for words, fn in readings:
        edits = []
        for name, link, R_fix, R, I, crossed in found:
            J = fn(R, I)
            if np.allclose(J, R @ I @ R.T, rtol=0, atol=scale(I)):
                continue
            # the wrong inertia, in the moving body's frame: the inertial frame's rotation cancels the fixed joints'
            e = vr.set_inertial(name, link.mass, link.com_xyz, vr.rpy_from_matrix(R_fix.T), J)
            edits.append((name, e))
            yield Candidate("fused_inertia", (name,), f"link `{name}`, fixed to its moving body through "
                            f"{quoted(crossed)}, is fused into it with its rotational inertia {words}", edits=(e,),
                            keys=frozenset({("link", name)}), priority=link_focus(layout, ctx, name),
                            note="the static body merged into its parent by an importer")
        if len(edits) > 1:
            names = [n for n, _ in edits]
            yield Candidate("fused_inertia", tuple(names), f"every fixed body ({quoted(names)}) is fused into its "
                            f"moving body with its rotational inertia {words}", edits=tuple(e for _, e in edits),
                            keys=frozenset(("link", n) for n in names), priority=0)


def inertia_frame(chain, layout, ctx):
    moved: dict[int, dict] = {+1: {}, -1: {}}
    for name, link in moving_links(layout):
        c = np.asarray(link.com_xyz, dtype=float)
        if not np.any(c):
            continue
        Rc = rpy_matrix(link.com_rpy)
        I_link = Rc @ np.asarray(link.inertia) @ Rc.T
        shift = link.mass * (c @ c * np.eye(3) - np.outer(c, c))
        for s in (+1, -1):
            moved[s][name] = vr.set_inertial(name, link.mass, c, (0, 0, 0), I_link + s * shift)
    words = {-1: "is read as about the link origin instead of its centre of mass",
             +1: "is moved by the parallel-axis term twice"}
    for s in (-1, +1):
        for n, e in moved[s].items():
            yield Candidate("inertia_frame", (n,), f"link `{n}`'s rotational inertia {words[s]}", edits=(e,),
                            keys=frozenset({("link", n)}), priority=link_focus(layout, ctx, n))
        if len(moved[s]) > 1:
            names = list(moved[s])
            yield Candidate("inertia_frame", tuple(names), f"every link's rotational inertia {words[s]} "
                            f"({quoted(names)})", edits=tuple(moved[s].values()),
                            keys=frozenset(("link", n) for n in names), priority=0)


def missing_inertial(chain, layout, ctx):
    bare = [n for n, l in layout.model.links.items() if layout.moving(n) and not l.has_inertial]
    for n in bare:
        yield Candidate("missing_inertial", (n,), f"link `{n}` (no <inertial>) is given 1 kg and unit inertia at "
                        "its origin", edits=(vr.default_inertial(n),), keys=frozenset({("link", n)}), priority=0,
                        note="as some importers do for a link without <inertial>")
    if len(bare) > 1:
        yield Candidate("missing_inertial", tuple(bare), f"every link without <inertial> ({quoted(bare)}) is given "
                        "1 kg and unit inertia at its origin", edits=tuple(vr.default_inertial(n) for n in bare),
                        keys=frozenset(("link", n) for n in bare), priority=0)
    for n, _ in moving_links(layout):
        yield Candidate("missing_inertial", (n,), f"link `{n}`'s <inertial> is dropped", edits=(vr.drop_inertial(n),),
                        keys=frozenset({("link", n)}), priority=link_focus(layout, ctx, n))


def fixed_bodies(chain, layout, ctx):
    """The readings of the bodies attached through fixed joints, each a step below, in this order."""
    for step in (_welded_dropped, _off_path_dropped, _siblings_hung, _segment_twice, _placed_from_moving_body,
                 _offset_dropped_for_inertia):
        yield from step(chain, layout, ctx)


def _welded_dropped(chain, layout, ctx):
    """Every body attached through a fixed joint dropped."""
    model = layout.model
    welded = [n for n, l in model.links.items() if layout.moving(n) and l.has_inertial and l.mass > 0
              and n in layout.parent_joint and model.joints[layout.parent_joint[n]].type == "fixed"]
    if welded:
        yield Candidate("fixed_bodies", tuple(welded), f"every body attached through a fixed joint is dropped "
                        f"({quoted(welded)})", edits=tuple(vr.drop_inertial(n) for n in welded),
                        keys=frozenset(("link", n) for n in welded), priority=0)


def _off_path_dropped(chain, layout, ctx):
    """Off the root-to-tip path: one tip per leaf that ends the longest paths (at most 4 tips)."""
    model = layout.model
    heavy = {n for n, _ in moving_links(layout)}
    tips = sorted(layout.leaves, key=lambda n: -len(layout.path_to(n)))[:4]
    seen = set()
    for tip in tips:
        on = set(layout.path_to(tip))
        off = tuple(sorted(heavy - on, key=list(model.links).index))
        if not off or off in seen:
            continue
        seen.add(off)
        yield Candidate("fixed_bodies", off, f"the links off the root-to-tip path to `{tip}` ({quoted(off)}) are "
                        "dropped", edits=tuple(vr.drop_inertial(n) for n in off),
                        keys=frozenset(("link", n) for n in off), priority=0,
                        note=f"as a serial-chain reader from the root to `{tip}` does")


def _siblings_hung(chain, layout, ctx):
    """Sibling fixed bodies hung one on the other (document order): on the sibling itself, or on the last link
    of the sibling's branch (the depth-first order of the links read as one chain); then the same reading on
    every moving body at once (a reader's rule applies to every link)."""
    model = layout.model
    every = []
    for link in model.links:
        kids = [j for j in model.children()[link] if j.type == "fixed"]
        pairs = [(a, b) for a, b in zip(kids, kids[1:]) if subtree_matters(layout, b)]    # a massless leaf moved: no effect
        if not pairs or not (layout.moving(link) or any(subtree_matters(layout, b) for _, b in pairs)):
            continue
        if layout.moving(link):
            every.append(pairs)
        moved = tuple(b.child for _, b in pairs)
        keys = frozenset(("joint", b.name) for _, b in pairs)
        on_sibling = tuple(vr.set_parent(b.name, a.child) for a, b in pairs)
        on_branch = tuple(vr.set_parent(b.name, layout.last_of_branch(a.child)) for a, b in pairs)
        hung = ", ".join(f"{b.child} on {a.child}" for a, b in pairs)
        yield Candidate("fixed_bodies", moved, f"the bodies fixed side by side to `{link}` are hung one on the "
                        f"other ({hung})", edits=on_sibling, keys=keys,
                        priority=link_focus(layout, ctx, link),
                        note="sibling fixed bodies merged as if they were a chain")
        if any(layout.last_of_branch(a.child) != a.child for a, _ in pairs):
            order = ", ".join(f"{b.child} on {layout.last_of_branch(a.child)}" for a, b in pairs)
            yield Candidate("fixed_bodies", moved, f"the bodies fixed side by side to `{link}` are hung each on the "
                            f"end of the previous one's branch ({order})", edits=on_branch, keys=keys,
                            priority=link_focus(layout, ctx, link),
                            note="the links read in depth-first order as one chain")
    if len(every) > 1:
        pairs = [p for g in every for p in g]
        for how, target in (("sibling", lambda a: a.child), ("branch", lambda a: layout.last_of_branch(a.child))):
            moved = tuple(b.child for _, b in pairs)
            words = "on the sibling before it" if how == "sibling" else "on the end of the previous sibling's branch"
            yield Candidate("fixed_bodies", moved, f"every moving body's fixed links beside another one are hung "
                            f"{words} ({quoted(moved)})", edits=tuple(vr.set_parent(b.name, target(a)) for a, b in pairs),
                            keys=frozenset(("joint", b.name) for _, b in pairs), priority=0,
                            note="sibling fixed bodies merged as if they were a chain" if how == "sibling" else
                            "the links read in depth-first order as one chain")


def _segment_twice(chain, layout, ctx):
    """A fixed joint and its child link counted twice (the segment repeated after itself)."""
    for name, joint in layout.model.joints.items():
        if joint.type != "fixed" or not subtree_matters(layout, joint) or not (layout.moving(joint.child)
                                                                        or _has_moving_below(layout, joint.child)):
            continue
        same = name == joint.child
        yield Candidate("fixed_bodies", (name,), f"fixed joint `{name}` and its child link `{joint.child}` are counted "
                        "twice (the segment repeated after itself)", edits=(vr.repeat_segment(name, joint.child),),
                        keys=frozenset({("joint", name), ("link", joint.child)}),
                        priority=0 if same else link_focus(layout, ctx, joint.child),
                        note=("the joint has the name of its child link: a reader that looks names up in both the "
                              "joints and the links takes it as both" if same else ""))


def _placed_from_moving_body(chain, layout, ctx):
    """A moving joint hanging from a fixed link: placed from the frame of its moving body (or of the root), the
    fixed joints in between skipped -- the joint hung directly on that link, its origin kept (the fixed links
    keep their place and their mass); then every such joint at once."""
    model = layout.model
    skipped = []
    for name in chain.joint_names:
        if name not in model.joints:            # the free joint the loader adds: not in the file
            continue
        joint = model.joints[name]
        R, p, crossed = layout.fixed_offset(joint.parent)
        if not crossed or np.allclose(R, np.eye(3)) and not np.any(p):
            continue
        top = model.joints[crossed[-1]].parent
        e = vr.set_parent(name, top)
        if layout.moving(top):
            skipped.append((name, e))
        frame = "its moving body's frame" if layout.moving(top) else "the root's frame"
        yield Candidate("fixed_bodies", (name,), f"joint `{name}` is placed from {frame} (`{top}`), skipping the fixed "
                        f"joint(s) {quoted(crossed)} before it", edits=(e,), keys=frozenset({("joint", name)}),
                        priority=0 if name in ctx.deviating or not ctx.deviating else 1,
                        note="a fixed link between two moving joints: its offset is kept for its own mass but "
                             "lost for the joints that follow" if layout.moving(top) else
                             "a fixed mount below the first joint: its offset and rotation are lost")
    if len(skipped) > 1:
        names = [n for n, _ in skipped]
        yield Candidate("fixed_bodies", tuple(names), f"the joints {quoted(names)} are placed from their moving bodies' "
                        "frames, skipping the fixed joints before them",
                        edits=tuple(e for _, e in skipped),
                        keys=frozenset(("joint", n) for n in names), priority=0,
                        note="fixed links between moving joints: their offsets are lost for the joints that follow")


def _offset_dropped_for_inertia(chain, layout, ctx):
    """A fixed joint's offset dropped for its child's inertia (kept for what hangs below)."""
    model = layout.model
    for name, joint in model.joints.items():
        link = model.links[joint.child]
        if joint.type != "fixed" or not layout.moving(joint.child) or not link.has_inertial or link.mass == 0 \
                or not (any(joint.xyz) or any(joint.rpy)):
            continue
        R = rpy_matrix(joint.rpy)
        e = vr.move_inertial_by(joint.child, model, R.T, -R.T @ np.asarray(joint.xyz))
        yield Candidate("fixed_bodies", (joint.child,), f"fixed joint `{name}`'s offset is dropped for the "
                        f"inertia of its child `{joint.child}` (kept for what hangs below)", edits=(e,),
                        keys=frozenset({("link", joint.child)}), priority=link_focus(layout, ctx, joint.child))


def _has_moving_below(layout, link: str) -> bool:
    stack = [link]
    children = layout.model.children()
    while stack:
        for j in children[stack.pop()]:
            if j.type != "fixed":
                return True
            stack.append(j.child)
    return False


def joint_origin(chain, layout, ctx):
    readings = (("about moving axes (Rx Ry Rz instead of URDF's Rz Ry Rx)", vr.rpy_moving_axes),
                ("in the reverse order (as yaw, pitch, roll)", vr.rpy_reversed))
    focus = set(ctx.deviating)
    for words, fn in readings:
        edits, names = [], []
        for name, joint in layout.model.joints.items():
            if not any(joint.rpy) or not subtree_matters(layout, joint):
                continue
            R = fn(joint.rpy)
            if np.allclose(R, rpy_matrix(joint.rpy), rtol=0, atol=1e-12):
                continue
            e = vr.set_joint_rpy(name, vr.rpy_from_matrix(R))
            edits.append(e)
            names.append(name)
            yield Candidate("joint_origin", (name,), f"joint `{name}`'s origin rpy is read {words}", edits=(e,),
                            keys=frozenset({("joint", name)}), priority=0 if name in focus or not focus else 1)
        if len(edits) > 1:
            yield Candidate("joint_origin", tuple(names), f"every joint origin's rpy is read {words} ({quoted(names)})",
                            edits=tuple(edits), keys=frozenset(("joint", n) for n in names), priority=0)


def _root_fixed_energy(chain, layout) -> tuple[float, list[str]]:
    """``-sum m g . c`` of the links fixed to the root (through fixed joints), and their names."""
    model = layout.model
    children = model.children()
    g = np.asarray(chain.gravity, dtype=float)
    total, names = 0.0, []
    stack = [(model.root, np.eye(3), np.zeros(3))]
    while stack:
        link, R, p = stack.pop()
        ln = model.links[link]
        if ln.has_inertial and ln.mass > 0:
            c = R @ np.asarray(ln.com_xyz) + p
            total -= ln.mass * float(g @ c)
            names.append(link)
        for j in children[link]:
            if j.type == "fixed":
                stack.append((j.child, R @ rpy_matrix(j.rpy), R @ np.asarray(j.xyz) + p))
    return total, names


def energy_zero(chain, layout, ctx):
    c = ctx.energy_offset
    if c is None or abs(c) <= 1e-9 * max(ctx.scale.get("potential_energy", ctx.scale.get("hamiltonian", 1.0)), 1e-300):
        return
    # on a free base the bodies fixed to the root move: their energy is no constant
    e_root, roots = (0.0, []) if getattr(chain, "floating_base", False) else _root_fixed_energy(chain, layout)
    target: tuple[str, ...] = ()
    note = ""
    if roots and math.isclose(c, e_root, rel_tol=1e-6, abs_tol=1e-12):
        target, note = tuple(roots), (f"the offset is the potential energy of the bodies fixed to the root "
                                      f"({quoted(roots)}): the implementation's E_p includes them, Pinocchio's (and "
                                      "phasescrew's) counts only the bodies that move; they never move, so only the "
                                      "zero differs: leave them out of E_p to agree")
    elif ctx.home_energy is not None and math.isclose(c, -ctx.home_energy, rel_tol=1e-6, abs_tol=1e-12):
        note = "the offset puts the zero at q = 0"
    yield Candidate("energy_zero", target, f"the potential energy's zero is moved by {c:.6g} J",
                    transforms=(EnergyOffset(),), keys=frozenset({("energy_zero",)}), priority=0, note=note,
                    fitted=1)


def gravity(chain, layout, ctx):
    g0 = float(np.linalg.norm(chain.gravity))
    if g0 == 0:
        return
    factors = {-1.0: f"gravity is reversed ({g0:g} m/s^2 upwards)", 0.0: "gravity is zero"}
    for mag in STANDARD_GRAVITY:
        if not math.isclose(mag, g0, rel_tol=1e-12):
            factors[mag / g0] = f"gravity is {mag:g} m/s^2 instead of {g0:g}"
    c = ctx.gravity_estimate
    estimated = None                 # the factor fitted from the outputs, when no named one is it
    if c is not None and np.isfinite(c) and all(not math.isclose(c, f, rel_tol=1e-9, abs_tol=1e-12)
                                                for f in list(factors) + [1.0]):
        factors[c] = f"gravity is scaled by {c:.9g} (|g| = {c * g0:.9g} m/s^2)"
        estimated = c
    for f, words in factors.items():
        # a named factor stays unfitted when the estimate lands on it exactly (a reversed gravity estimated
        # as -1.0 to the last bit is the named reversal, not a fit)
        fitted = estimated is not None and f == estimated
        # a fitted gravity is physical only at a magnitude importers use (a scale of 1.2999 is no gravity)
        standard = not fitted or any(math.isclose(abs(f) * g0, mag, rel_tol=1e-9) for mag in STANDARD_GRAVITY)
        yield Candidate("gravity", (), words, gravity=f, keys=frozenset({("gravity",)}),
                        priority=0 if f == -1.0 or fitted else 1, fitted=int(fitted), admissible=standard,
                        inadmissible="" if standard else (f"the fitted |g| = {abs(f) * g0:.9g} m/s^2 is none of the "
                                                         "standard magnitudes "
                                                         f"{', '.join(f'{m:g}' for m in STANDARD_GRAVITY)}"))


def joint_order(chain, layout, ctx):
    singles = single_joints(chain)
    names = [chain.joint_names[j] for j in singles]
    n = len(names)
    if n < 2:
        return
    embed = _Embedding(chain, singles)
    orders = {}
    doc = [j for j in layout.model.joints if j in names]
    orders["document order of the URDF's <joint> elements"] = [names.index(j) for j in doc]
    orders["Pinocchio's joint order"] = [names.index(j) for j in ctx.pinocchio_order if j in names]
    orders["alphabetical order"] = sorted(range(n), key=lambda i: names[i])
    orders["reverse order"] = list(range(n))[::-1]
    if ctx.perm_estimate is not None and (matched := embed.restrict(ctx.perm_estimate)) is not None:
        orders["the order matched from the outputs"] = matched
    dev = [names.index(d) for d in ctx.deviating if d in names]
    pairs = list(itertools.combinations(dev, 2)) if len(dev) <= 6 else []
    seen = {tuple(range(n))}
    for words, perm in orders.items():
        if perm is None or tuple(perm) in seen or sorted(perm) != list(range(n)):
            continue
        seen.add(tuple(perm))
        yield from _perm_candidates(names, perm, f"in {words}", 0, embed)
    for i, j in pairs:
        perm = list(range(n))
        perm[i], perm[j] = j, i
        if tuple(perm) in seen:
            continue
        seen.add(tuple(perm))
        yield from _perm_candidates(names, perm, f"with `{names[i]}` and `{names[j]}` swapped", 0, embed,
                                    (names[i], names[j]))


class _Embedding:
    """A permutation of the 1-DoF joints as one of the velocity and of the configuration coordinates (the free
    joint's kept in place)."""

    def __init__(self, chain, singles) -> None:
        self.v = [chain.v_index[j] for j in singles]
        self.q = [chain.q_index[j] for j in singles]
        self.nv, self.nq = chain.dof, chain.nq
        self.kept = free_kept(chain)

    def __call__(self, perm) -> tuple[list, list]:
        pv, pq = list(range(self.nv)), list(range(self.nq))
        for i, p in enumerate(perm):
            pv[self.v[i]], pq[self.q[i]] = self.v[p], self.q[p]
        return pv, pq

    def restrict(self, full) -> list | None:
        """A permutation of every velocity coordinate as one of the 1-DoF joints (``None`` if it mixes others)."""
        at = {c: i for i, c in enumerate(self.v)}
        out = [at.get(int(full[c]), -1) for c in self.v]
        return out if sorted(out) == list(range(len(self.v))) else None


def _perm_candidates(names, perm, words, pri, embed, target=None):
    order = ", ".join(names[i] for i in perm)
    target = tuple(target or (names[i] for i, p in enumerate(perm) if p != i))
    keys = frozenset({("coordinates", "perm")})
    pv, pq = embed(perm)
    yield Candidate("joint_order", target, f"the outputs are {words} ({order}{embed.kept})",
                    transforms=(Coordinates(perm=pv, inputs_too=False, qperm=pq),), keys=keys, priority=pri)
    yield Candidate("joint_order", target, f"the inputs and outputs are {words} ({order}{embed.kept})",
                    transforms=(Coordinates(perm=pv, inputs_too=True, qperm=pq),), keys=keys, priority=pri)


def armature(chain, layout, ctx):
    a = ctx.armature_estimate
    if a is None:
        return
    free = free_coordinates(chain)
    big = (np.abs(a) > FIT_RTOL_ARMATURE * max(ctx.scale.get("mass_matrix", 1.0), 1e-300)) & ~free
    if not np.any(big):
        return
    coords = [(chain.joint_names[j], chain.v_index[j]) for j in single_joints(chain)]
    target = tuple(n for n, i in coords if big[i])
    values = ", ".join(f"`{n}` {a[i]:.4g}" for n, i in coords if big[i])
    if len(target) == len(coords) > 1 and np.all(np.abs(a[~free] - a[~free][0]) <= 1e-6 * abs(a[~free][0])):
        values = f"one value, {a[~free][0]:.4g}, at every joint"          # an engine's default armature
    negative = [f"`{n}` {a[i]:.4g}" for n, i in coords if big[i] and a[i] < 0]
    yield Candidate("armature", target, f"a rotor inertia (armature) is added to the diagonal of M ({values} kg m^2"
                    f"{free_kept(chain).replace(' kept', ' given none')})",
                    transforms=(Armature(mask=(~free).astype(float)),), keys=frozenset({("armature",)}), priority=0,
                    fitted=len(target), admissible=not negative,
                    inadmissible=f"a rotor inertia is never negative ({', '.join(negative)} kg m^2)" if negative else "")


def precision(chain, layout, ctx):
    dtype = getattr(ctx, "dtype", "float32")
    words = ("the values are computed in single precision (float32)" if dtype == "float32" else
             f"the values carry the rounding of {dtype}, the implementation's precision, amplified by M's conditioning")
    yield Candidate("precision", (), words,
                    keys=frozenset({("precision",)}), priority=0)
