"""``phasescrew.Implementation``: the implementation protocol as a ``typing.Protocol``.

A complete implementation (phasescrew's engine, a class with every
quantity) satisfies it; a partial one does not, yet is accepted at run time
(the protocol states signatures, :func:`~phasescrew.compare.protocol.provided` what is there).
"""

from __future__ import annotations

import inspect
import types
import typing

import numpy as np

import phasescrew as ps
from phasescrew import engine
from phasescrew.compare.protocol import QUANTITIES, Implementation, provided
from phasescrew.reference.quantities import ARGUMENTS


def test_the_protocol_is_exported_and_its_members_are_registry_quantities_with_their_arguments():
    assert ps.Implementation is Implementation
    assert "Implementation" in ps.__all__
    members = [k for k in vars(Implementation) if not k.startswith("_")]
    assert len(members) >= 15, members
    assert set(members) <= set(QUANTITIES), members
    for k in members:
        params = list(inspect.signature(getattr(Implementation, k)).parameters)
        assert params == ["self", "context", *ARGUMENTS[k]], k
        assert typing.get_type_hints(getattr(Implementation, k))["return"] is np.ndarray


def test_the_engine_is_a_complete_implementation_and_a_partial_one_is_not():
    assert isinstance(engine, Implementation)
    partial = types.SimpleNamespace(mass_matrix=engine.mass_matrix)
    assert not isinstance(partial, Implementation)
    assert provided(partial) == ("mass_matrix",)
    r = ps.validate("paper_2dof", samples=5, implementation=partial)
    assert r.passed
    assert r.checked == ["mass_matrix"]
