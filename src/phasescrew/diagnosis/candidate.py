"""A :class:`Candidate`: one hypothesis of the catalogue made concrete for one robot, and what proposers share.

A candidate is the URDF edits of a variant (:mod:`.variants`), a gravity
factor and output transforms (:mod:`.predict`), with the joint(s) or link(s)
it names and a phrase that completes "agrees with Pinocchio once ...". It
also carries what the ranking weighs besides the residuals: how many of its
parameters were fitted to the implementation's outputs (``fitted``), whether
every fitted value is physically admissible (``admissible``; an inadmissible
reading never explains, :mod:`.search`), and the evidence for it that does
not come from the outputs (``evidence``: a loader warning, the peer's own
message, a known behaviour of the peer, :mod:`.evidence`).

:func:`combine` applies several candidates together. The helpers below
(:func:`quoted`, :func:`negative_axis`, :func:`free_kept`, :func:`link_focus`,
:func:`moving_links`) are what the proposers of :mod:`.readings` and
:mod:`.repairs` share.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .._text import quoted

import numpy as np

__all__ = ["Candidate", "combine", "negative_axis", "free_kept", "link_focus", "moving_links", "subtree_matters"]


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
    priority: int = 1                   # 0: the localization (or the evidence) points at it
    note: str = ""                      # what the match would mean, said after the agreement
    parts: tuple = field(default=(), compare=False)
    fitted: int = 0                     # parameters estimated from the outputs (armature, offset, scale, mass)
    admissible: bool = True             # every fitted value within its physical range
    inadmissible: str = ""              # ... or why not ("the armature of `j1` is -0.25 kg m^2 < 0")
    evidence: tuple = ()                # sentences of evidence besides the outputs (quoted warnings, messages)
    effects: frozenset = frozenset()    # the quantities it can change (the catalogue's, set by catalogue.candidates)

    @property
    def size(self) -> int:
        return max(1, len(self.parts))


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
    effects = frozenset().union(*(c.effects for c in singles))
    return Candidate("+".join(ids), tuple(dict.fromkeys(t for c in singles for t in c.target)),
                     ", and ".join(c.phrase for c in singles), tuple(e for c in singles for e in c.edits), gravity,
                     tuple(t for c in singles for t in c.transforms), keys, 0,
                     "; ".join(c.note for c in singles if c.note), singles, sum(int(c.fitted) for c in singles),
                     all(c.admissible for c in singles), "; ".join(c.inadmissible for c in singles if c.inadmissible),
                     tuple(dict.fromkeys(e for c in singles for e in c.evidence)), effects)


def negative_axis(axis) -> bool:
    """The axis's largest component (in magnitude) is negative (``0 -1 0``, ``-1 0 0``, ...)."""
    a = np.asarray(axis, dtype=float)
    return bool(a[int(np.argmax(np.abs(a)))] < 0)


def free_kept(chain) -> str:
    """Said in the coordinate maps' phrases on a free base: its 6 velocity coordinates are left as they are."""
    free = [n for j, n in enumerate(chain.joint_names) if chain.joint_nv[j] > 1]
    return f"; the free joint {quoted(free)}'s 6 velocity coordinates kept" if free else ""


def link_focus(layout, ctx, link: str) -> int:
    """0 when the link's body is the deepest deviating joint (or nothing is localized), else 1."""
    if ctx.deepest is None:
        return 0
    b = layout.body_of.get(link, -1)
    return 0 if b >= 0 and ctx.chain.joint_names[b] == ctx.deepest else 1


def moving_links(layout, with_mass: bool = True):
    """``(name, link)`` of the links that move and have an ``<inertial>`` (with a mass, unless ``with_mass=False``)."""
    for name, link in layout.model.links.items():
        if layout.moving(name) and link.has_inertial and (link.mass > 0 or not with_mass):
            yield name, link


def subtree_matters(layout, joint) -> bool:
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
