"""The readings of an engine's model defaults: a free base added, a joint damping, the free base's velocity representation.

Proposers of the catalogue (:data:`.catalogue.REGISTRY`), like those of
:mod:`.readings`:

* ``floating_base``: the implementation's model has a free base the URDF
  does not (an engine that floats the root by default): its outputs have
  ``nv + 6`` coordinates, and the comparison compared their fixed-base
  block (:func:`~phasescrew.compare.comparison.run_comparison`, the base's 6
  coordinates dropped at the end where the block is closer to the
  reference). With the base held at the peer's neutral pose (identity), at
  rest and unaccelerated, the joint block of a free-floating ``M``, ``g``,
  ``C``, ``tau``, ``h``, ``p``, ``J`` and the energies are the fixed-base
  values exactly: those the reference predicts as they are. The quantities
  that *solve* with ``M`` (forward dynamics with no force on the base, the
  momentum side with no base momentum) let the base move: they are
  predicted by Pinocchio on the same URDF with a free base
  (:class:`FreeFlyer`), their joint block. A quantity returned for
  ``nv + 6`` coordinates is reconciled only by a candidate that supposes
  this (:mod:`.search`); the verdict stays failed (the model differs from
  the URDF), now explained.
* ``damping``: a viscous joint damping ``-D v`` (URDF ``<dynamics
  damping>`` or an engine default), fitted by least squares per joint
  (:class:`~.transforms.Damping`; never negative), in the forward dynamics
  only or in the inverse dynamics and ``h`` too.
* ``velocity_representation``: on a free base, the base's 6 velocity
  coordinates in the mixed or the inertial representation instead of the
  body twist (:class:`~.transforms.BaseVelocity`).
"""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import URDFWarning
from ..model.load import load_urdf
from ..reference.pinocchio import PinocchioReference
from ..contract.quantities import HAMILTONIAN
from .._text import quoted
from .candidate import Candidate
from .predict import free_coordinates, single_joints
from .transforms import REPRESENTATIONS, BaseVelocity, Damping

__all__ = ["floating_base", "damping", "velocity_representation", "FreeFlyer", "uniform"]

#: The quantities a free base changes although its pose, rate and acceleration are held (they solve with M).
FREE_SOLVES = ("forward_dynamics",) + tuple(HAMILTONIAN)

_REPRESENTATION_WORDS = {
    "mixed": "mixed representation (angular velocity and the root origin's velocity, both in world coordinates)",
    "inertial": "inertial representation (the spatial twist in world coordinates: the world origin's velocity)",
}


class FreeFlyer:
    """The joint block of Pinocchio on the chain's URDF with a free base, the base at the identity pose, at rest,
    unforced and without momentum (the quantities of :data:`FREE_SOLVES`; the others as predicted)."""

    key = ("floating_base",)

    def __init__(self, chain) -> None:
        self.chain = chain
        self._reference: PinocchioReference | None = None

    def reference(self) -> PinocchioReference:
        if self._reference is None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", URDFWarning)
                free = load_urdf(self.chain.urdf_text, floating_base=True, gravity=np.asarray(self.chain.gravity))
            if list(free.joint_names[1:]) != list(self.chain.joint_names):
                raise ValueError("the free-base model orders the joints differently")
            self._reference = PinocchioReference(free)
        return self._reference

    def wrap(self, predict, fit=None):
        def floating(inputs, names):
            out = dict(predict(inputs, [n for n in names if n not in FREE_SOLVES]))
            solves = [n for n in names if n in FREE_SOLVES]
            if solves:
                B = inputs["q"].shape[0]
                pose = np.tile(np.array([0, 0, 0, 0, 0, 0, 1.0]), (B, 1))
                pad = np.zeros((B, 6))
                raw = self.reference().evaluate(np.concatenate([pose, inputs["q"]], -1),
                                                *(np.concatenate([pad, inputs[k]], -1) for k in ("v", "a", "tau")),
                                                p=np.concatenate([pad, inputs["p"]], -1), quantities=solves)
                for n in solves:
                    out[n] = raw[n] if n == "hamiltonian" else raw[n][..., 6:]
            return out
        return floating


def uniform(values) -> bool:
    """Every value the same (to 1e-6 relative): one default applied to every joint."""
    v = np.asarray(values, dtype=float)
    return v.size > 1 and bool(np.all(np.abs(v - v[0]) <= 1e-6 * max(abs(float(v[0])), 1e-300)))


def floating_base(chain, layout, ctx):
    ends = dict(getattr(ctx, "extended", {}) or {})
    if not ends or getattr(chain, "floating_base", False) or chain.source_format != "urdf":
        return                                    # FreeFlyer loads the URDF with a free base
    end = next(iter(ends.values()))
    n = chain.dof
    yield Candidate("floating_base", (), f"the implementation's model has a free base the URDF does not: it adds 6 "
                    f"free-base coordinates ({end} in its order; {n + 6} coordinates for the robot's {n}), its "
                    "fixed-base block compared -- the base held at rest at the identity pose for M, g, C, tau, h, "
                    "p, J and the energies, unforced (free to move) for the forward dynamics and the momentum side",
                    transforms=(FreeFlyer(chain),), keys=frozenset({("floating_base",)}), priority=0,
                    evidence=(f"it returned {quoted(ends)} for {n + 6} velocity coordinates, the robot has {n}",),
                    note="the verdict stays failed: the implementation's model differs from the URDF")


def damping(chain, layout, ctx):
    if not {"forward_dynamics", "inverse_dynamics", "bias_force"} & set(ctx.failing):
        return
    mask = (~free_coordinates(chain)).astype(float)
    floor = 1e-9 * max(ctx.scale.get("mass_matrix", 1.0), 1e-300)
    coords = [(chain.joint_names[j], chain.v_index[j]) for j in single_joints(chain)]
    for in_inverse, words in ((False, "in the forward dynamics only (the inverse dynamics without it)"),
                              (True, "in the forward dynamics, and added to the inverse dynamics and h")):
        if not in_inverse and "forward_dynamics" not in ctx.failing:
            continue
        d = Damping.estimate(ctx.base, ctx.fit, mask, in_inverse)
        if d is None:
            continue
        big = np.abs(d) > floor
        if not np.any(big):
            continue
        target = tuple(nm for nm, i in coords if big[i])
        values = [d[i] for _, i in coords if big[i]]
        said = (f"one value, {values[0]:.4g} N m s/rad, at every joint" if uniform(values) and len(values) == len(coords)
                else ", ".join(f"`{nm}` {d[i]:.4g}" for nm, i in coords if big[i]) + " N m s/rad")
        negative = [f"`{nm}` {d[i]:.4g}" for nm, i in coords if big[i] and d[i] < 0]
        yield Candidate("damping", target, f"a joint damping is applied as a passive force -D v {words} (D fitted: "
                        f"{said})", transforms=(Damping(d, mask, in_inverse),), keys=frozenset({("damping",)}),
                        priority=0, fitted=len(target), admissible=not negative,
                        inadmissible=f"a damping is never negative ({', '.join(negative)} N m s/rad)" if negative else "")


def velocity_representation(chain, layout, ctx):
    if not getattr(chain, "floating_base", False) or chain.joint_nv[0] != 6:
        return
    for rep in REPRESENTATIONS:
        yield Candidate("velocity_representation", (chain.joint_names[0],), f"the free base's 6 velocity "
                        f"coordinates (angular first) are read and written in the {_REPRESENTATION_WORDS[rep]} "
                        "instead of phasescrew's body twist", transforms=(BaseVelocity(rep),),
                        keys=frozenset({("base_velocity",)}), priority=0,
                        note="the generalized forces and accelerations transform with it (power kept)")
