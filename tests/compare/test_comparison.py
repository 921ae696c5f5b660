"""The one comparison run (:mod:`phasescrew.compare.comparison`): chunked states, chunk-independent results,
undefined reference values skipped, and memory that does not grow with the number of states.

Oracles: :func:`phasescrew.reference.draw_states` for the streamed states
(bit for bit); the same run in one chunk for the chunked one (bit for bit);
a robot without mass, where Pinocchio's centre of mass is 0/0; the address
space of a child process, limited with ``resource.setrlimit``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import types
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew._io import jsonable
from phasescrew.compare.comparison import run_comparison
from phasescrew.compare.states import state_chunks
from phasescrew.reference.metrics import draw_states

PLANAR_ROOT = """<robot name="planar_root">
  <link name="base"><inertial><mass value="2"/><inertia ixx="0.1" iyy="0.2" izz="0.3" ixy="0" ixz="0" iyz="0"/>
  </inertial></link>
  <link name="arm"><inertial><origin xyz="0.3 0 0"/><mass value="1"/>
  <inertia ixx="0.01" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="world"/>
  <joint name="slide" type="planar"><parent link="world"/><child link="base"/><axis xyz="0 0 1"/></joint>
  <joint name="elbow" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"""

MASSLESS = """<robot name="massless">
  <link name="base"/><link name="l1"/><link name="l2"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"""


def _chain(which: str) -> ps.Chain:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if which == "planar_root":
            return ps.load_urdf(PLANAR_ROOT)
        name, _, base = which.partition(":")
        return ps.load_robot(name, floating_base=base == "floating")


@pytest.mark.parametrize("which", ["ur5", "solo12:floating", "paper_2dof:floating", "planar_root"])
@pytest.mark.parametrize("chunk", [1, 7, 36, 37, 100])
def test_state_chunks_concatenate_to_draw_states_bit_for_bit(which, chunk):
    chain = _chain(which)
    want = draw_states(chain, 37, 5)
    parts = list(state_chunks(chain, 37, 5, chunk))
    assert [s for s, _ in parts] == list(range(0, 37, chunk))
    for k in want:
        np.testing.assert_array_equal(np.concatenate([p[k] for _, p in parts]), want[k], err_msg=k)


def _faulty():
    """phasescrew's engine with a gravity sign error, NaN kinetic energy at states 30 and 31, and an error."""
    def kinetic_energy(chain, q, v):
        out = engine.kinetic_energy(chain, q, v)
        return np.where(np.abs(q[:, 0] - _Q30[0]) < 1e-15, np.nan, out) if _Q30 is not None else out

    def potential_energy(chain, q):
        raise RuntimeError("not today")
    return types.SimpleNamespace(mass_matrix=engine.mass_matrix, gravity_torque=lambda c, q: -engine.gravity_torque(c, q),
                                 kinetic_energy=kinetic_energy, potential_energy=potential_energy,
                                 inverse_dynamics=engine.inverse_dynamics, dH_dp=engine.dH_dp)


_Q30 = draw_states(6, 40, 3)["q"][30]


def test_results_and_errors_do_not_depend_on_the_chunk_size():
    chain = _chain("ur5")
    one = run_comparison(chain, _faulty(), samples=40, seed=3)
    many = run_comparison(chain, _faulty(), samples=40, seed=3, chunk=7)
    assert (one.chunks, many.chunks) == (1, 8)      # 4 chunks of 7 states, then the 12 left in 4
    as_json = lambda c: json.dumps(jsonable({k: r.to_dict() for k, r in c.results.items()}))  # noqa: E731
    assert as_json(one) == as_json(many)
    for k in one.errors:
        np.testing.assert_array_equal(one.errors[k], many.errors[k], err_msg=k)
    assert one.max_condition_number == many.max_condition_number
    assert one.notes == many.notes
    r = many.results
    assert r["gravity_torque"].status == "failed"
    assert r["potential_energy"].status == "error"
    assert r["kinetic_energy"].status == "failed"
    assert r["kinetic_energy"].worst_state.index == 30
    assert r["kinetic_energy"].reason == "non-finite in 1 of 40 states (state 30)"
    assert r["mass_matrix"].status == "passed"
    assert r["coriolis_matrix"].status == "skipped"
    assert many.retained == 7
    assert one.retained == 40


def test_validate_diagnoses_from_the_comparison_values():
    """validate's diagnosis of a sign error names the gravity hypothesis, on the values of its one run."""
    r = ps.validate("paper_2dof", samples=20, implementation=_faulty(), quantities=["gravity_torque", "mass_matrix"])
    top = r.quantities["gravity_torque"].diagnosis[0]
    assert r.failed == ["gravity_torque"], top
    assert top["explains"], top


def test_a_massless_kinematic_robot_validates_with_total_momentum_skipped(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")             # the loader says the mass matrix is singular: it is
        r = ps.validate(MASSLESS, samples=10)
    assert r.passed
    tm = r.quantities["total_momentum"]
    assert tm.status == "skipped"
    assert "without mass" in tm.reason
    assert r.quantities["mass_matrix"].status == "passed"
    assert r.quantities["hamiltonian"].status == "skipped"
    path = tmp_path / "massless.urdf"
    path.write_text(MASSLESS)
    from phasescrew.cli import main
    import io
    out = io.StringIO()
    assert main(["validate", str(path), "--samples", "5", "--out", str(tmp_path / "out")], stdout=out,
                stderr=io.StringIO()) == 0, out.getvalue()


_MEMORY_CHILD = textwrap.dedent("""
    import resource, sys, warnings
    warnings.simplefilter("ignore")
    import phasescrew as ps
    from phasescrew import engine
    from phasescrew.compare.comparison import run_comparison

    def address_space():
        for line in open("/proc/self/status"):
            if line.startswith("VmPeak"):
                return int(line.split()[1]) * 1024

    chain = ps.load_robot("ur5")
    run_comparison(chain, engine, samples=2000, quantities=["potential_energy"])   # every import, every cache
    limit = address_space() + int(sys.argv[2]) * 2 ** 20
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    n = int(sys.argv[1])
    try:
        c = run_comparison(chain, engine, samples=n, quantities=["potential_energy"],
                           chunk=n if sys.argv[3] == "one" else None)
    except MemoryError:
        print("MemoryError")
    else:
        print(c.results["potential_energy"].status, c.chunks)
""")


def _child(samples: int, margin_mb: int, how: str) -> str:
    out = subprocess.run([sys.executable, "-c", _MEMORY_CHILD, str(samples), str(margin_mb), how],
                         capture_output=True, text=True, timeout=600,
                         env={**__import__("os").environ, "PHASESCREW_BACKEND": "numpy", "OPENBLAS_NUM_THREADS": "1"})
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.strip()


@pytest.mark.slow
def test_memory_does_not_grow_with_the_number_of_states(compiled_kernels):
    """2 * 10^5 states of ur5 within 150 MB above a 2000-state run; the same states in one chunk do not fit.

    Why not 10^7 within 2 GiB: Pinocchio is called once per state (about 30 us here), so 10^7 states take
    minutes. The claim is the bound, which this shows at a twentieth of the states with a limit the unchunked
    run exceeds (it needs about 240 MB more at 2 * 10^5 states, 12 GB at 10^7); the streamed run needs one
    chunk (about :data:`~phasescrew.compare.comparison.CHUNK_BYTES`) plus 8 bytes per state and quantity.
    """
    status, chunks = _child(200_000, 150, "streamed").split()
    assert status == "passed"
    assert int(chunks) > 1
    assert _child(200_000, 150, "one") == "MemoryError"


def test_a_run_that_cannot_fit_is_refused_before_any_work():
    """10^14 states need 8 * 10^14 bytes per quantity for their errors: a clear error, not a MemoryError."""
    with pytest.raises(ps.errors.InvalidInputError, match=r"samples=100000000000000 needs about .* GiB"):
        ps.validate("ur5", samples=10 ** 14, quantities=["gravity_torque"])
