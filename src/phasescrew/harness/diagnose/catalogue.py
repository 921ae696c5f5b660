"""The catalogue of hypotheses: fixed ids, what each supposes, and the candidates it proposes for a robot.

A :class:`Candidate` is one hypothesis made concrete for one robot: the
URDF edits of a variant (:mod:`.variants`), a gravity factor, and output
transforms (:mod:`.predict`), with the joint(s) or link(s) it names and a
phrase that completes "agrees with Pinocchio once ...". :func:`candidates`
proposes, for a chain, every candidate of every hypothesis that can change
one of the failing quantities (:data:`EFFECTS`), those that the
localization points at first.

On a free base (``floating_base=True``) the URDF variants are loaded with
the same free base; the coordinate transforms (``axis_sign`` in the
projection, ``joint_order``, ``armature``) act on the 1-DoF joints'
coordinates only: the free joint's 6 velocity coordinates are never negated,
permuted or given an armature one by one. With coupled mimic joints
(``mimic=True``) the variants stay coupled and the coordinate maps act on
the independent joints' coordinates (a reversed master reverses its mimic
joints' velocities with it); a URDF edit of a mimic joint (its axis, its
origin) is a variant like any other.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from ...model.chain import rpy_matrix
from ...reference.quantities import NAMES
from . import variants as vr
from .predict import Armature, Coordinates, EnergyOffset, free_coordinates, single_joints

__all__ = ["HYPOTHESES", "UNEXPLAINED", "EFFECTS", "Candidate", "candidates", "combine", "STANDARD_GRAVITY"]

#: id -> what it supposes (the message table of the catalogue; the ids are fixed).
HYPOTHESES = {
    "armature": "a rotor inertia added to the diagonal of M (estimated per joint)",
    "axis_sign": "a joint's axis reversed: in the kinematics (the URDF axis negated), or only in its motion "
                 "subspace (velocity coordinate and generalized force negated, the placement kept)",
    "inertial_rotation": "a link's inertial rpy ignored, or applied transposed",
    "inertia_frame": "a link's rotational inertia moved by the parallel-axis term: read as about the link origin, "
                     "or shifted twice",
    "missing_inertial": "a link without <inertial> given 1 kg and unit inertia at its origin, or a given inertial "
                        "dropped",
    "fixed_bodies": "bodies attached through fixed joints dropped (all, or those off the root-to-tip path), "
                    "sibling fixed bodies hung one on the other (or on the end of each other's branch), a fixed "
                    "joint's offset dropped for its child's inertia, a moving joint placed skipping the fixed "
                    "joints before it, or a fixed joint and its child link counted twice",
    "joint_origin": "a joint origin's rpy read in another convention (moving axes, or the reverse order)",
    "energy_zero": "the potential energy's zero moved (a constant offset)",
    "gravity": "gravity of another sign or magnitude",
    "joint_order": "the joints permuted, in the outputs only or in inputs and outputs",
    "precision": "computed in float32",
}

#: The id of the entry that says no hypothesis (nor a combination searched) reconciles a quantity.
UNEXPLAINED = "unexplained"

_ALL = frozenset(NAMES)
_NO_J = _ALL - {"space_jacobian"}
_INERTIA = frozenset({"mass_matrix", "coriolis_matrix", "inverse_dynamics", "bias_force", "forward_dynamics",
                      "kinetic_energy", "momentum", "momentum_rate", "dH_dq", "dH_dp", "hamiltonian"})
_GRAVITY = frozenset({"gravity_torque", "inverse_dynamics", "bias_force", "forward_dynamics", "potential_energy",
                      "momentum_rate", "dH_dq", "hamiltonian"})

#: The quantities each hypothesis can change (a candidate is proposed only if it can change a failing one).
EFFECTS = {
    "armature": frozenset({"mass_matrix", "inverse_dynamics", "forward_dynamics", "kinetic_energy", "momentum",
                           "momentum_rate", "dH_dq", "dH_dp", "hamiltonian"}),
    "axis_sign": _ALL,
    "inertial_rotation": _INERTIA,
    "inertia_frame": _INERTIA,
    "missing_inertial": _NO_J,
    "fixed_bodies": _NO_J,
    "joint_origin": _ALL,
    "energy_zero": frozenset({"potential_energy", "hamiltonian"}),
    "gravity": _GRAVITY,
    "joint_order": _ALL - {"kinetic_energy", "potential_energy", "hamiltonian"},
    "precision": _ALL,
}

#: An estimated armature below this fraction of max|M| is taken as zero (no armature at that joint).
FIT_RTOL_ARMATURE = 1e-9

#: Gravity magnitudes importers use (m/s^2).
STANDARD_GRAVITY = (9.80665, 9.81, 9.8, 10.0)


@dataclass(frozen=True)
class Candidate:
    """A hypothesis made concrete: a variant (edits, gravity factor) and output transforms."""

    hypothesis: str                     # a catalogue id, or ids joined by "+" for a combination
    target: tuple                       # joint or link names (empty: the hypothesis names none)
    phrase: str                         # completes "agrees with Pinocchio once ..."
    edits: tuple = ()
    gravity: float | None = None
    transforms: tuple = ()
    keys: frozenset = frozenset()       # what it touches: two candidates touching one thing do not combine
    priority: int = 1                   # 0: the localization points at it
    note: str = ""                      # what the match would mean, said after the agreement
    parts: tuple = field(default=(), compare=False)
    fitted: bool = False                # a parameter estimated from the outputs (armature, offset, scale)

    @property
    def size(self) -> int:
        return max(1, len(self.parts))

    @property
    def effects(self) -> frozenset:
        out: frozenset = frozenset()
        for h in self.hypothesis.split("+"):
            out |= EFFECTS[h]
        return out


def combine(*cands: Candidate) -> Candidate | None:
    """The candidates applied together, or ``None`` when two touch the same element or both set gravity."""
    keys: frozenset = frozenset()
    for c in cands:
        if keys & c.keys:
            return None
        keys |= c.keys
    if sum(c.gravity is not None for c in cands) > 1:
        return None
    singles = tuple(p for c in cands for p in (c.parts or (c,)))
    ids = list(dict.fromkeys(c.hypothesis for c in singles))
    gravity = next((c.gravity for c in cands if c.gravity is not None), None)
    return Candidate("+".join(ids), tuple(dict.fromkeys(t for c in singles for t in c.target)),
                     ", and ".join(c.phrase for c in singles), tuple(e for c in singles for e in c.edits), gravity,
                     tuple(t for c in singles for t in c.transforms), keys, 0,
                     "; ".join(c.note for c in singles if c.note), singles, any(c.fitted for c in singles))


def _q(names) -> str:
    names = list(names)
    shown = ", ".join(f"`{n}`" for n in names[:6])
    return shown + (f" and {len(names) - 6} more" if len(names) > 6 else "")


def _negative_axis(axis) -> bool:
    """The axis's largest component (in magnitude) is negative (``0 -1 0``, ``-1 0 0``, ...)."""
    a = np.asarray(axis, dtype=float)
    return bool(a[int(np.argmax(np.abs(a)))] < 0)


# --------------------------------------------------------------------------- proposals per hypothesis

def _axis_sign(chain, layout, ctx):
    joints = layout.model.joints
    singles = single_joints(chain)
    column = {chain.joint_names[j]: chain.v_index[j] for j in singles}     # the joints with a coordinate of their own
    moving = [n for n in chain.joint_names if n in joints]                 # every joint of the file (mimic ones too)
    focus = set(ctx.deviating)
    kept = _free_kept(chain)
    negative_all = [n for n in moving if _negative_axis(joints[n].axis)]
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
        yield Candidate("axis_sign", tuple(negative), f"the axes of joints {_q(negative)} (every joint with a "
                        f"negative axis) are reversed in the projection (their motion subspaces{kept})",
                        transforms=(Coordinates(sign=d),), keys=frozenset({("coordinates", "sign")}), priority=0,
                        note="the implementation loses the sign of negative joint axes in the dynamics")
    if len(negative_all) > 1:
        yield Candidate("axis_sign", tuple(negative_all), f"the axes of joints {_q(negative_all)} (every joint with a "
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
            yield Candidate("axis_sign", tuple(flipped), f"the axes of joints {_q(flipped)} are reversed in the "
                            f"projection (signs estimated from the outputs{kept})",
                            transforms=(Coordinates(sign=d),), keys=frozenset({("coordinates", "sign")}), priority=0)


def _free_kept(chain) -> str:
    """Said in the coordinate maps' phrases on a free base: its 6 velocity coordinates are left as they are."""
    free = [n for j, n in enumerate(chain.joint_names) if chain.joint_nv[j] > 1]
    return f"; the free joint {_q(free)}'s 6 velocity coordinates kept" if free else ""


def _link_focus(layout, ctx, link: str) -> int:
    """0 when the link's body is the deepest deviating joint (or nothing is localized), else 1."""
    if ctx.deepest is None:
        return 0
    b = layout.body_of.get(link, -1)
    return 0 if b >= 0 and ctx.chain.joint_names[b] == ctx.deepest else 1


def _moving_links(layout, with_mass: bool = True):
    for name, link in layout.model.links.items():
        if layout.moving(name) and link.has_inertial and (link.mass > 0 or not with_mass):
            yield name, link


def _inertial_rotation(chain, layout, ctx):
    targets = []
    for name, link in _moving_links(layout, with_mass=False):
        I = np.asarray(link.inertia)
        if not np.any(link.com_rpy) or np.allclose(I, I[0, 0] * np.eye(3), rtol=0, atol=1e-15 * max(1.0, abs(I[0, 0]))):
            continue
        targets.append((name, link))
    ignored = {n: vr.set_inertial(n, l.mass, l.com_xyz, (0, 0, 0), l.inertia) for n, l in targets}
    transposed = {n: vr.set_inertial(n, l.mass, l.com_xyz, vr.rpy_from_matrix(rpy_matrix(l.com_rpy).T), l.inertia)
                  for n, l in targets}
    for n, _ in targets:
        pri = _link_focus(layout, ctx, n)
        yield Candidate("inertial_rotation", (n,), f"link `{n}`'s inertial rpy is ignored", edits=(ignored[n],),
                        keys=frozenset({("link", n)}), priority=pri)
        yield Candidate("inertial_rotation", (n,), f"link `{n}`'s inertial rotation is applied transposed",
                        edits=(transposed[n],), keys=frozenset({("link", n)}), priority=pri)
    if len(targets) > 1:
        names = [n for n, _ in targets]
        keys = frozenset(("link", n) for n in names)
        yield Candidate("inertial_rotation", tuple(names), f"every link's inertial rpy is ignored ({_q(names)})",
                        edits=tuple(ignored.values()), keys=keys, priority=0)
        yield Candidate("inertial_rotation", tuple(names), f"every link's inertial rotation is applied transposed "
                        f"({_q(names)})", edits=tuple(transposed.values()), keys=keys, priority=0)


def _inertia_frame(chain, layout, ctx):
    moved = {+1: {}, -1: {}}
    for name, link in _moving_links(layout):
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
                            keys=frozenset({("link", n)}), priority=_link_focus(layout, ctx, n))
        if len(moved[s]) > 1:
            names = list(moved[s])
            yield Candidate("inertia_frame", tuple(names), f"every link's rotational inertia {words[s]} "
                            f"({_q(names)})", edits=tuple(moved[s].values()),
                            keys=frozenset(("link", n) for n in names), priority=0)


def _missing_inertial(chain, layout, ctx):
    bare = [n for n, l in layout.model.links.items() if layout.moving(n) and not l.has_inertial]
    for n in bare:
        yield Candidate("missing_inertial", (n,), f"link `{n}` (no <inertial>) is given 1 kg and unit inertia at "
                        "its origin", edits=(vr.default_inertial(n),), keys=frozenset({("link", n)}), priority=0,
                        note="as some importers do for a link without <inertial>")
    if len(bare) > 1:
        yield Candidate("missing_inertial", tuple(bare), f"every link without <inertial> ({_q(bare)}) is given "
                        "1 kg and unit inertia at its origin", edits=tuple(vr.default_inertial(n) for n in bare),
                        keys=frozenset(("link", n) for n in bare), priority=0)
    for n, _ in _moving_links(layout):
        yield Candidate("missing_inertial", (n,), f"link `{n}`'s <inertial> is dropped", edits=(vr.drop_inertial(n),),
                        keys=frozenset({("link", n)}), priority=_link_focus(layout, ctx, n))


def _fixed_bodies(chain, layout, ctx):
    model = layout.model
    welded = [n for n, l in model.links.items() if layout.moving(n) and l.has_inertial and l.mass > 0
              and n in layout.parent_joint and model.joints[layout.parent_joint[n]].type == "fixed"]
    if welded:
        yield Candidate("fixed_bodies", tuple(welded), f"every body attached through a fixed joint is dropped "
                        f"({_q(welded)})", edits=tuple(vr.drop_inertial(n) for n in welded),
                        keys=frozenset(("link", n) for n in welded), priority=0)
    # Off the root-to-tip path: one tip per leaf that ends the longest paths (at most 4 tips).
    heavy = {n for n, _ in _moving_links(layout)}
    tips = sorted(layout.leaves, key=lambda n: -len(layout.path_to(n)))[:4]
    seen = set()
    for tip in tips:
        on = set(layout.path_to(tip))
        off = tuple(sorted(heavy - on, key=list(model.links).index))
        if not off or off in seen:
            continue
        seen.add(off)
        yield Candidate("fixed_bodies", off, f"the links off the root-to-tip path to `{tip}` ({_q(off)}) are "
                        "dropped", edits=tuple(vr.drop_inertial(n) for n in off),
                        keys=frozenset(("link", n) for n in off), priority=0,
                        note=f"as a serial-chain reader from the root to `{tip}` does")
    # Sibling fixed bodies hung one on the other (document order): on the sibling itself, or on the last link
    # of the sibling's branch (the depth-first order of the links read as one chain).
    every = []
    for link in model.links:
        kids = [j for j in model.children()[link] if j.type == "fixed"]
        pairs = [(a, b) for a, b in zip(kids, kids[1:]) if _matters(layout, b)]    # a massless leaf moved: no effect
        if not pairs or not (layout.moving(link) or any(_matters(layout, b) for _, b in pairs)):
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
                        priority=_link_focus(layout, ctx, link),
                        note="sibling fixed bodies merged as if they were a chain")
        if any(layout.last_of_branch(a.child) != a.child for a, _ in pairs):
            order = ", ".join(f"{b.child} on {layout.last_of_branch(a.child)}" for a, b in pairs)
            yield Candidate("fixed_bodies", moved, f"the bodies fixed side by side to `{link}` are hung each on the "
                            f"end of the previous one's branch ({order})", edits=on_branch, keys=keys,
                            priority=_link_focus(layout, ctx, link),
                            note="the links read in depth-first order as one chain")
    # ... and the same reading on every moving body at once (a reader's rule applies to every link).
    if len(every) > 1:
        pairs = [p for g in every for p in g]
        for how, target in (("sibling", lambda a: a.child), ("branch", lambda a: layout.last_of_branch(a.child))):
            moved = tuple(b.child for _, b in pairs)
            words = "on the sibling before it" if how == "sibling" else "on the end of the previous sibling's branch"
            yield Candidate("fixed_bodies", moved, f"every moving body's fixed links beside another one are hung "
                            f"{words} ({_q(moved)})", edits=tuple(vr.set_parent(b.name, target(a)) for a, b in pairs),
                            keys=frozenset(("joint", b.name) for _, b in pairs), priority=0,
                            note="sibling fixed bodies merged as if they were a chain" if how == "sibling" else
                            "the links read in depth-first order as one chain")
    # A fixed joint and its child link counted twice (the segment repeated after itself).
    for name, joint in model.joints.items():
        if joint.type != "fixed" or not _matters(layout, joint) or not (layout.moving(joint.child)
                                                                        or _has_moving_below(layout, joint.child)):
            continue
        same = name == joint.child
        yield Candidate("fixed_bodies", (name,), f"fixed joint `{name}` and its child link `{joint.child}` are counted "
                        "twice (the segment repeated after itself)", edits=(vr.repeat_segment(name, joint.child),),
                        keys=frozenset({("joint", name), ("link", joint.child)}),
                        priority=0 if same else _link_focus(layout, ctx, joint.child),
                        note=("the joint has the name of its child link: a reader that looks names up in both the "
                              "joints and the links takes it as both" if same else ""))
    # A moving joint hanging from a fixed link: placed from the frame of its moving body (or of the root), the
    # fixed joints in between skipped -- the joint hung directly on that link, its origin kept (the fixed links
    # keep their place and their mass).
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
                        f"joint(s) {_q(crossed)} before it", edits=(e,), keys=frozenset({("joint", name)}),
                        priority=0 if name in ctx.deviating or not ctx.deviating else 1,
                        note="a fixed link between two moving joints: its offset is kept for its own mass but "
                             "lost for the joints that follow" if layout.moving(top) else
                             "a fixed mount below the first joint: its offset and rotation are lost")
    if len(skipped) > 1:
        names = [n for n, _ in skipped]
        yield Candidate("fixed_bodies", tuple(names), f"the joints {_q(names)} are placed from their moving bodies' "
                        "frames, skipping the fixed joints before them",
                        edits=tuple(e for _, e in skipped),
                        keys=frozenset(("joint", n) for n in names), priority=0,
                        note="fixed links between moving joints: their offsets are lost for the joints that follow")
    # A fixed joint's offset dropped for its child's inertia (kept for what hangs below).
    for name, joint in model.joints.items():
        link = model.links[joint.child]
        if joint.type != "fixed" or not layout.moving(joint.child) or not link.has_inertial or link.mass == 0 \
                or not (any(joint.xyz) or any(joint.rpy)):
            continue
        R = rpy_matrix(joint.rpy)
        e = vr.move_inertial_by(joint.child, model, R.T, -R.T @ np.asarray(joint.xyz))
        yield Candidate("fixed_bodies", (joint.child,), f"fixed joint `{name}`'s offset is dropped for the "
                        f"inertia of its child `{joint.child}` (kept for what hangs below)", edits=(e,),
                        keys=frozenset({("link", joint.child)}), priority=_link_focus(layout, ctx, joint.child))


def _matters(layout, joint) -> bool:
    """A joint whose subtree holds mass or a moving joint (changing its origin changes the dynamics)."""
    stack = [joint.child]
    children = layout.model.children()
    while stack:
        link = stack.pop()
        ln = layout.model.links[link]
        if ln.has_inertial and ln.mass > 0:
            return True
        for j in children[link]:
            if j.type != "fixed":
                return True
            stack.append(j.child)
    return False


def _has_moving_below(layout, link: str) -> bool:
    stack = [link]
    children = layout.model.children()
    while stack:
        for j in children[stack.pop()]:
            if j.type != "fixed":
                return True
            stack.append(j.child)
    return False


def _joint_origin(chain, layout, ctx):
    readings = (("about moving axes (Rx Ry Rz instead of URDF's Rz Ry Rx)", vr.rpy_moving_axes),
                ("in the reverse order (as yaw, pitch, roll)", vr.rpy_reversed))
    focus = set(ctx.deviating)
    for words, fn in readings:
        edits, names = [], []
        for name, joint in layout.model.joints.items():
            if not any(joint.rpy) or not _matters(layout, joint):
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
            yield Candidate("joint_origin", tuple(names), f"every joint origin's rpy is read {words} ({_q(names)})",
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


def _energy_zero(chain, layout, ctx):
    c = ctx.energy_offset
    if c is None or abs(c) <= 1e-9 * max(ctx.scale.get("potential_energy", ctx.scale.get("hamiltonian", 1.0)), 1e-300):
        return
    # on a free base the bodies fixed to the root move: their energy is no constant
    e_root, roots = (0.0, []) if getattr(chain, "floating_base", False) else _root_fixed_energy(chain, layout)
    target, note = (), ""
    if roots and math.isclose(c, e_root, rel_tol=1e-6, abs_tol=1e-12):
        target, note = tuple(roots), f"the offset is the potential energy of the bodies fixed to the root ({_q(roots)})"
    elif ctx.home_energy is not None and math.isclose(c, -ctx.home_energy, rel_tol=1e-6, abs_tol=1e-12):
        note = "the offset puts the zero at q = 0"
    yield Candidate("energy_zero", target, f"the potential energy's zero is moved by {c:.6g} J",
                    transforms=(EnergyOffset(),), keys=frozenset({("energy_zero",)}), priority=0, note=note,
                    fitted=True)


def _gravity(chain, layout, ctx):
    g0 = float(np.linalg.norm(chain.gravity))
    if g0 == 0:
        return
    factors = {-1.0: f"gravity is reversed ({g0:g} m/s^2 upwards)", 0.0: "gravity is zero"}
    for mag in STANDARD_GRAVITY:
        if not math.isclose(mag, g0, rel_tol=1e-12):
            factors[mag / g0] = f"gravity is {mag:g} m/s^2 instead of {g0:g}"
    c = ctx.gravity_estimate
    if c is not None and np.isfinite(c) and all(not math.isclose(c, f, rel_tol=1e-9, abs_tol=1e-12)
                                                for f in list(factors) + [1.0]):
        factors[c] = f"gravity is scaled by {c:.9g} (|g| = {c * g0:.9g} m/s^2)"
    for f, words in factors.items():
        yield Candidate("gravity", (), words, gravity=f, keys=frozenset({("gravity",)}),
                        priority=0 if f == -1.0 or f == c else 1, fitted=f == c)


def _joint_order(chain, layout, ctx):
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
    if ctx.perm_estimate is not None:
        orders["the order matched from the outputs"] = embed.restrict(ctx.perm_estimate)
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
        self.kept = _free_kept(chain)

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


def _armature(chain, layout, ctx):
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
    yield Candidate("armature", target, f"a rotor inertia (armature) is added to the diagonal of M ({values} kg m^2"
                    f"{_free_kept(chain).replace(' kept', ' given none')})",
                    transforms=(Armature(mask=(~free).astype(float)),), keys=frozenset({("armature",)}), priority=0,
                    fitted=True)



def _precision(chain, layout, ctx):
    yield Candidate("precision", (), "the values are computed in single precision (float32)",
                    keys=frozenset({("precision",)}), priority=0)


_PROPOSERS = {
    "armature": _armature, "axis_sign": _axis_sign, "inertial_rotation": _inertial_rotation,
    "inertia_frame": _inertia_frame, "missing_inertial": _missing_inertial, "fixed_bodies": _fixed_bodies,
    "joint_origin": _joint_origin, "energy_zero": _energy_zero, "gravity": _gravity, "joint_order": _joint_order,
    "precision": _precision,
}


def candidates(chain, layout, ctx) -> list[Candidate]:
    """Every candidate of every hypothesis that can change a failing quantity, localized ones first."""
    failing = set(ctx.failing)
    out = []
    for hyp, propose in _PROPOSERS.items():
        if not EFFECTS[hyp] & failing:
            continue
        for c in propose(chain, layout, ctx):
            out.append(c)
    order = {id(c): i for i, c in enumerate(out)}
    covers = {id(c): not (failing - c.effects) for c in out}
    return sorted(out, key=lambda c: (not covers[id(c)], c.priority, order[id(c)]))
