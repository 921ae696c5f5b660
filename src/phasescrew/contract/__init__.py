"""The contract an implementation is written against: the quantity registry, what an implementation is and
declares, and what a peer adapter is.

* :mod:`.quantities`: the registry of quantities (arguments, shapes, floors, equations), one source of truth;
* :mod:`.implementation`: the :class:`Implementation` Protocol, the :class:`Declared` record of what an
  implementation declares about how it computes (read once, checked once) and :class:`FileReading`;
* :mod:`.peer`: the :class:`PeerAdapter` Protocol, :func:`peer_version` and :func:`per_state` (an adapter's
  function of one state made the protocol's batched function).

Below the engine and everything that measures (it imports the base layer and the model only), so that the
comparison, the diagnosis and the peers' adapters all read the same contract.
"""

from .implementation import (COORDINATES, FORMATS, METHODS, SCHEMES, Declared, FileReading, Implementation,
                             QuantityFunction)
from .peer import PeerAdapter, PeerState, as_states, peer_version, per_state, require, stack_states

__all__ = ["Implementation", "QuantityFunction", "Declared", "FileReading", "METHODS", "SCHEMES", "COORDINATES",
           "FORMATS", "PeerAdapter", "PeerState", "peer_version", "require", "per_state", "as_states",
           "stack_states"]
