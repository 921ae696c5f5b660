"""The conformance matrix: peer engines and phasescrew's own against Pinocchio (``phasescrew conformance``).

Above the harness (one comparison per cell) and the peers
(:mod:`phasescrew.peers`, the adapters); below the command line.
:func:`run` (:mod:`.matrix`) returns the matrix's document without writing
anything; :mod:`.cells` computes one cell and its rows of
``conformance.json``; :mod:`.render` writes ``conformance.md`` and
``conformance.html`` from the document.
"""

from .cells import (DEFAULT_ROBOTS, DEFAULT_SAMPLES, DEFAULT_TIMEOUT, ENGINE, SCHEMA, Guarded, PeerInfo, cell, document,
                    peer_info)
from .matrix import Cell, Matrix, run, run_matrix, selected_peers

__all__ = ["run", "run_matrix", "Matrix", "Cell", "selected_peers", "DEFAULT_ROBOTS", "DEFAULT_SAMPLES",
           "DEFAULT_TIMEOUT", "ENGINE", "SCHEMA", "Guarded", "PeerInfo", "cell", "document", "peer_info"]
