"""The frame set of a comparison run: which frames the frame-level quantities are compared on.

By default the root link and every leaf link (a link no joint has as parent: end effectors, feet, tool flanges,
sensors fixed at the tips), :attr:`phasescrew.Chain.default_frames`; ``--frames NAME,...`` (``frames=``) names
others, by URDF link (a joint's name stands for its child link's frame, which a URDF makes the same).
"""

from __future__ import annotations

from collections.abc import Sequence

from ..errors import InvalidInputError
from ..model.record import Chain

__all__ = ["checked_frames"]


def checked_frames(chain: Chain, frames: Sequence[str] | None) -> tuple[str, ...]:
    """The frame set of a run: the chain's :attr:`~phasescrew.Chain.default_frames` (the root link and every leaf
    link) when ``None``, else ``frames`` as link names (a joint's name stands for its child link), each once;
    :class:`InvalidInputError` naming an unknown frame."""
    if frames is None:
        return tuple(chain.default_frames)
    if isinstance(frames, str):
        frames = [f for f in frames.split(",") if f.strip()]
    out = []
    for name in frames:
        try:
            link = chain.frame_names[chain.frame_index(str(name).strip())]
        except KeyError as exc:
            raise InvalidInputError(exc.args[0]) from None
        if link not in out:
            out.append(link)
    if not out:
        raise InvalidInputError(f"robot {chain.name!r}: the frame set is empty (name frames, or leave it out for the "
                                "root link and every leaf link)")
    return tuple(out)
