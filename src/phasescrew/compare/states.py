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

:func:`balanced_starts` is where a comparison run's chunks begin: chunks of the size asked for, except that the
states after an even number of them (at most two chunks' worth) form four chunks of about equal size, so that
two workers taking chunks as they become free (:func:`.chunks.outcomes`, ``jobs=2``) finish together instead of
one idling for the last chunk (and one slower than the other, on a shared machine, leaves the faster at most
a quarter of that rest). The rule does not depend on the number of workers, so ``jobs=1``
walks the same chunks (the results depend on the chunks only where a solve bound is kept, and not there either
when the chunks are the same).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from ..model.record import MULTI_DOF_JOINT_TYPES, QUATERNION_OFFSET

__all__ = ["state_chunks", "balanced_starts", "TAIL_PIECES"]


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


#: The pieces the states after the even number of full chunks are cut into (:func:`balanced_starts`).
TAIL_PIECES = 4


def balanced_starts(samples: int, chunk: int) -> list[int]:
    """Where the chunks of ``samples`` states begin, ``chunk`` (>= 1) states each, balanced for two workers.

    Up to ``2 chunk`` states: ``0, chunk, ..`` as :func:`range`. Beyond: ``m`` chunks of ``chunk`` states,
    ``m = 2 floor((samples - 1) / (2 chunk))`` the largest even number with ``m chunk < samples``, then the
    ``r = samples - m chunk`` states left (``0 < r <= 2 chunk``) in :data:`TAIL_PIECES` chunks whose sizes
    differ by at most one (fewer when ``r`` is smaller). Two workers of equal speed then evaluate the same
    number of states to within two; one slower than the other leaves at most a piece (about half a chunk)
    to the faster. No chunk exceeds ``chunk`` states, and the first is ``chunk`` states whenever there are
    several, as with :func:`range`.
    """
    samples, chunk = int(samples), max(1, int(chunk))
    if samples <= 2 * chunk:
        return list(range(0, samples, chunk))
    m = 2 * ((samples - 1) // (2 * chunk))
    rest = samples - m * chunk
    pieces = min(TAIL_PIECES, rest)
    return list(range(0, m * chunk, chunk)) + [m * chunk + rest * i // pieces for i in range(pieces)]


def state_chunks(chain, samples: int, seed: int, chunk: int,
                 starts: Sequence[int] | None = None) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
    """``(start, states)`` for states ``start .. start + len - 1`` of ``draw_states(chain, samples, seed)``.

    ``chain`` is the :class:`~phasescrew.Chain`; ``chunk`` (>= 1) states per
    slice (the last may be shorter), or ``starts``: where the slices begin
    (increasing from 0, e.g. :func:`balanced_starts`; ``chunk`` is then
    unused). ``states`` holds ``q`` ``(n, nq)`` and ``v, a, tau`` ``(n, nv)``.
    """
    samples = int(samples)
    bounds_of = list(starts) if starts is not None else list(range(0, samples, max(1, int(chunk))))
    if samples > 0 and (not bounds_of or bounds_of[0] != 0 or bounds_of[-1] >= samples
                        or any(b >= a for a, b in zip(bounds_of[1:], bounds_of))):
        raise ValueError(f"chunk starts must increase from 0 below {samples}, got {bounds_of[:5]}...")
    sizes = [b - a for a, b in zip(bounds_of, bounds_of[1:] + [samples])]
    rng = np.random.default_rng(seed)
    segments = _segments(chain)
    gens: list[np.random.Generator] = [rng] * len(segments)
    if len(sizes) > 1:                       # else one chunk: the generator's own order, nothing to position
        gens = []
        for _, kind, width, bounds in segments:
            gens.append(_copy(rng))
            for n in sizes:
                _draw(rng, kind, bounds, (n, width))
    for s, n in zip(bounds_of, sizes):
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
