"""Tree checks of the URDF parser: one root link, every link below it, cycles named by their joints.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._text import names_text
from ..errors import URDFStructureError
from .parse_context import ParseContext

if TYPE_CHECKING:
    from .urdf_types import URDFJoint

__all__ = ["root_link", "cycle_from"]


def cycle_from(link: str, child_of: dict[str, str], joints: dict[str, URDFJoint]) -> list[str]:
    """Joint names of the cycle reached by walking up the parents from ``link`` (iteratively)."""
    order: list[str] = []
    at: dict[str, int] = {}
    while link in child_of and link not in at:
        at[link] = len(order)
        joint = child_of[link]
        order.append(joint)
        link = joints[joint].parent
    start = at.get(link, 0)
    return list(reversed(order[start:]))


def root_link(links: dict, joints: dict, child_of: dict[str, str], ctx: ParseContext, root, robot_name: str) -> str:
    """The one root link of the tree ``links``/``joints`` (``child_of``: link -> the joint whose child it is).

    A :class:`~phasescrew.errors.URDFStructureError` (naming the joints of
    the cycle, or the roots) when there is no root, more than one, or a link
    not below the root (it hangs in a cycle of joints). Iterative: any depth.
    """
    roots = [name for name in links if name not in child_of]
    if not roots:
        cycle = cycle_from(next(iter(links)), child_of, joints)
        raise ctx.error(f"the joints {names_text(cycle)} form a cycle: no root link", root, "robot", robot_name, kind=URDFStructureError)
    if len(roots) > 1:
        raise ctx.error(f"more than one root link (a URDF is one tree): {names_text(roots)}", root, "robot",
                        robot_name, kind=URDFStructureError)

    # Reachability (iterative): a link not below the root hangs in a cycle of joints.
    below: dict[str, list[str]] = {name: [] for name in links}
    for joint in joints.values():
        below[joint.parent].append(joint.child)
    seen = {roots[0]}
    stack = [roots[0]]
    while stack:
        for child in below[stack.pop()]:
            if child not in seen:
                seen.add(child)
                stack.append(child)
    unreached = [name for name in links if name not in seen]
    if unreached:
        cycle = cycle_from(unreached[0], child_of, joints)
        first = joints[cycle[0]]
        raise ctx.error(f"the joints {names_text(cycle)} form a cycle (through link(s) {names_text(unreached, 5)}, "
                        f"not below the root {roots[0]!r})", None, "joint", first.name, line=first.line, kind=URDFStructureError)

    return roots[0]
