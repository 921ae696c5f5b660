"""The compiled backend's frames and centroidal momentum: the signatures of :mod:`phasescrew.engine.numpy.frames` and
:mod:`phasescrew.engine.numpy.centroidal`, run by :mod:`.frame_kernels` over threads (:mod:`._runtime`: bitwise the
same result at any thread count).

The frame table (:func:`frame_table_of`) is repacked from the numpy engine's :class:`~phasescrew.engine.numpy.frames.FrameModel`,
as the joint table (:mod:`._table`) is from its column model: one source of the placements. Chains with coupled
mimic joints run on their uncoupled twin and map by the coupling matrix ``S`` (:mod:`phasescrew.engine._coupling`),
as the numpy engine does. Each kernel is reached through :func:`._runtime.kernel`, which self-tests it at its first
use in a process (:func:`self_test`: against the numpy engine on the self-test chain, computed there).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ...errors import InvalidInputError
from ..numpy import centroidal as numpy_centroidal
from ..numpy import frames as numpy_frames
from ..numpy._batch import flatten_states
from .._cache import per_chain
from .._coupling import coupling_of
from .._inputs import check_out, into_out
from ..numpy.frames import LOCAL, SPATIAL, frame_indices, frame_model_of, kind_of, reference_of
from . import _runtime, _selftest
from ._table import table_of

__all__ = ["frame_poses", "frame_velocity", "frame_jacobian", "frame_jacobian_dot_v", "frame_acceleration",
           "center_of_mass", "com_jacobian", "centroidal_momentum_matrix", "centroidal_momentum",
           "centroidal_momentum_rate", "centroidal_derivatives", "frame_table_of", "FrameTable", "FrameSelection",
           "SELECTIONS_KEPT", "self_test",
           "SELF_TESTS"]

#: kernel -> the functions of this module that exercise it (name, arguments among ``q, v, a``, options), each
#: compared with the numpy engine's function of that name on the self-test chain (:mod:`._selftest`).
SELF_TESTS = {
    "frames_kernel": (("frame_poses", "q", {}), ("frame_velocity", "q v", {"frame": "arm", "reference": "WORLD"}),
                      ("frame_jacobian", "q", {"frame": ["slider", "puck"], "reference": "LOCAL"}),
                      ("frame_jacobian_dot_v", "q v", {"frame": "slider", "reference": "LOCAL_WORLD_ALIGNED"}),
                      ("frame_acceleration", "q v a", {"frame": "puck", "reference": "LOCAL", "kind": "classical"})),
    "centroidal_kernel": (("center_of_mass", "q", {}), ("com_jacobian", "q", {}),
                          ("centroidal_momentum_matrix", "q", {}), ("centroidal_momentum", "q v", {}),
                          ("centroidal_momentum_rate", "q v a", {})),
    "centroidal_derivatives_kernel": (("centroidal_derivatives", "q v a", {}),),
}
_WHERE = {"LOCAL": 0, "WORLD": 1, "LOCAL_WORLD_ALIGNED": 2}
_NUMPY = {**{k: getattr(numpy_frames, k) for k in numpy_frames.__all__},
          **{k: getattr(numpy_centroidal, k) for k in numpy_centroidal.__all__}}


def self_test(kernel: str) -> list[str]:
    """``kernel``'s functions on the self-test chain against the numpy engine's (computed here); the names of
    those that differ by more than :data:`._selftest.RTOL` of their scale."""
    chain = _selftest.selftest_chain()
    state = _selftest.selftest_state(chain)
    bad = []
    for name, args, options in SELF_TESTS.get(kernel, ()):
        xs = [state[k] for k in args.split()]
        got, want = globals()[name](chain, *xs, **options), _NUMPY[name](chain, *xs, **options)
        for i, (g, w) in enumerate(zip(got if isinstance(got, tuple) else (got,),
                                       want if isinstance(want, tuple) else (want,))):
            scale = max(1.0, float(np.max(np.abs(w))))
            err = float(np.max(np.abs(g - w), initial=0.0)) if np.all(np.isfinite(g)) else float("nan")
            if not err <= _selftest.RTOL * scale:
                bad.append(f"{name}[{i}] (off by {err:.3g})")
    return bad


@dataclass(frozen=True, eq=False)
class FrameSelection:
    """The frames one call asks for, as the kernels take them: ``fint``, ``fflt`` their rows of the
    :class:`FrameTable` and ``joints`` the joints that move them (the union of their supports, ascending: a
    parent before its children), all read-only."""

    fint: np.ndarray
    fflt: np.ndarray
    joints: np.ndarray


#: Selections of frames kept per chain (past this many, the kept ones are dropped and kept anew).
SELECTIONS_KEPT = 64


@dataclass(frozen=True, eq=False)
class FrameTable:
    """Every frame of one uncoupled chain for the kernels: ``fint`` ``(n_f, 2)`` (joint, reference point) and
    ``fflt`` ``(n_f, 12)`` (``R_x`` row-major, ``p_x``); ``parents`` ``(n,)`` each joint's parent joint (``-1``: a
    root); :mod:`.frame_kernels`."""

    fint: np.ndarray
    fflt: np.ndarray
    parents: np.ndarray
    kept: dict = field(default_factory=dict, repr=False)

    def select(self, idx) -> FrameSelection:
        """The :class:`FrameSelection` of the frames ``idx`` (indices; ``None``: every frame), kept for reuse."""
        key = None if idx is None else tuple(int(i) for i in idx)
        hit = self.kept.get(key)
        if hit is not None:
            return hit
        rows = np.arange(self.fint.shape[0]) if key is None else np.array(key, dtype=np.int64)
        moving = np.zeros(self.parents.shape[0], dtype=bool)
        for j in self.fint[rows, 0]:
            while j >= 0 and not moving[j]:
                moving[j] = True
                j = self.parents[j]
        sel = FrameSelection(_frozen_copy(self.fint[rows]), _frozen_copy(self.fflt[rows]),
                             _frozen_copy(np.flatnonzero(moving).astype(np.int64)))
        if len(self.kept) >= SELECTIONS_KEPT:
            self.kept.clear()                # start over (one atomic step: threads may call at once)
        self.kept[key] = sel
        return sel

    @cached_property
    def every_joint(self) -> np.ndarray:
        """Every joint, ascending (the centroidal kernels' ``joints``)."""
        return _frozen_copy(np.arange(self.parents.shape[0], dtype=np.int64))


def _frozen_copy(a) -> np.ndarray:
    a = np.array(a, order="C")
    a.flags.writeable = False
    return a


@per_chain
def frame_table_of(chain) -> FrameTable:
    """The cached :class:`FrameTable` of an uncoupled chain."""
    fm = frame_model_of(chain)
    nf = chain.n_frames
    fint = np.zeros((nf, 2), dtype=np.int64)
    fflt = np.zeros((nf, 12))
    joint_of = {int(c): j for j, c in enumerate(np.asarray(chain.column_index) + np.asarray(chain.joint_nv) - 1)}
    for f in range(nf):
        c = int(fm.column[f])
        fint[f] = (joint_of[c] if c >= 0 else -1, fm.ref[f])
        fflt[f, :9] = fm.Rx[f].reshape(9)
        fflt[f, 9:] = fm.px[f]
    parents = np.array(chain.parents, dtype=np.int64).reshape(chain.n_joints)
    for x in (fint, fflt, parents):
        x.setflags(write=False)
    return FrameTable(fint, fflt, parents)


def _frozen(a) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    view = a.view()
    view.flags.writeable = False
    return view


def _run(chain, kernel: str, arrays, shape, extra, out, kshape=None, visits=None) -> np.ndarray:
    """``kernel`` on the (uncoupled) chain's flattened states ``arrays`` (``q`` then up to two more; placeholders
    the kernel does not read stand for ``V``, ``A`` when not given): the result ``lead + shape``; ``visits``:
    :func:`._runtime.run`'s."""
    table = table_of(chain)
    lead, flat = flatten_states(chain, *arrays)
    flat = [_frozen(a) for a in flat]
    B = flat[0].shape[0]
    while len(flat) < 3:                     # placeholders of the inputs the kernel's mode does not read
        z = np.zeros((1, chain.nv))
        z.flags.writeable = False
        flat.append(z)
    res = np.empty(lead + shape) if out is None else check_out(chain, out, lead + shape, flat)
    kshape = (int(np.prod(shape)),) if kshape is None else kshape
    _runtime.run(_runtime.kernel(kernel, self_test), table, flat, res.reshape((B,) + kshape), *extra, visits=visits)
    return res


def _frames(chain, frame, what: int, arrays, tail, reference="LOCAL", kind=SPATIAL, out=None) -> np.ndarray:
    if frame is None:
        sel = frame_table_of(chain).select(None)
        shape = (sel.fint.shape[0],) + tail
    else:
        idx, single = frame_indices(chain, frame)
        sel = frame_table_of(chain).select(idx)
        shape = tail if single else (len(idx),) + tail
    return _run(chain, "frames_kernel", arrays, shape,
                (sel.fint, sel.fflt, sel.joints, what, _WHERE[reference_of(reference).value],
                 int(kind_of(kind).value == "classical")), out, visits=sel.joints.shape[0] + sel.fint.shape[0])


def _mapped(chain, function, q, *rest, axis=None, out=None, **options):
    """``function`` on a mimic chain's uncoupled twin (velocities ``S v``), the result's last axis ``S^T`` if
    ``axis`` (a Jacobian's columns), copied into ``out``."""
    c = coupling_of(chain)
    res = function(c.uncoupled, c.q(q), *(c.v(x) for x in rest), **options)
    if axis is not None:
        res = c.force(res, axis=axis)
    return into_out(chain, res, out)


def frame_poses(chain, q, frames=None, *, out=None) -> np.ndarray:
    """The frames' poses in the world, ``(..., n_f, 4, 4)`` (:func:`phasescrew.engine.numpy.frames.frame_poses`)."""
    if chain.has_mimic:
        return _mapped(chain, frame_poses, q, out=out, frames=frames)
    return _frames(chain, frames, 0, (q,), (4, 4), out=out)


def frame_velocity(chain, q, v, frame, reference=LOCAL, *, out=None) -> np.ndarray:
    """The frame's twist in ``reference`` (:func:`phasescrew.engine.numpy.frames.frame_velocity`)."""
    if chain.has_mimic:
        return _mapped(chain, frame_velocity, q, v, out=out, frame=frame, reference=reference)
    return _frames(chain, frame, 1, (q, v), (6,), reference, out=out)


def frame_jacobian(chain, q, frame, reference=LOCAL, *, out=None) -> np.ndarray:
    """The frame Jacobian in ``reference``, ``(..., 6, nv)`` (:func:`phasescrew.engine.numpy.frames.frame_jacobian`)."""
    if chain.has_mimic:
        return _mapped(chain, frame_jacobian, q, axis=-1, out=out, frame=frame, reference=reference)
    return _frames(chain, frame, 2, (q,), (6, chain.nv), reference, out=out)


def frame_jacobian_dot_v(chain, q, v, frame, reference=LOCAL, *, out=None) -> np.ndarray:
    """``Jdot_f v`` in ``reference`` (:func:`phasescrew.engine.numpy.frames.frame_jacobian_dot_v`)."""
    if chain.has_mimic:
        return _mapped(chain, frame_jacobian_dot_v, q, v, out=out, frame=frame, reference=reference)
    return _frames(chain, frame, 3, (q, v), (6,), reference, out=out)


def frame_acceleration(chain, q, v, a, frame, reference=LOCAL, kind=SPATIAL, *, out=None) -> np.ndarray:
    """The frame's spatial or classical acceleration (:func:`phasescrew.engine.numpy.frames.frame_acceleration`)."""
    if chain.has_mimic:
        return _mapped(chain, frame_acceleration, q, v, a, out=out, frame=frame, reference=reference, kind=kind)
    return _frames(chain, frame, 4, (q, v, a), (6,), reference, kind, out=out)


def _centroidal(chain, what: int, arrays, shape, out=None) -> np.ndarray:
    return _run(chain, "centroidal_kernel", arrays, shape,
                (frame_table_of(chain).every_joint, what, table_of(chain).n_refs), out)


def center_of_mass(chain, q, *, out=None) -> np.ndarray:
    """``c``, ``(..., 3)`` (:func:`phasescrew.engine.numpy.centroidal.center_of_mass`)."""
    if chain.has_mimic:
        return _mapped(chain, center_of_mass, q, out=out)
    return _centroidal(chain, 0, (q,), (3,), out)


def com_jacobian(chain, q, *, out=None) -> np.ndarray:
    """``J_com``, ``(..., 3, nv)`` (:func:`phasescrew.engine.numpy.centroidal.com_jacobian`)."""
    if chain.has_mimic:
        return _mapped(chain, com_jacobian, q, axis=-1, out=out)
    return _centroidal(chain, 1, (q,), (3, chain.nv), out)


def centroidal_momentum_matrix(chain, q, *, out=None) -> np.ndarray:
    """``A_G``, ``(..., 6, nv)`` (:func:`phasescrew.engine.numpy.centroidal.centroidal_momentum_matrix`)."""
    if chain.has_mimic:
        return _mapped(chain, centroidal_momentum_matrix, q, axis=-1, out=out)
    return _centroidal(chain, 2, (q,), (6, chain.nv), out)


def centroidal_momentum(chain, q, v, *, out=None) -> np.ndarray:
    """``h_G``, ``(..., 6)`` (:func:`phasescrew.engine.numpy.centroidal.centroidal_momentum`)."""
    if chain.has_mimic:
        return _mapped(chain, centroidal_momentum, q, v, out=out)
    return _centroidal(chain, 3, (q, v), (6,), out)


def centroidal_momentum_rate(chain, q, v, a, *, out=None) -> np.ndarray:
    """``dh_G/dt``, ``(..., 6)`` (:func:`phasescrew.engine.numpy.centroidal.centroidal_momentum_rate`)."""
    if chain.has_mimic:
        return _mapped(chain, centroidal_momentum_rate, q, v, a, out=out)
    return _centroidal(chain, 4, (q, v, a), (6,), out)


def centroidal_derivatives(chain, q, v, a, *, out=None):
    """``(dh_dq, dhdot_dq, dhdot_dv, dhdot_da)``, ``(..., 6, nv)`` each
    (:func:`phasescrew.engine.numpy.centroidal.centroidal_derivatives`); ``out``: a tuple of four arrays."""
    if chain.has_mimic:
        c = coupling_of(chain)
        res = tuple(c.force(x, axis=-1) for x in centroidal_derivatives(c.uncoupled, c.q(q), c.v(v), c.v(a)))
    else:
        nv = chain.nv
        full = _run(chain, "centroidal_derivatives_kernel", (q, v, a), (4, 6, nv),
                    (frame_table_of(chain).every_joint, table_of(chain).n_refs), None)
        res = tuple(full[..., i, :, :] for i in range(4))
    if out is None:
        return res
    if not isinstance(out, tuple) or len(out) != 4:
        raise InvalidInputError(f"robot {chain.name!r}: out must be a tuple of 4 arrays, one per result")
    return tuple(into_out(chain, r, o) for r, o in zip(res, out))
