"""The catalogue of hypotheses: one registry of :class:`Hypothesis` records, and the candidates it proposes.

Each record holds everything about one fixed id: what it supposes
(``description``), the quantities it can change (``effects``: a candidate is
proposed only if it can change a failing one), the function that proposes
its candidates for a robot (``propose(chain, layout, ctx)``, in
:mod:`.readings` or :mod:`.repairs`) and whether the links the evidence
flags support it (``inertia_repair``). Adding a hypothesis is one entry in
:data:`REGISTRY` (and its proposer). :data:`HYPOTHESES` (id -> description)
and :data:`EFFECTS` (id -> quantities) are read-only views of it.

:func:`candidates` proposes, for a chain, every candidate of every
hypothesis that can change one of the failing quantities, those that the
localization or the evidence points at first, each with its evidence
(:mod:`.evidence`: quoted loader warnings and peer messages for the inertia
repairs of a flagged link; the peer's known behaviour for a reading of that
id).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from types import MappingProxyType
from collections.abc import Callable

from ..contract.quantities import HAMILTONIAN, NAMES
from . import engine_defaults as conventions, frame_readings, importers, readings, repairs
from .candidate import Candidate, combine
from .readings import STANDARD_GRAVITY

__all__ = ["Hypothesis", "REGISTRY", "HYPOTHESES", "UNEXPLAINED", "EFFECTS", "Candidate", "candidates", "combine",
           "STANDARD_GRAVITY"]


@dataclass(frozen=True)
class Hypothesis:
    """One entry of the catalogue (module docstring)."""

    id: str
    description: str
    effects: frozenset
    propose: Callable
    inertia_repair: bool = False        # supported by the evidence about a link's inertia (loader, peer message)


#: The id of the entry that says no hypothesis (nor a combination searched) reconciles a quantity.
UNEXPLAINED = "unexplained"

_ALL = frozenset(NAMES)
_FR = frame_readings
_NO_J = _ALL - {"space_jacobian"}
_INERTIA = frozenset({"mass_matrix", "coriolis_matrix", "inverse_dynamics", "bias_force", "forward_dynamics",
                      "kinetic_energy", "momentum", "momentum_rate", "dH_dq", "dH_dp", "hamiltonian"})
_GRAVITY = frozenset({"gravity_torque", "inverse_dynamics", "bias_force", "forward_dynamics", "potential_energy",
                      "momentum_rate", "dH_dq", "hamiltonian"})
_DAMPING = frozenset({"forward_dynamics", "inverse_dynamics", "bias_force"})
_ARMATURE = frozenset({"mass_matrix", "inverse_dynamics", "forward_dynamics", "kinetic_energy", "momentum",
                       "momentum_rate", "dH_dq", "dH_dp", "hamiltonian"})

#: The catalogue: id -> its record (the ids are fixed; the order is the order candidates are proposed in).
REGISTRY = MappingProxyType({h.id: h for h in (
    Hypothesis("armature", "a rotor inertia added to the diagonal of M (estimated per joint; never negative)",
               _ARMATURE, readings.armature),
    Hypothesis("axis_sign", "a joint's axis reversed: in the kinematics (the URDF axis negated), or only in its "
               "motion subspace (velocity coordinate and generalized force negated, the placement kept)",
               _ALL, readings.axis_sign),
    Hypothesis("inertial_rotation", "a link's inertial rpy ignored, or applied transposed", _INERTIA,
               readings.inertial_rotation),
    Hypothesis("inertia_frame", "a link's rotational inertia moved by the parallel-axis term: read as about the "
               "link origin, or shifted twice", _INERTIA, readings.inertia_frame),
    Hypothesis("missing_inertial", "a link without <inertial> given 1 kg and unit inertia at its origin, or a given "
               "inertial dropped", _NO_J, readings.missing_inertial),
    Hypothesis("fixed_bodies", "bodies attached through fixed joints dropped (all, or those off the root-to-tip "
               "path), sibling fixed bodies hung one on the other (or on the end of each other's branch), a fixed "
               "joint's offset dropped for its child's inertia, a moving joint placed skipping the fixed joints "
               "before it, or a fixed joint and its child link counted twice", _NO_J, readings.fixed_bodies),
    Hypothesis("joint_rpy_ignored", "a joint origin's rpy ignored (read as zero), on one joint or on every joint",
               _ALL, importers.joint_rpy_ignored),
    Hypothesis("joint_origin", "a joint origin's rpy read in another convention (moving axes, or the reverse order)",
               _ALL, readings.joint_origin),
    Hypothesis("inertia_zeroed", "a flagged link's rotational inertia set to zero (PyBullet's repair of an inertia "
               "that breaks the triangle inequality)", _INERTIA, repairs.inertia_zeroed, True),
    Hypothesis("inertia_sphere", "a flagged link's rotational inertia replaced by a solid sphere of its mass (1 kg "
               "where it is 0): of water (Drake's repair), or of a fitted density", _INERTIA | _GRAVITY,
               repairs.inertia_sphere, True),
    Hypothesis("mass_default", "a flagged link's mass set to a default (1 kg) or to a fitted value (never negative)",
               _NO_J, repairs.mass_default, True),
    Hypothesis("inertia_clamped", "a flagged link's principal moments clamped to a physical body (negative ones to "
               "0, the largest to the sum of the others)", _INERTIA, repairs.inertia_clamped, True),
    Hypothesis("inertia_diagonal", "a flagged link's products of inertia dropped", _INERTIA,
               repairs.inertia_diagonal, True),
    Hypothesis("energy_zero", "the potential energy's zero moved (a constant offset)",
               frozenset({"potential_energy", "hamiltonian"}), readings.energy_zero),
    Hypothesis("gravity", "gravity of another sign or of a standard magnitude (a fitted scale is listed, never an "
               "explanation)", _GRAVITY, readings.gravity),
    Hypothesis("joint_order", "the joints permuted, in the outputs only or in inputs and outputs",
               _ALL - {"kinetic_energy", "potential_energy", "hamiltonian"}, readings.joint_order),
    Hypothesis("precision", "computed in float32", _ALL, readings.precision),
    Hypothesis("floating_base", "the implementation's model has a free base the URDF does not (an engine's default): "
               "its outputs have 6 more coordinates, their fixed-base block compared (the base at rest at the "
               "identity pose; unforced where the quantity solves with M)", _ALL, conventions.floating_base),
    Hypothesis("damping", "a viscous joint damping -D v (a URDF <dynamics damping> or an engine's default) in the "
               "forward dynamics, or in the inverse dynamics and h too (D fitted per joint; never negative)",
               _DAMPING, conventions.damping),
    Hypothesis("fused_inertia", "a body fixed to a moving one (through fixed joints that rotate) fused into it with "
               "its rotational inertia unrotated, as the symmetric part of R I (or I R^T), or as R^T I R instead of "
               "R I R^T", _INERTIA, readings.fused_inertia),
    Hypothesis("velocity_representation", "the free base's 6 velocity coordinates in the mixed or the inertial "
               "representation instead of the body twist (M' = T^T M T, g' = T^T g, J' = J T, A_G' = A_G T, ...)",
               _ALL - set(HAMILTONIAN), conventions.velocity_representation),
    Hypothesis("axis_unnormalised", "a joint axis that is not a unit vector used as written: the joint turns |a| "
               "times its coordinate (the loader's warning as evidence)", _ALL, importers.axis_unnormalised),
    Hypothesis("mass_unit", "masses in another unit (grams read as kg, or kg as grams), the inertia kept or scaled "
               "with them, on every link or on one", _NO_J, importers.mass_unit),
    Hypothesis("inertia_permuted", "a link's principal inertia entries exchanged (ixx and izz, ...; the products "
               "kept), on one link or on every link", _INERTIA, importers.inertia_permuted),
    Hypothesis("com_frame", "a link's centre of mass in the wrong frame: its inertial placed in the parent link's "
               "frame, or its offset not rotated by the joint origin's rpy", _NO_J, importers.com_frame),
    Hypothesis("joint_frozen", "a joint frozen (fixed at its zero position): its rows and columns zero",
               _ALL, importers.joint_frozen),
    Hypothesis("joint_type", "a revolute or continuous joint read as prismatic, or a prismatic one as revolute",
               _ALL, importers.joint_type),
    Hypothesis("axis_cardinal", "a non-cardinal joint axis mishandled: snapped to the nearest coordinate axis, or "
               "replaced by z after rotating the joint frame (and the child's with it)", _ALL,
               importers.axis_cardinal),
    Hypothesis("coriolis_factorization", "the Coriolis matrix another valid factorization of the velocity terms: "
               "C v agrees, the matrix (and the skew-symmetry of dM/dt - 2 C) does not", frozenset({"coriolis_matrix"}),
               importers.coriolis_factorization),
    Hypothesis("coriolis_scale", "the Coriolis matrix scaled: by 2 (the half of the Christoffel symbols missing) or "
               "1/2 (a fitted factor is listed, never an explanation)", frozenset({"coriolis_matrix"}),
               importers.coriolis_scale),
    Hypothesis("frame_reference", "a frame quantity asked in one reference frame (LOCAL, WORLD, LOCAL_WORLD_ALIGNED) "
               "given in another", _FR.PER_REFERENCE, frame_readings.frame_reference),
    Hypothesis("spatial_order", "spatial vectors and the rows of Jacobians and of A_G (linear; angular) instead of "
               "(angular; linear)", _FR.SPATIAL, frame_readings.spatial_order),
    Hypothesis("acceleration_kind", "the classical acceleration (spatial + omega x v) given for the spatial one, or "
               "the reverse", _FR.ACCELERATIONS, frame_readings.acceleration_kind),
    Hypothesis("jdot_v", "Jdot v taken as the frame's acceleration at a = 0 of the other kind (the spatial drift, "
               "which is Jdot v in LOCAL and WORLD only; or the classical one everywhere)", _FR.JDOT_V,
               frame_readings.jdot_v),
    Hypothesis("com_convention", "the centre of mass (its Jacobian, the centroidal momentum's axes) in the base link's "
               "frame instead of the world, or with the links fixed to the world counted", _FR.CENTRE_OF_MASS,
               frame_readings.com_convention),
    Hypothesis("momentum_point", "the centroidal momentum taken about the world origin or the base's origin "
               "instead of the centre of mass", frozenset(_FR.MOMENTUM), frame_readings.momentum_point),
)})

#: id -> what it supposes (a view of :data:`REGISTRY`).
HYPOTHESES = MappingProxyType({k: h.description for k, h in REGISTRY.items()})
#: id -> the quantities it can change (a view of :data:`REGISTRY`).
EFFECTS = MappingProxyType({k: h.effects for k, h in REGISTRY.items()})


def _with_evidence(c: Candidate, hyp: Hypothesis, priors) -> Candidate:
    said = ()
    if priors is not None:
        said = (priors.for_links(c.target) if hyp.inertia_repair else ()) + priors.for_hypothesis(c.hypothesis)
    return dataclasses.replace(c, effects=hyp.effects, evidence=tuple(dict.fromkeys(c.evidence + said)))


def candidates(chain, layout, ctx) -> list[Candidate]:
    """Every candidate of every hypothesis that can change a failing quantity, localized ones first.

    On a chain not read from a URDF (MJCF), the URDF edits (:mod:`.variants`) have no file to edit: only the
    candidates without edits are proposed, the readings of the outputs and of the chain's own numbers (output
    transforms, a gravity factor)."""
    failing = set(ctx.failing)
    editable = chain.source_format == "urdf"
    out = []
    priors = getattr(ctx, "priors", None)
    for hyp in REGISTRY.values():
        if not hyp.effects & failing:
            continue
        for c in hyp.propose(chain, layout, ctx):
            if c.edits and not editable:
                continue
            out.append(_with_evidence(c, hyp, priors))
    order = {id(c): i for i, c in enumerate(out)}
    covers = {id(c): not (failing - c.effects) for c in out}
    return sorted(out, key=lambda c: (not covers[id(c)], c.priority, order[id(c)]))
