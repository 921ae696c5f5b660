"""Each adapter is a valid implementation of the harness: ``phasescrew.validate(robot, implementation=adapter)``.

Through the protocol (``prepare(chain)``, batched functions), every quantity
the adapter agrees on directly (``test_peer_adapters.py``) also passes in the
report; what the peer cannot represent is ``skipped`` with its reason, never
an error.
"""

from __future__ import annotations

import warnings

import pytest

import phasescrew
from peer_cases import PEERS, adapter
from phasescrew.report.result import Status


@pytest.mark.parametrize("peer", list(PEERS))
def test_validate_through_the_adapter_passes_where_the_peer_agrees(peer):
    module = adapter(peer)
    spec = PEERS[peer]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = phasescrew.validate(spec["agree"], implementation=module, samples=4, seed=5,
                                     quantities=spec["quantities"])
    statuses = {k: report.quantities[k].status for k in spec["quantities"]}
    assert all(s is Status.PASSED for s in statuses.values()), {k: (s, report.quantities[k].reason)
                                                                for k, s in statuses.items()}
    assert report.settings["implementation"] == f"phasescrew.peers.{peer}"


@pytest.mark.parametrize(("peer", "robot", "words"), [
    ("urdf2casadi", "panda", "not all on one path"),
    ("modern_robotics", "panda", "serial chains only"),
])
def test_peer_unsupported_is_skipped_with_the_reason(peer, robot, words):
    from phasescrew.peers import PeerUnsupported
    assert issubclass(PeerUnsupported, NotImplementedError)
    assert issubclass(PeerUnsupported, phasescrew.PhasescrewError)
    module = adapter(peer)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = phasescrew.validate(robot, implementation=module, samples=2)
    offered = [k for k, e in report.quantities.items() if "has no" not in (e.reason or "")
               and "not requested" not in (e.reason or "")]
    assert offered
    assert report.passed
    for k in offered:
        assert report.quantities[k].status is Status.SKIPPED
        assert words in report.quantities[k].reason
