"""The entries of the importer-bug corpus: one minimal URDF each, what it catches, and who was seen doing it.

Each :class:`Entry` names a URDF of ``data/`` (a few joints, a few links,
nothing else), the bug class it catches, where that behaviour was seen
(``seen_in``: a peer at a version, measured by phasescrew's conformance
matrix and its tests, or a class public issue trackers report), and
``misreading``: the URDF edits that spell out the buggy reading (the same
robot as the buggy importer reads it), or ``floating_base=True`` for an
importer that floats the root. The misreading is how the corpus tests
itself: phasescrew's engine on the misread file must fail the entry
(:func:`~phasescrew.corpus.misreading`), phasescrew's engine on the file as
written must pass it.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Entry", "ENTRIES", "BY_NAME"]


@dataclass(frozen=True)
class Entry:
    """One corpus entry.

    ``seen_in``: ``(peer, version, what it does)``: ``peer`` is the name of a phasescrew adapter
    (``phasescrew.peers.<peer>``) that fails the entry at that version, or None (a tracker class, or a peer's
    default that its adapter does not use, the version then naming the package).
    """

    name: str
    urdf: str                              # file name in data/
    catches: str
    seen_in: tuple = ()
    misreading: tuple = ()                 # ((old, new), ...) text edits of the URDF: the buggy reading
    floating_base: bool = False            # the buggy reading floats the root (6 more coordinates)

    def to_dict(self) -> dict:
        return {"name": self.name, "urdf": self.urdf, "catches": self.catches,
                "seen_in": [{"peer": p, "version": v, "behaviour": b} for p, v, b in self.seen_in],
                "misreading": [list(x) for x in self.misreading], "floating_base": self.floating_base}


_TRACKERS = "reported on public issue trackers of URDF importers"

ENTRIES = (
    Entry("inertial_rotation_ignored", "inertial_rpy.urdf",
          "an importer that drops the rotation (rpy) of a link's <inertial><origin>: the inertia tensor is used in "
          "the inertial frame's axes as if they were the link's",
          (("urdf2casadi", "1.0.0", "ignores the rpy of an inertial frame"),),
          (('rpy="1 0 0"/><mass', 'rpy="0 0 0"/><mass'), ('rpy="0 0.5 0"/><mass', 'rpy="0 0 0"/><mass'))),
    Entry("inertial_rotation_transposed", "inertial_rotation.urdf",
          "an importer that rotates the inertia the wrong way (R^T I R instead of R I R^T): the products of "
          "inertia change sign; an importer computing R I (no R^T) fails here too",
          ((None, None, _TRACKERS),),
          (('rpy="0.6 0 0"/><mass', 'rpy="-0.6 0 0"/><mass'),)),
    Entry("inertial_position_ignored", "com_offset.urdf",
          "an importer that puts the centre of mass at the link frame (drops <inertial><origin xyz>)",
          ((None, None, _TRACKERS),),
          (('<origin xyz="0.5 0 0" rpy="0 0 0"/><mass', '<origin xyz="0 0 0" rpy="0 0 0"/><mass'),)),
    Entry("inertial_without_origin", "inertial_without_origin.urdf",
          "an <inertial> without <origin> (allowed: the identity) that the importer refuses or drops",
          (("adam", "0.5.0", "refuses it (AttributeError: no attribute 'xyz')"),),
          (('<inertial><mass value="2"/>\n      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" '
            'izz="0.03"/></inertial>', ''),)),
    Entry("link_without_inertial_gets_a_default_mass", "massless_moving_link.urdf",
          "a link without <inertial> (massless) given a default mass and inertia by the importer",
          (("pybullet", "3.2.7", "gives it 1 kg and unit inertia"),
           ("dart", "6.20.0", "gives it 1 kg and unit inertia (DartLoader's default inertia)")),
          (('<link name="arm"/>', '<link name="arm"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/>'
            '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'),)),
    Entry("negative_joint_axis_ignored", "flip_axis.urdf",
          "a joint axis pointing the negative way (0 -1 0) read as the positive one in the dynamics",
          (("rtb", "1.5.0", "its dynamics ignore the sign of the axis (its kinematics do not)"),),
          (('<axis xyz="0 -1 0"/>', '<axis xyz="0 1 0"/>'),)),
    Entry("fixed_link_offset_lost", "fixed_between.urdf",
          "a link welded between two moving joints whose weld offset is lost (its mass hung at the previous joint)",
          (("rtb", "1.5.0", "loses the weld's offset in gravity and the mass matrix"),),
          (('<origin xyz="1 0 0" rpy="0 0 0"/>\n  </joint>', '<origin xyz="0 0 0" rpy="0 0 0"/>\n  </joint>'),
           ('<origin xyz="0.4 0 0" rpy="0 0 0"/><axis', '<origin xyz="1.4 0 0" rpy="0 0 0"/><axis'))),
    Entry("fixed_siblings_chained", "two_fixed_siblings.urdf",
          "two links fixed side by side to one parent, the second hung on the first",
          (("rtb", "1.5.0", "hangs the second fixed sibling on the first"),),
          (('<parent link="arm"/><child link="t2"/>', '<parent link="t1"/><child link="t2"/>'),)),
    Entry("fixed_joint_named_like_its_link", "joint_named_like_link.urdf",
          "a fixed joint with the same name as its child link (as z1's gripperStator), which an importer keyed by "
          "name confuses with the link",
          (("urdf2casadi", "1.0.0", "misreads the mass matrix (agrees once the joint is renamed)"),),
          ()),
    Entry("products_of_inertia_dropped", "offdiagonal_inertia.urdf",
          "an importer that keeps only the diagonal of the inertia tensor (ixy, ixz, iyz dropped)",
          ((None, None, _TRACKERS + " (PyBullet 3.2.7 keeps them but loses about 1e-11, within the tolerance)"),),
          (('ixy="0.013" ixz="-0.021" iyy="0.3" iyz="0.007"', 'ixy="0" ixz="0" iyy="0.3" iyz="0"'),)),
    Entry("world_mounting_dropped", "rotated_mounting.urdf",
          "an articulation not rooted at the world: the fixed joint from the world link to the robot's base "
          "(a tilted mounting) dropped, so gravity acts along the base's axes",
          ((None, None, _TRACKERS),),
          (('<origin xyz="0 0 0.3" rpy="0.5 0 0"/>', '<origin xyz="0 0 0.3" rpy="0 0 0"/>'),)),
    Entry("floating_base_by_default", "unanchored_arm.urdf",
          "a root link with no joint to a world link given a floating base by default: an arm's 2 joints become "
          "8 coordinates (a 8 x 8 mass matrix)",
          ((None, "dartpy 6.20.0", "DartLoader's default root joint is FLOATING (phasescrew's dart adapter sets "
                                    "FIXED, as an arm's user does)"),
           (None, "genesis-world 1.4.5", "gs.morphs.URDF(fixed=False) by default"),
           (None, None, _TRACKERS)),
          (), True),
    Entry("prismatic_joint", "one_prismatic.urdf",
          "a prismatic joint refused or read as a revolute one",
          (("adam", "0.5.0", "refuses it (concatenation axis error)"),),
          (('type="prismatic"', 'type="revolute"'),)),
    Entry("static_body_fused_unrotated", "rotated_static_body.urdf",
          "a static body (fixed joint) fused into its parent without rotating its inertia by the fixed joint's "
          "rotation",
          ((None, None, _TRACKERS),),
          (('<inertial><origin xyz="0.2 0 0" rpy="0 0 0"/><mass value="2"/>',
            '<inertial><origin xyz="0.2 0 0" rpy="-0.8 0 0"/><mass value="2"/>'),)),
    Entry("joint_origin_rotation_ignored", "joint_origin_rpy.urdf",
          "an importer that drops the rotation (rpy) of a joint's <origin>",
          ((None, None, _TRACKERS),),
          (('<origin xyz="1 0 0" rpy="0 0.6 0"/>', '<origin xyz="1 0 0" rpy="0 0 0"/>'),)),
    Entry("point_mass_link", "point_mass.urdf",
          "a link with mass but no rotational inertia (a point mass, as in textbook pendulums) refused or given "
          "a minimum inertia",
          (("mujoco", "4.0.1", "refuses it (mass and inertia of moving bodies must be larger than mjMINVAL)"),),
          (('ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"', 'ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" '
            'izz="1e-3"'),)),
)

BY_NAME = {e.name: e for e in ENTRIES}
