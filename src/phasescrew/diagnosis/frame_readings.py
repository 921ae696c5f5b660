r"""The mix-ups of the frame-level and centroidal quantities: readings of the reference's outputs (issue 32).

Proposers of the catalogue (:data:`.catalogue.REGISTRY`), each a transform of Pinocchio's values (the one
reference path, :class:`~.predict.ReferencePredictor`), never a run of the implementation again:

* ``frame_reference``: a value asked in one reference frame given in another (``LOCAL``, ``WORLD``,
  ``LOCAL_WORLD_ALIGNED``): :class:`Renamed`, Pinocchio's value in the other frame stands for the asked one;
* ``spatial_order``: spatial vectors (and the rows of the Jacobians and of ``A_G``) ``(linear; angular)``
  instead of phasescrew's ``(angular; linear)``: :class:`RowsSwapped`;
* ``acceleration_kind``: the classical acceleration given for the spatial one, or the reverse (they differ by
  ``(0; omega x v)``): :class:`Renamed`;
* ``jdot_v``: ``Jdot v`` taken as the frame's acceleration at ``a = 0`` of the other kind -- the spatial
  "drift", which is ``Jdot v`` in ``LOCAL`` and ``WORLD`` but not in ``LOCAL_WORLD_ALIGNED`` (there ``d/dt (J v)``
  is the classical one), or the classical drift everywhere: :class:`AtRest`;
* ``com_convention``: the centre of mass (its Jacobian, the centroidal momentum's axes) in the base link's frame
  instead of the world, or with the links fixed to the world counted as mass: :class:`ComFrame`;
* ``momentum_point``: the centroidal momentum taken about the world origin or the base's origin instead of the
  centre of mass (``k + (c - o) x l``): :class:`MomentumPoint`.

The free base's velocity representation (body, mixed, inertial) is the catalogue's ``velocity_representation``
(:class:`~.transforms.BaseVelocity`, which predicts these quantities too).
"""

from __future__ import annotations

import numpy as np

from ..contract.quantities import BY_NAME, FRAME_QUANTITIES
from .candidate import Candidate
from .transforms import base_rotation

__all__ = ["frame_reference", "spatial_order", "acceleration_kind", "jdot_v", "com_convention", "momentum_point",
           "Renamed", "RowsSwapped", "AtRest", "ComFrame", "MomentumPoint", "REFERENCES", "STEMS", "PER_REFERENCE",
           "MOMENTUM", "frame_name", "ACCELERATIONS", "JDOT_V", "CENTRE_OF_MASS", "SPATIAL"]

#: The reference frames (the registry's suffixes and Pinocchio's names).
REFERENCES = {"local": "LOCAL", "world": "WORLD", "local_world_aligned": "LOCAL_WORLD_ALIGNED"}
#: The frame-level quantities with a reference frame, by stem.
STEMS = ("frame_velocity", "frame_jacobian", "frame_jacobian_dot_v", "frame_acceleration",
         "frame_classical_acceleration")
PER_REFERENCE = frozenset(q.name for q in FRAME_QUANTITIES if q.name != "frame_poses")
#: The centroidal momentum's quantities about the centre of mass (the matrix, the momentum, its rate).
MOMENTUM = ("centroidal_momentum_matrix", "centroidal_momentum", "centroidal_momentum_rate")
_SIX = frozenset(PER_REFERENCE | set(MOMENTUM))
_SPATIAL = "spatial acceleration (the twist's rate)"
_CLASSICAL = "classical acceleration (the frame origin's, spatial + omega x v)"


def frame_name(stem: str, ref: str) -> str:
    """The registry's name of ``stem`` in reference ``ref`` (a key of :data:`REFERENCES`)."""
    return f"{stem}_{ref}"


def _cross(a, b):
    return np.cross(a, b, axis=-1)


class Renamed:
    """Pinocchio's value of another quantity stands for the asked one (``mapping``: asked -> given)."""

    def __init__(self, mapping: dict, key=("renamed",)) -> None:
        self.mapping = dict(mapping)
        self.key = key

    def wrap(self, predict, fit=None):
        mapping = self.mapping

        def renamed(inputs, names):
            base = predict(inputs, tuple(dict.fromkeys(mapping.get(n, n) for n in names)))
            return {n: base.get(mapping.get(n, n)) for n in names}
        return renamed


def _swap(name: str, x):
    """The six rows of a spatial value (its first axis of 6) in the other order."""
    if x is None:
        return None
    axis = -len(BY_NAME[name].shape)
    return np.concatenate([np.take(x, range(3, 6), axis=axis), np.take(x, range(0, 3), axis=axis)], axis=axis)


class RowsSwapped:
    """The quantities ``names`` with their ``(angular; linear)`` rows read as ``(linear; angular)``."""

    key = ("spatial_order",)

    def __init__(self, names) -> None:
        self.names = frozenset(names)

    def wrap(self, predict, fit=None):
        names_swapped = self.names

        def swapped(inputs, names):
            base = predict(inputs, names)
            return {n: _swap(n, base.get(n)) if n in names_swapped else base.get(n) for n in names}
        return swapped


class AtRest:
    """The asked quantities are other quantities at zero acceleration (``mapping``: asked -> its source)."""

    key = ("jdot_v",)

    def __init__(self, mapping: dict) -> None:
        self.mapping = dict(mapping)

    def wrap(self, predict, fit=None):
        mapping = self.mapping

        def at_rest(inputs, names):
            rest = [n for n in names if n not in mapping]
            out = dict(predict(inputs, rest)) if rest else {}
            asked = [n for n in names if n in mapping]
            if asked:
                x = {**inputs, "a": np.zeros_like(inputs["a"])}
                base = predict(x, tuple(dict.fromkeys(mapping[n] for n in asked)))
                out.update({n: base.get(mapping[n]) for n in asked})
            return {n: out.get(n) for n in names}
        return at_rest


def _shift_angular(name: str, x, d):
    """``x``'s angular rows plus ``d x`` its linear rows (a co-screw moved by ``-d``): ``(B, 6)`` or ``(B, 6, n)``."""
    if x is None:
        return None
    x = np.array(x, dtype=float)
    if x.ndim == 3:
        x[:, :3] += np.swapaxes(_cross(d[:, None, :], np.swapaxes(x[:, 3:], 1, 2)), 1, 2)
    else:
        x[:, :3] += _cross(d, x[:, 3:])
    return x


class MomentumPoint:
    """The centroidal momentum (its matrix, its rate) about ``point`` (``"origin"`` or ``"base"``, the free base's
    origin) instead of the centre of mass ``c``: ``k + (c - o) x l`` (every co-screw moved to ``o``)."""

    key = ("momentum_point",)

    def __init__(self, point: str, names=MOMENTUM) -> None:
        self.point = point
        self.names = tuple(names)

    def wrap(self, predict, fit=None):
        point, which = self.point, self.names

        def moved(inputs, names):
            targets = [n for n in names if n in which]
            base = predict(inputs, tuple(dict.fromkeys(list(names) + (["center_of_mass"] if targets else []))))
            out = {n: base.get(n) for n in names}
            if targets and base.get("center_of_mass") is not None:
                c = np.asarray(base["center_of_mass"], dtype=float)
                d = c - (np.asarray(inputs["q"], dtype=float)[:, 0:3] if point == "base" else 0.0)
                out.update({n: _shift_angular(n, base.get(n), d) for n in targets})
            return out
        return moved


class ComFrame:
    """The centre of mass in another frame or over other bodies (``how``):

    * ``"base"``: in the free base's frame, ``R^T (c - p)``; its Jacobian's rows and the centroidal momentum's
      axes rotated by ``R^T``;
    * ``"fixed_links"``: the links fixed to the world (mass ``m_f`` at ``c_f``) counted:
      ``c' = (m c + m_f c_f) / (m + m_f)``, ``J' = m J / (m + m_f)``, the momentum about ``c'`` (``mass``: ``m``,
      the moving bodies').
    """

    key = ("com_convention",)

    def __init__(self, how: str, fixed_mass: float = 0.0, fixed_com=None, mass: float = 0.0,
                 names=("center_of_mass", "com_jacobian") + MOMENTUM) -> None:
        self.how = how
        self.m_f, self.m = float(fixed_mass), float(mass)
        self.c_f = np.zeros(3) if fixed_com is None else np.asarray(fixed_com, dtype=float)
        self.names = frozenset(names)

    def wrap(self, predict, fit=None):
        how, m_f, c_f, m = self.how, self.m_f, self.c_f, self.m
        touched = set(self.names)

        def framed(inputs, names):
            need = list(names) + (["center_of_mass"] if touched & set(names) else [])
            base = predict(inputs, tuple(dict.fromkeys(need)))
            out = {n: base.get(n) for n in names}
            c = base.get("center_of_mass")
            if c is None or not touched & set(names):
                return out
            c = np.asarray(c, dtype=float)
            if how == "base":
                R, p = base_rotation(inputs["q"])
                Rt = np.swapaxes(R, -1, -2)
                for n in touched & set(names):
                    x = base.get(n)
                    if x is None:
                        continue
                    if n == "center_of_mass":
                        out[n] = np.einsum("bij,bj->bi", Rt, c - p)
                    elif n == "com_jacobian":
                        out[n] = Rt @ x
                    else:
                        x = np.array(x, dtype=float)
                        sub = (lambda y: Rt @ y) if x.ndim == 3 else (lambda y: np.einsum("bij,bj->bi", Rt, y))
                        x[:, :3], x[:, 3:] = sub(x[:, :3]), sub(x[:, 3:])
                        out[n] = x
                return out
            c2 = (m * c + m_f * c_f) / (m + m_f)
            for n in touched & set(names):
                x = base.get(n)
                if n == "center_of_mass":
                    out[n] = c2
                elif n == "com_jacobian" and x is not None:
                    out[n] = m / (m + m_f) * x
                elif x is not None:
                    out[n] = _shift_angular(n, x, c - c2)
            return out
        return framed


# --------------------------------------------------------------------------- the proposers

def _failing(ctx, names) -> bool:
    return bool(set(ctx.failing) & set(names))


def frame_reference(chain, layout, ctx):
    for asked, ASKED in REFERENCES.items():
        wanted = [frame_name(s, asked) for s in STEMS]
        if not _failing(ctx, wanted):
            continue
        for given, GIVEN in REFERENCES.items():
            if given == asked:
                continue
            mapping = {frame_name(s, asked): frame_name(s, given) for s in STEMS}
            yield Candidate("frame_reference", (), f"the frame quantities asked in {ASKED} are given in {GIVEN} (the "
                            f"twist, Jacobian, Jdot v and accelerations of the frame {_WHERE[given]})",
                            transforms=(Renamed(mapping, ("frame_reference", asked)),),
                            keys=frozenset({("frame_reference", asked)}), priority=0)


_WHERE = {"local": "in its own axes at its origin", "world": "in world axes at the world origin",
          "local_world_aligned": "in world axes at its origin"}


def spatial_order(chain, layout, ctx):
    frames = sorted(PER_REFERENCE)
    for names, words in ((frames, "the frame quantities' twists, accelerations and Jacobian rows"),
                         (list(MOMENTUM), "the centroidal momentum (and the rows of A_G, the rate)"),
                         (frames + list(MOMENTUM), "every spatial vector (frames and the centroidal momentum)")):
        if _failing(ctx, names):
            yield Candidate("spatial_order", (), f"{words} are read (linear; angular) instead of phasescrew's "
                            "(angular; linear)", transforms=(RowsSwapped(names),),
                            keys=frozenset({("spatial_order",)}), priority=0)


def acceleration_kind(chain, layout, ctx):
    spatial = {frame_name("frame_acceleration", r): frame_name("frame_classical_acceleration", r) for r in REFERENCES}
    classical = {v: k for k, v in spatial.items()}
    for mapping, words in ((spatial, f"the {_CLASSICAL} is given for the {_SPATIAL}"),
                           (classical, f"the {_SPATIAL} is given for the {_CLASSICAL}")):
        if _failing(ctx, mapping):
            yield Candidate("acceleration_kind", (), words, transforms=(Renamed(mapping, ("acceleration_kind",)),),
                            keys=frozenset({("acceleration_kind",)}), priority=0)


def jdot_v(chain, layout, ctx):
    names = {r: frame_name("frame_jacobian_dot_v", r) for r in REFERENCES}
    if not _failing(ctx, names.values()):
        return
    for source, words in (("frame_acceleration", "the frame's spatial acceleration at a = 0 (the drift "
                                                  "getFrameAcceleration gives), which is Jdot v in LOCAL and WORLD "
                                                  "but not in LOCAL_WORLD_ALIGNED, where d/dt (J v) is classical"),
                          ("frame_classical_acceleration", "the frame's classical acceleration at a = 0 in every "
                                                           "reference (Jdot v only in LOCAL_WORLD_ALIGNED)")):
        mapping = {n: frame_name(source, r) for r, n in names.items()}
        yield Candidate("jdot_v", (), f"Jdot v is taken as {words}", transforms=(AtRest(mapping),),
                        keys=frozenset({("jdot_v",)}), priority=0)


def _fixed_links(chain, layout):
    """``(mass, centre)`` of the links fixed to the world (not on any moving body), from the URDF."""
    m, h = 0.0, np.zeros(3)
    for f, name in enumerate(chain.frame_names):
        link = layout.model.links.get(name)
        if chain.frame_bodies[f] >= 0 or link is None or not link.has_inertial or link.mass <= 0:
            continue
        F = np.asarray(chain.frame_placements[f])
        m += link.mass
        h += link.mass * (F[:3, :3] @ np.asarray(link.com_xyz, dtype=float) + F[:3, 3])
    return m, (h / m if m > 0 else h)


def com_convention(chain, layout, ctx):
    names = ("center_of_mass", "com_jacobian") + MOMENTUM
    if not _failing(ctx, names):
        return
    if getattr(chain, "floating_base", False):
        for subset, words in ((names, "the centre of mass is expressed in the base link's frame (R^T (c - p)), its "
                                      "Jacobian's rows and the centroidal momentum in the base's axes"),
                              (names[:2], "the centre of mass is expressed in the base link's frame (R^T (c - p)) and "
                                          "its Jacobian's rows in the base's axes"),
                              (MOMENTUM, "the centroidal momentum (A_G, h_G, its rate) is expressed in the base's "
                                         "axes (the centroidal frame oriented as the base)")):
            if _failing(ctx, subset):
                yield Candidate("com_convention", (chain.frame_names[0],), words,
                                transforms=(ComFrame("base", names=subset),), keys=frozenset({("com_convention",)}),
                                priority=0)
    m_f, c_f = _fixed_links(chain, layout)
    if m_f > 0:
        fixed = [n for f, n in enumerate(chain.frame_names) if chain.frame_bodies[f] < 0
                 and (lk := layout.model.links.get(n)) is not None and lk.has_inertial and lk.mass > 0]
        what = "links fixed" if chain.source_format == "urdf" else "bodies welded"      # MJCF: bodies, no joint
        yield Candidate("com_convention", tuple(fixed), f"the {what} to the world ({m_f:.4g} kg) are counted in the "
                        "centre of mass (its Jacobian scaled by m / (m + m_fixed), the momentum about that point)",
                        transforms=(ComFrame("fixed_links", m_f, c_f, float(np.sum(chain.masses))),),
                        keys=frozenset({("com_convention",)}), priority=0)


def momentum_point(chain, layout, ctx):
    if not _failing(ctx, MOMENTUM):
        return
    points: list[tuple[str, tuple[str, ...], str]] = [
        ("origin", (), "the world origin instead of the centre of mass (k + c x l)")]
    if getattr(chain, "floating_base", False):
        points.append(("base", (chain.frame_names[0],), "the base's origin instead of the centre of mass "
                                                        "(k + (c - p_base) x l)"))
    for point, target, words in points:
        for names, what in ((MOMENTUM, "the centroidal momentum, its matrix and its rate are"),
                            (MOMENTUM[1:], "the centroidal momentum and its rate are (A_G about the centre of mass)"),
                            (MOMENTUM[:1], "the centroidal momentum matrix A_G is")):
            if _failing(ctx, names):
                yield Candidate("momentum_point", target, f"{what} taken about {words}",
                                transforms=(MomentumPoint(point, names),), keys=frozenset({("momentum_point",)}),
                                priority=0)


#: The quantities the readings can change (the catalogue's ``effects`` of each hypothesis): the accelerations,
#: ``Jdot v``, the centre of mass's and the centroidal momentum's.
ACCELERATIONS = frozenset(n for n in PER_REFERENCE if "acceleration" in n)
JDOT_V = frozenset(frame_name("frame_jacobian_dot_v", r) for r in REFERENCES)
CENTRE_OF_MASS = frozenset({"center_of_mass", "com_jacobian", *MOMENTUM})
SPATIAL = _SIX
