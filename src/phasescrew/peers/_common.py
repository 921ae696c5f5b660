"""What every peer adapter shares: the unsupported-model exception, a minimal URDF outline and mesh stripping.

The contract of an adapter -- its version (:func:`~phasescrew.contract.peer_version`), the per-state decorator
(:func:`~phasescrew.contract.per_state`, the one loop over the states) -- is :mod:`phasescrew.contract.peer`;
its names are re-exported here for the adapters.

Nothing here interprets the URDF's physics: :func:`urdf_outline` reads only
names and the kinematic tree (which link is the root, which joint connects
which links) so that an adapter can fix the right link to the world and pick
the child link of a joint; :func:`strip_mesh_geometry` removes only
``<visual>``/``<collision>`` elements whose geometry is a mesh file, never an
inertial, an axis or an origin.
"""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
from dataclasses import dataclass

from ..contract.peer import as_states, peer_version, per_state, require, stack_states
from ..errors import PhasescrewError

__all__ = ["PeerUnsupported", "UrdfOutline", "urdf_outline", "strip_mesh_geometry", "per_state", "stack_states",
           "as_states", "require", "peer_version", "check_joints", "parse_urdf_xml"]


class PeerUnsupported(PhasescrewError, NotImplementedError):
    """The peer cannot represent this robot or offers no such quantity.

    A ``NotImplementedError``, which the implementation protocol reads as
    "cannot represent": the harness reports the quantity (raised by a
    function) or every quantity (raised by ``prepare``) as ``skipped`` with
    :attr:`reason` (for example "urdf2casadi models serial chains only: ...").
    """

    def __init__(self, reason: str) -> None:
        self.reason = str(reason)
        super().__init__(self.reason)


# --------------------------------------------------------------------------- the URDF's tree

@dataclass(frozen=True)
class UrdfOutline:
    """The kinematic tree of a URDF: names only, no physics.

    ``joints`` maps a joint name to ``(type, parent_link, child_link)``;
    ``root`` is the one link that is no joint's child; ``fixed_to_root``
    is the set of links joined to the root through fixed joints only (the
    root included): the bodies the potential-energy convention leaves out.
    """

    name: str
    root: str
    links: tuple[str, ...]
    joints: dict
    fixed_to_root: frozenset

    def child_link(self, joint: str) -> str:
        return self.joints[joint][2]

    def is_serial(self, moving: tuple[str, ...]) -> bool:
        """True when the moving joints ``moving`` (in order) form one path from the root."""
        parent_of = {child: (name, parent) for name, (_, parent, child) in self.joints.items()}

        def moving_ancestor(link):
            while link in parent_of:
                name, link = parent_of[link]
                if name in moving:
                    return name
            return None
        return all(moving_ancestor(self.child_link(j)) == (moving[k - 1] if k else None)
                   for k, j in enumerate(moving))


def parse_urdf_xml(text: str) -> ET.Element:
    """The ``<robot>`` element of URDF text (parsed as UTF-8 bytes, so an encoding declaration is fine)."""
    return ET.parse(io.BytesIO(text.encode("utf-8"))).getroot()


def urdf_outline(text: str) -> UrdfOutline:
    """The names and tree of a URDF (the chain's text, which phasescrew already validated)."""
    root = parse_urdf_xml(text)
    links = tuple(el.get("name", "") for el in root.findall("link"))
    joints: dict[str, tuple[str, str, str]] = {}
    for el in root.findall("joint"):
        parent, child = el.find("parent"), el.find("child")
        joints[el.get("name", "")] = (el.get("type", ""), "" if parent is None else parent.get("link", ""),
                                      "" if child is None else child.get("link", ""))
    children = {c for _, _, c in joints.values()}
    roots = [link for link in links if link not in children]
    if len(roots) != 1:
        raise ValueError(f"URDF {root.get('name')!r}: expected one root link, found {roots}")
    fixed = {roots[0]}
    grown = True
    while grown:
        grown = False
        for kind, parent_link, child_link in joints.values():
            if kind == "fixed" and parent_link in fixed and child_link not in fixed:
                fixed.add(child_link)
                grown = True
    return UrdfOutline(root.get("name") or "robot", roots[0], links, joints, frozenset(fixed))


def strip_mesh_geometry(text: str) -> str:
    """The URDF without the ``<visual>`` and ``<collision>`` elements whose geometry is a ``<mesh>``.

    Only for peers that would try to open the mesh files (``package://``
    URIs resolve nowhere here). Inertials, origins, axes, limits and
    primitive shapes are untouched.
    """
    root = parse_urdf_xml(text)
    for link in root.findall("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                if el.find("geometry/mesh") is not None:
                    link.remove(el)
    return ET.tostring(root, encoding="unicode")


def check_joints(chain, peer_names, peer: str, *, free_root: bool = False) -> None:
    """Raise ValueError when the peer's moving joints are not the chain's (by name).

    ``free_root``: the chain's free base (joint 0, ``root_joint``) is not among ``peer_names`` (a peer names
    its floating base after the body, or not at all).
    """
    ours, theirs = set(chain.joint_names[1:] if free_root else chain.joint_names), set(peer_names)
    if ours != theirs:
        raise ValueError(f"{peer} on robot {chain.name!r}: its moving joints differ from phasescrew's: "
                         f"only in {peer}: {sorted(theirs - ours)}, only in phasescrew: {sorted(ours - theirs)}")
