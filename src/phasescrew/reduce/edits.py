"""The edits of a reduction, and the candidates each pass proposes for a URDF.

Every edit is one :class:`Edit` (a kind, its target's name and, for numbers, the new value), applied to a
:class:`~.document.Document` in place; an edit whose target is gone (removed by an earlier edit of the same
step) does nothing. The passes, in the order the reduction runs them (:data:`PASSES`), each a list of
candidates for the current file:

``drop``
    elements the dynamics do not read: ``<material>``, ``<gazebo>``, ``<transmission>`` and any other
    top-level element but links and joints; each link's ``<visual>`` and ``<collision>``; each joint's
    ``<dynamics>``, ``<safety_controller>``, ``<calibration>`` and ``<mimic>`` (a fixed joint's ``<axis>``); a
    ``<limit>`` written
    ``lower="-3" upper="3" effort="1" velocity="1"`` (dropped on a continuous joint); the ``<inertial>`` of
    the root link and of the links fixed to it (on a fixed base they move nothing);
``subtrees``
    a link and everything below it removed, level by level from the root (hierarchical delta debugging);
``freeze``
    a moving joint frozen at 0 (made fixed) and its child link merged into its parent
    (:meth:`merge`: the lumped inertia at the same place, the grandchildren re-attached with the
    composed origins); then ``fix``: a moving joint made fixed, the links kept (when merging changed
    the disagreement, e.g. it removed the link the diagnosis names);
``merge``
    a fixed joint's child link merged into its parent;
``inertia``
    a link's products of inertia dropped (``ixy = ixz = iyz = 0``), its inertial frame unrotated
    (``rpy = 0``, the tensor kept as written);
``numbers``
    masses, moments and products of inertia, centres of mass and joint origins replaced by round values,
    simplest first (:func:`ladder`: 0 or 1, a power of ten, one then two significant figures; angles 0,
    then the nearest multiple of pi/2);
``axes``
    a joint axis replaced by the nearest cardinal axis of the same sign (``0 0 -1`` for ``0.1 0 -0.99``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.etree import ElementTree as ET

import numpy as np

from .document import MOVING_TYPES, Document, lump, number_text, transformed, vector_text

__all__ = ["Edit", "PASSES", "apply", "candidates", "ladder", "rungs", "numbers", "LIMIT"]

#: The passes, in order; each is run to a fixed point of its own before the next, and the whole list again
#: while one of them changed the file.
PASSES = ("drop", "subtrees", "freeze", "fix", "merge", "inertia", "numbers", "axes")

#: The simplified ``<limit>`` of a revolute or prismatic joint (the dynamics do not read it).
LIMIT = {"lower": "-3", "upper": "3", "effort": "1", "velocity": "1"}

_JOINT_EXTRAS = ("dynamics", "safety_controller", "calibration", "mimic")


@dataclass(frozen=True)
class Edit:
    """One change: ``kind`` (see the module docstring), ``target`` (a link's or joint's name, or a tag),
    ``field`` (for ``number``: ``"inertial/mass@value"``, ``"origin@xyz[0]"``, ...) and ``value``."""

    kind: str
    target: str
    field: str = ""
    value: float | tuple = 0.0

    @property
    def scalar(self) -> float:
        """The new value of a ``number`` edit."""
        return float(self.value) if not isinstance(self.value, tuple) else math.nan

    def describe(self) -> str:
        if self.kind == "axis":
            return f"set joint `{self.target}`'s axis to ({vector_text(self.value)})"
        what = {
            "drop_top": f"dropped every `<{self.target}>`",
            "drop_geometry": f"dropped link `{self.target}`'s `<visual>` and `<collision>`",
            "drop_joint_extras": f"dropped joint `{self.target}`'s `<{self.field}>`",
            "simplify_limit": f"simplified joint `{self.target}`'s `<limit>`",
            "remove_subtree": f"removed link `{self.target}` and everything below it",
            "freeze": f"froze joint `{self.target}` at 0 and merged link {self.field}",
            "fix": f"made joint `{self.target}` fixed (at 0)",
            "merge": f"merged link {self.field} (fixed joint `{self.target}`)",
            "drop_fixed_inertial": f"dropped the `<inertial>` of link `{self.target}` (fixed to the root)",
            "products": f"dropped link `{self.target}`'s products of inertia",
            "inertial_rpy": f"unrotated link `{self.target}`'s inertial frame",
        }
        if self.kind == "number":
            owner = "link" if self.field.startswith("inertial") else "joint"
            return f"set {owner} `{self.target}`'s {field_words(self.field)} to {number_text(self.scalar)}"
        return what[self.kind]


_WORDS = {"inertial/mass@value": "mass", "inertial/origin@xyz": "centre of mass", "inertial/origin@rpy":
          "inertial rpy", "origin@xyz": "origin xyz", "origin@rpy": "origin rpy"}


def field_words(f: str) -> str:
    """``"inertial/origin@xyz[0]"`` -> ``"centre of mass x"``; ``"inertial/inertia@ixx"`` -> ``"ixx"``."""
    base, _, index = f.partition("[")
    if base.startswith("inertial/inertia@"):
        return base.rpartition("@")[2]
    words = _WORDS.get(base, f)
    if index:
        i = int(index.rstrip("]"))
        words = words.replace(" xyz", "").replace(" rpy", "") + " " + (
            "xyz"[i] if "xyz" in base or base == "inertial/origin@xyz" else ("roll", "pitch", "yaw")[i])
    return words


# --------------------------------------------------------------------------- applying

def apply(doc: Document, edits) -> None:
    """Apply ``edits`` in order (in place)."""
    for e in edits:
        _APPLY[e.kind](doc, e)


def _drop_top(doc: Document, e: Edit) -> None:
    for el in doc.root.findall(e.target):
        doc.root.remove(el)


def _drop_geometry(doc: Document, e: Edit) -> None:
    link = doc.links().get(e.target)
    if link is not None:
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)


def _drop_joint_extras(doc: Document, e: Edit) -> None:
    joint = doc.joints().get(e.target)
    if joint is not None:
        for el in joint.findall(e.field):
            joint.remove(el)


def _simplify_limit(doc: Document, e: Edit) -> None:
    joint = doc.joints().get(e.target)
    if joint is None:
        return
    for el in joint.findall("limit"):
        joint.remove(el)
    if doc.kind(joint) in ("revolute", "prismatic"):
        ET.SubElement(joint, "limit", dict(LIMIT))


def _forget_joint(doc: Document, name: str) -> None:
    """Drop the ``<mimic>`` tags that follow joint ``name`` (it is gone or no longer moves)."""
    for j in doc.root.findall("joint"):
        for m in j.findall("mimic"):
            if m.get("joint") == name:
                j.remove(m)


def _remove_subtree(doc: Document, e: Edit) -> None:
    if e.target not in doc.links() or e.target == doc.root_link():
        return
    gone = set(doc.subtree(e.target))
    for j in list(doc.root.findall("joint")):
        if doc.child_of(j) in gone or doc.parent_of(j) in gone:
            doc.root.remove(j)
            _forget_joint(doc, j.get("name", ""))
    for link in list(doc.root.findall("link")):
        if link.get("name") in gone:
            doc.root.remove(link)


def _drop_fixed_inertial(doc: Document, e: Edit) -> None:
    link = doc.links().get(e.target)
    if link is not None:
        for el in link.findall("inertial"):
            link.remove(el)


def welded_to_root(doc: Document) -> list[str]:
    """The root link and the links fixed to it (their inertia moves nothing)."""
    out, todo = [], [doc.root_link()]
    while todo:
        name = todo.pop(0)
        out.append(name)
        todo += [doc.child_of(j) for j in doc.child_joints(name) if doc.kind(j) == "fixed"]
    return out


def _fix(doc: Document, e: Edit) -> None:
    joint = doc.joints().get(e.target)
    if joint is None or doc.kind(joint) not in MOVING_TYPES:
        return
    joint.set("type", "fixed")
    for tag in ("axis", "limit") + _JOINT_EXTRAS:
        for el in joint.findall(tag):
            joint.remove(el)
    _forget_joint(doc, e.target)


def merge(doc: Document, joint_name: str) -> None:
    """Merge the child link of fixed joint ``joint_name`` into its parent link.

    The child's inertial, moved into the parent's frame by the joint's origin ``T``, is lumped with the
    parent's (:func:`~.document.lump`); the child's own joints are re-attached to the parent with the
    origins ``T T_k``; the joint and the child link are removed. A parent and child without ``<inertial>``
    give a parent without one.
    """
    joint = doc.joints().get(joint_name)
    if joint is None or doc.kind(joint) != "fixed":
        return
    parent, child = doc.parent_of(joint), doc.child_of(joint)
    T = doc.transform(joint)
    mine, theirs = doc.inertial(parent), transformed(doc.inertial(child), T)
    if mine is not None or theirs is not None:
        doc.set_inertial(parent, lump([mine, theirs]))
    for k in doc.child_joints(child):
        parent_el = k.find("parent")
        if parent_el is not None:
            parent_el.set("link", parent)
        doc.set_transform(k, T @ doc.transform(k))
    doc.root.remove(joint)
    doc.root.remove(doc.links()[child])


def _freeze(doc: Document, e: Edit) -> None:
    joint = doc.joints().get(e.target)
    if joint is None or doc.kind(joint) not in MOVING_TYPES:
        return
    _fix(doc, e)
    merge(doc, e.target)


def _merge(doc: Document, e: Edit) -> None:
    merge(doc, e.target)


def _products(doc: Document, e: Edit) -> None:
    link = doc.links().get(e.target)
    el = None if link is None else link.find("inertial/inertia")
    if el is not None:
        for k in ("ixy", "ixz", "iyz"):
            el.set(k, "0")


def _inertial_rpy(doc: Document, e: Edit) -> None:
    link = doc.links().get(e.target)
    el = None if link is None else link.find("inertial/origin")
    if el is not None:
        el.set("rpy", "0 0 0")


def _element(doc: Document, e: Edit):
    owner = doc.links().get(e.target) if e.field.startswith("inertial") else doc.joints().get(e.target)
    path, _, attr = e.field.partition("@")
    if owner is None:
        return None, attr
    el = owner.find(path)
    if el is None and path.endswith("origin"):
        base = owner if path == "origin" else owner.find(path.rpartition("/")[0])
        if base is None:
            return None, attr
        el = ET.Element("origin", xyz="0 0 0", rpy="0 0 0")
        base.insert(0, el)
    return el, attr


def _number(doc: Document, e: Edit) -> None:
    el, attr = _element(doc, e)
    if el is None:
        return
    name, _, index = attr.partition("[")
    if not index:
        el.set(name, number_text(e.scalar))
        return
    values = (el.get(name) or "0 0 0").split()
    values = values + ["0"] * (3 - len(values))
    values[int(index.rstrip("]"))] = number_text(e.scalar)
    el.set(name, " ".join(values))


def _axis(doc: Document, e: Edit) -> None:
    joint = doc.joints().get(e.target)
    if joint is None:
        return
    el = joint.find("axis")
    if el is None:
        el = ET.SubElement(joint, "axis")
    el.set("xyz", vector_text(e.value))


_APPLY = {"drop_fixed_inertial": _drop_fixed_inertial, "drop_top": _drop_top, "drop_geometry": _drop_geometry, "drop_joint_extras": _drop_joint_extras,
          "simplify_limit": _simplify_limit, "remove_subtree": _remove_subtree, "freeze": _freeze, "fix": _fix,
          "merge": _merge, "products": _products, "inertial_rpy": _inertial_rpy, "number": _number, "axis": _axis}


# --------------------------------------------------------------------------- proposing

def rungs(value: float, kind: str) -> list[float]:
    """The round values of ``value``'s ladder, simplest first (:func:`ladder`), ``value`` itself not removed."""
    x = float(value)

    def sig(n: int) -> float:
        return float(f"{x:.{n}g}")
    if kind == "length":
        return [0.0, sig(1), sig(2)]
    if kind == "angle":
        return [0.0, round(x / (math.pi / 2)) * (math.pi / 2), sig(2), sig(3)]
    if kind == "mass":
        return [1.0, sig(1), sig(2)]
    if kind == "moment":
        return [10.0 ** round(math.log10(abs(x))) if x != 0 else 0.0, sig(1), sig(2)]
    return [0.0, sig(1)]


def ladder(value: float, kind: str) -> list[float]:
    """The round values tried for a number of ``kind``, simplest first: those simpler than ``value`` itself.

    ``length`` (origins, centres of mass): 0, one then two significant figures; ``angle``: 0, the nearest
    multiple of pi/2, two then three significant figures; ``mass``: 1, one then two significant figures;
    ``moment`` (``ixx``, ``iyy``, ``izz``): the nearest power of ten, one then two significant figures;
    ``product``: 0, one significant figure. A value that is already on a rung is offered only the rungs
    before it (pi/2 is offered 0, never 1.6): the ladder only goes down, so the passes cannot cycle.
    """
    x = float(value)
    steps = rungs(x, kind)
    rank = next((i for i, v in enumerate(steps) if v == x), len(steps))
    return list(dict.fromkeys(v for v in steps[:rank] if v != x and math.isfinite(v)))


def numbers(doc: Document) -> list[tuple[str, str, str, float]]:
    """Every number the passes round: ``(owner, field, kind, value)``."""
    out = []
    for name, link in doc.links().items():
        inertial = link.find("inertial")
        if inertial is None:
            continue
        m = inertial.find("mass")
        if m is not None:
            out.append((name, "inertial/mass@value", "mass", float(m.get("value", "0"))))
        inertia = inertial.find("inertia")
        if inertia is not None:
            for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
                out.append((name, f"inertial/inertia@{k}", "moment" if k[1] == k[2] else "product",
                            float(inertia.get(k, "0"))))
        xyz, rpy = doc.origin(inertial)
        out += [(name, f"inertial/origin@xyz[{i}]", "length", float(xyz[i])) for i in range(3)]
        out += [(name, f"inertial/origin@rpy[{i}]", "angle", float(rpy[i])) for i in range(3)]
    for name, joint in doc.joints().items():
        xyz, rpy = doc.origin(joint)
        out += [(name, f"origin@xyz[{i}]", "length", float(xyz[i])) for i in range(3)]
        out += [(name, f"origin@rpy[{i}]", "angle", float(rpy[i])) for i in range(3)]
    return out


def number_candidates(doc: Document, level: int) -> list[Edit]:
    """The ``level``-th round value of every number that has one (``ladder``)."""
    out = []
    for owner, field, kind, value in numbers(doc):
        values = ladder(value, kind)
        if level < len(values):
            out.append(Edit("number", owner, field, values[level]))
    return out


def _cardinal(axis) -> tuple:
    a = np.asarray(axis, dtype=float)
    k = int(np.argmax(np.abs(a)))
    out = [0.0, 0.0, 0.0]
    out[k] = 1.0 if a[k] > 0 else -1.0
    return tuple(out)


def _into(doc: Document, joint) -> str:
    return f"`{doc.child_of(joint)}` into `{doc.parent_of(joint)}`"


def candidates(doc: Document, name: str, level: int = 0) -> list[Edit]:
    """The candidates of pass ``name`` for ``doc`` (``level``: the depth for ``subtrees``, the rung of the
    ladder for ``numbers``), in document order."""
    links, joints = doc.links(), doc.joints()
    if name == "drop":
        tops = list(dict.fromkeys(el.tag for el in doc.root if el.tag not in ("link", "joint")
                                  and isinstance(el.tag, str)))
        out = [Edit("drop_top", t) for t in tops]
        out += [Edit("drop_geometry", n) for n, el in links.items() if el.find("visual") is not None
                or el.find("collision") is not None]
        for n, j in joints.items():
            extras = [t for t in _JOINT_EXTRAS + (("axis",) if doc.kind(j) == "fixed" else ())
                      if j.find(t) is not None]
            if extras:
                out.append(Edit("drop_joint_extras", n, extras[0]))
                out += [Edit("drop_joint_extras", n, t) for t in extras[1:]]
            lim = j.find("limit")
            if lim is not None and (doc.kind(j) not in ("revolute", "prismatic") or dict(lim.attrib) != LIMIT):
                out.append(Edit("simplify_limit", n))
        out += [Edit("drop_fixed_inertial", n) for n in welded_to_root(doc) if links[n].find("inertial") is not None]
        return out
    if name == "subtrees":
        root = doc.root_link()
        return [Edit("remove_subtree", n) for n in links if n != root and doc.depth(n) == level]
    if name in ("freeze", "fix"):
        return [Edit(name, n, _into(doc, joints[n])) for n in doc.moving_joints()]
    if name == "merge":
        fixed = doc.fixed_joints()
        return [Edit("merge", n, _into(doc, joints[n]))
                for n in sorted(fixed, key=lambda n: -doc.depth(doc.child_of(joints[n])))]
    if name == "inertia":
        out = []
        for n, link in links.items():
            inertia, origin = link.find("inertial/inertia"), link.find("inertial/origin")
            if inertia is not None and any(float(inertia.get(k, "0")) != 0 for k in ("ixy", "ixz", "iyz")):
                out.append(Edit("products", n))
            if origin is not None and np.any(doc.origin(link.find("inertial"))[1] != 0):
                out.append(Edit("inertial_rpy", n))
        return out
    if name == "numbers":
        return number_candidates(doc, level)
    if name == "axes":
        out = []
        for n in doc.moving_joints():
            el = joints[n].find("axis")
            axis = doc.origin(None)[0] if el is None else np.array([float(x) for x in el.get("xyz", "1 0 0").split()])
            if el is not None and tuple(axis) != _cardinal(axis) and np.any(axis != 0):
                out.append(Edit("axis", n, value=_cardinal(axis)))
        return out
    raise ValueError(f"unknown pass {name!r}")
