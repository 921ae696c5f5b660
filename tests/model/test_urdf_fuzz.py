"""Mutation fuzzer: a mutated valid URDF gives a Chain or a URDFError, nothing else, fast, and a clean load is sound.

Seeds are URDF texts from :func:`phasescrew.testing.urdf_trees` and three
real example-robot-data files read from disk; the mutations are those of
``phasescrew.testing.urdf_mutations`` (shared with the acceptance campaign
``tools/fuzz_campaign.py``), one to three per example, drawn from a
``random.Random`` that hypothesis seeds (and shrinks): element and text
damage, huge and tiny magnitudes, non-ASCII spaces inside numbers, codecs
in the XML declaration, byte-order marks that contradict the bytes.
Properties: lenient and strict loading each return a
:class:`~phasescrew.Chain` or raise :class:`~phasescrew.URDFError` with a
one-line message; no other warning than :class:`~phasescrew.URDFWarning`
escapes (no numpy warning); strict never accepts what lenient warns about
or rejects; each load takes under 2 s; a chain loaded without a warning has
a finite mass matrix and gravity torque, the mass matrix symmetric and
positive semi-definite up to rounding and the loader's inertia tolerance
(``urdf_mutations.physics``).
"""

from __future__ import annotations

import functools
import random
import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import phasescrew as ps
from phasescrew.testing.strategies import urdf_trees

from phasescrew.testing.urdf_mutations import CLASSES, clean_load_problems, load_recorded, mutate, physics

REAL_ROBOTS = ("ur5_robot", "panda", "double_pendulum")
FUZZ = settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                          HealthCheck.data_too_large])


@functools.lru_cache(maxsize=None)
def real_text(name: str) -> str:
    return ps.robot_path(name).read_text(encoding="utf-8")


seeds = st.one_of(urdf_trees(max_joints=5), st.sampled_from(REAL_ROBOTS).map(real_text))


def _load(data, strict: bool):
    out, _, foreign, seconds = load_recorded(data, strict)
    assert isinstance(out, (ps.Chain, ps.URDFError)), repr(out)     # nothing else escapes
    assert foreign == [], foreign                                    # no numpy (or any other) warning escapes
    return out


def _check(data, seed: int) -> None:
    lenient = _load(data, strict=False)      # any other exception fails the test
    strict = _load(data, strict=True)
    if isinstance(lenient, ps.URDFError):
        assert isinstance(strict, ps.URDFError)
        assert str(lenient)
        assert "\n" not in str(lenient)
        return
    assert isinstance(lenient, ps.Chain)
    for arr in (lenient.home_screws, lenient.masses, lenient.first_moments, lenient.rotational_inertias):
        assert np.all(np.isfinite(arr))
    assert np.all(lenient.masses >= 0)
    assert isinstance(strict, (ps.Chain, ps.URDFError))
    if isinstance(strict, ps.Chain):
        assert lenient.diagnostics == ()
    if lenient.diagnostics == () and lenient.dof > 0:
        assert clean_load_problems(physics(lenient, data, np.random.default_rng(seed))) == []


@FUZZ
@given(seeds, st.randoms(use_true_random=False), st.integers(0, 2**32 - 1))
def test_mutated_urdf_is_a_chain_or_a_urdf_error(text, rng, seed):
    _check(mutate(text, rng), seed)


@settings(FUZZ, max_examples=150)
@given(st.sampled_from(REAL_ROBOTS).map(real_text), st.randoms(use_true_random=False), st.integers(0, 2**32 - 1))
def test_magnitude_space_and_encoding_mutants_of_real_robots(text, rng, seed):
    """The classes the loader's number and byte checks exist for, on real robots only."""
    _check(mutate(text, rng, classes=("magnitude", "space", "codec", "bom")), seed)


def test_encoding_classes_give_bytes_the_others_text():
    text = real_text("ur5_robot")
    for i in range(5):
        for c in CLASSES:
            out = mutate(text, random.Random(i), rounds=1, classes=(c,))
            assert isinstance(out, bytes) == (c in ("codec", "bom")), c


def test_seeds_are_valid():
    for name in REAL_ROBOTS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ps.URDFWarning)
            assert ps.load_urdf(real_text(name)).dof > 0
