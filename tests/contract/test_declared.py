"""What an implementation declares (:class:`phasescrew.contract.Declared`): read once, checked once.

Oracles: the attributes of the module docstring's table, read from a module, a class and an object alike; each
bad declaration is an ImplementationError naming it when the implementation is bound, before any value is
computed; a ready ``DECLARED`` is taken as it is (the conformance matrix's wrapper passes its adapter's on).
"""

from __future__ import annotations

import types

import numpy as np
import pytest

from phasescrew import engine
from phasescrew.compare.protocol import bind
from phasescrew.conformance import Guarded
from phasescrew.contract import Declared
from phasescrew.errors import ImplementationError


def _mass_matrix(chain, q):
    return engine.mass_matrix(chain, q)


def test_the_declarations_are_read_from_a_module_a_class_and_an_object_alike():
    attrs = dict(batched=False, DTYPE="float32", KNOWN_BEHAVIOURS={"axis_sign": "it drops the sign"},
                 derivative_method={"dtau_dq": "finite_difference"}, derivative_step=1e-6,
                 derivative_scheme="central", derivative_coordinates="q", formats=("urdf", "mjcf"), frame_lists=True)
    module = types.ModuleType("impl")
    module.__dict__.update(attrs, mass_matrix=_mass_matrix)
    cls = type("Impl", (), dict(attrs, mass_matrix=lambda self, chain, q: _mass_matrix(chain, q)))
    for obj in (module, cls, cls()):
        d = Declared.of(obj)
        assert (d.batched, d.dtype, d.derivative_step, d.derivative_scheme, d.derivative_coordinates) == \
            (False, "float32", 1e-6, "central", "q")
        assert d.known_behaviours == {"axis_sign": "it drops the sign"}
        assert d.formats == ("urdf", "mjcf")
        assert d.method("dtau_dq") == "finite_difference"
        assert d.method("dtau_dv") == "analytical"
        assert d.frame_lists is True
    assert Declared.of(module).prepare is None
    assert Declared.of(cls).prepare is None


def test_the_engine_declares_float64_and_frame_lists_and_nothing_else():
    d = Declared.of(engine)
    assert (d.dtype, d.frame_lists, d.batched, d.method("dM_dq"), d.known_behaviours) == \
        ("float64", True, True, "analytical", {})


@pytest.mark.parametrize(("attrs", "words"), [
    ({"derivative_method": "symbolic"}, "derivative_method 'symbolic': must be one of"),
    ({"derivative_method": {"dtau_dq": "guessed"}}, "derivative_method 'guessed' of dtau_dq"),
    ({"derivative_method": {"mass_matrix": "autodiff"}}, "not a derivative quantity"),
    ({"derivative_step": 0.0}, "derivative_step must be a positive number"),
    ({"derivative_scheme": "backward"}, "derivative_scheme 'backward'"),
    ({"derivative_coordinates": "euler"}, "derivative_coordinates 'euler'"),
    ({"DTYPE": "half-ish"}, "DTYPE 'half-ish' is not a numpy dtype"),
    ({"formats": ("sdf",)}, "formats"),
    ({"batched": "yes"}, "batched must be True or False"),
])
def test_a_bad_declaration_is_a_named_error_when_the_implementation_is_bound(paper_2dof, attrs, words):
    impl = types.SimpleNamespace(mass_matrix=_mass_matrix, **attrs)
    with pytest.raises(ImplementationError, match=words):
        bind(impl, paper_2dof)


def test_a_declaration_whose_reading_fails_is_the_implementations_error(paper_2dof):
    class Broken:
        @property
        def DTYPE(self):
            raise KeyError("no dtype here")

        def mass_matrix(self, chain, q):
            return _mass_matrix(chain, q)
    with pytest.raises(ImplementationError, match="reading the declarations of .*Broken failed: KeyError"):
        bind(Broken(), paper_2dof)


def test_bind_reads_the_instance_a_class_constructs(paper_2dof):
    class PerState:
        def __init__(self, chain):
            self.batched = False                      # set by the constructor: counts

        def mass_matrix(self, chain, q):
            assert np.ndim(q) == 1
            return _mass_matrix(chain, q)
    bound = bind(PerState, paper_2dof)
    assert bound.batched is False
    assert bound.declared.batched is False


def test_the_matrix_wrapper_passes_its_adapters_declarations_on_with_its_own_prepare():
    adapter = types.ModuleType("adapter")
    adapter.__dict__.update(mass_matrix=_mass_matrix, prepare=lambda chain: chain, DTYPE="float32",
                            KNOWN_BEHAVIOURS={"gravity": "its gravity is 9.8"}, formats=("mjcf",))
    g = Guarded(adapter)
    d = Declared.of(g)
    assert d is g.DECLARED
    assert d.dtype == "float32"
    assert d.known_behaviours == {"gravity": "its gravity is 9.8"}
    assert d.formats == ("mjcf",)
    assert d.prepare == g.prepare
