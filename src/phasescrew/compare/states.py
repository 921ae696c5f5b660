"""The states of :func:`phasescrew.reference.draw_states`, in chunks: the same numbers, bit for bit, in bounded memory.

:func:`state_chunks` yields ``(start, {"q", "v", "a", "tau"})`` for
consecutive slices of the ``samples`` states that
``draw_states(chain, samples, seed)`` returns, without ever holding more
than one chunk. ``draw_states`` draws each array for *all* states before
the next (every ``q``, then every ``v``, ...), so a chunk of states takes
its values from several places of the generator's stream: each *segment*
(``q``, ``v``, ``a``, ``tau``, then per planar, floating or spherical joint its
quaternion and free-root position draws, in ``draw_states``'s order) gets
its own copy of the generator, positioned at the start of that segment by
drawing the segments before it once and discarding them (chunk by chunk).
A segment drawn chunk by chunk gives the numbers of one draw of all of it,
since numpy's ``Generator`` fills an array element by element from one
stream. ``tests/compare/test_comparison.py`` checks that the chunks
concatenate to ``draw_states``'s arrays (fixed, planar and floating bases);
a change of ``draw_states``'s order must be made here too, and that test says so.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from ..model.record import MULTI_DOF_JOINT_TYPES, QUATERNION_OFFSET

__all__ = ["state_chunks"]


def _segments(chain) -> list[tuple[str, str, int, tuple]]:
    """``(key, kind, width, bounds)`` of each draw of ``draw_states``, in its order."""
    nq, nv = chain.nq, chain.nv
    out = [("q", "uniform", nq, (-np.pi, np.pi)), ("v", "normal", nv, ()), ("a", "normal", nv, ()),
           ("tau", "normal", nv, ())]
    if chain.has_multi_dof_joints:
        for j, t in enumerate(chain.joint_types):
            if t not in MULTI_DOF_JOINT_TYPES or chain.joint_nq[j] == 0:
                continue
            if t in QUATERNION_OFFSET:
                out.append((f"quat{j}", "normal", 4, ()))
            if chain.parents[j] < 0 and t != "spherical":
                k = 3 if t == "floating" else 2
                out += [(f"near{j}", "uniform", k, (-1.0, 1.0)), (f"direction{j}", "normal", k, ()),
                        (f"far{j}", "uniform", 1, (1.0, 3.0))]
    return out


def _draw(rng: np.random.Generator, kind: str, bounds: tuple, shape: tuple) -> np.ndarray:
    return rng.uniform(bounds[0], bounds[1], size=shape) if kind == "uniform" else rng.standard_normal(shape)


def _copy(rng: np.random.Generator) -> np.random.Generator:
    bit = type(rng.bit_generator)()
    bit.state = rng.bit_generator.state
    return np.random.Generator(bit)


def state_chunks(chain, samples: int, seed: int, chunk: int) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
    """``(start, states)`` for states ``start .. start + len - 1`` of ``draw_states(chain, samples, seed)``.

    ``chain`` is the :class:`~phasescrew.Chain`; ``chunk`` (>= 1) states per
    slice (the last may be shorter). ``states`` holds ``q`` ``(n, nq)`` and
    ``v, a, tau`` ``(n, nv)``.
    """
    samples, chunk = int(samples), max(1, int(chunk))
    rng = np.random.default_rng(seed)
    segments = _segments(chain)
    if samples <= chunk:                     # one chunk: the generator's own order, nothing to position
        starts = None
    else:
        starts = []
        for _, kind, width, bounds in segments:
            starts.append(_copy(rng))
            for s in range(0, samples, chunk):
                _draw(rng, kind, bounds, (min(chunk, samples - s), width))
    for s in range(0, samples, chunk):
        n = min(chunk, samples - s)
        gens = [rng] * len(segments) if starts is None else starts
        raw = {key: _draw(g, kind, bounds, (n, width)) for g, (key, kind, width, bounds) in zip(gens, segments)}
        q = raw["q"]
        for j, t in enumerate(chain.joint_types):
            if t not in MULTI_DOF_JOINT_TYPES or chain.joint_nq[j] == 0 or not chain.has_multi_dof_joints:
                continue
            qi = chain.q_index[j]
            if t in QUATERNION_OFFSET:
                quat = raw[f"quat{j}"]
                k = qi + QUATERNION_OFFSET[t]
                q[:, k:k + 4] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
            if chain.parents[j] < 0 and t != "spherical":
                k = 3 if t == "floating" else 2
                direction = raw[f"direction{j}"]
                direction /= np.linalg.norm(direction, axis=1, keepdims=True)
                far = direction * 10.0 ** raw[f"far{j}"]
                q[:, qi:qi + k] = np.where((np.arange(s, s + n) % 2 == 0)[:, None], raw[f"near{j}"], far)
        yield s, {"q": q, "v": raw["v"], "a": raw["a"], "tau": raw["tau"]}
