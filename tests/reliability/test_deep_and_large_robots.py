"""Deep and large robots end in a result or a clear refusal, never a crash: Pinocchio parses a tree deeper than a
main thread's stack; a run whose Pinocchio data or derivative quantities cannot fit is refused before any work,
in the library (``InvalidInputError``) and on the command line (that robot's error, exit 2, the others'
reports written); ``derivative_samples`` is honoured exactly, never cut."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import InvalidInputError
from phasescrew.compare.comparison import check_fits, memory_need, run_comparison
from phasescrew.reference import footprint

resource = pytest.importorskip("resource")
SRC = str(Path(ps.__file__).resolve().parents[1])


def serial_urdf(n: int) -> str:
    """A serial chain of ``n`` revolute joints (each link 0.1 kg, 0.1 m)."""
    inertial = ('<inertial><origin xyz="0 0 0.05"/><mass value="0.1"/>'
                '<inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>')
    parts = [f'<robot name="serial{n}"><link name="l0">{inertial}</link>']
    for i in range(1, n + 1):
        parts.append(f'<link name="l{i}">{inertial}</link><joint name="j{i}" type="revolute"><parent link="l{i - 1}"/>'
                     f'<child link="l{i}"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>'
                     '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>')
    return "".join(parts) + "</robot>"


PARSE = r"""
import resource, sys
import phasescrew as ps
from phasescrew.reference.pinocchio_model import build_model, import_pinocchio
chain = ps.load_urdf(sys.argv[1])
print(build_model(import_pinocchio(), chain).nv)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_STACK of the main thread")
def test_pinocchio_parses_a_tree_deeper_than_the_main_threads_stack_allows(tmp_path):
    """3,000 links need about 6 MB of Pinocchio's recursive parse; the main thread gets 4 MiB here (a segfault
    before the parse ran in a thread of its own)."""
    path = tmp_path / "serial3000.urdf"
    path.write_text(serial_urdf(3000))
    limit = 4 * 2 ** 20
    run = subprocess.run([sys.executable, "-c", PARSE, str(path)], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "PYTHONPATH": SRC},
                         preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_STACK, (limit, limit)))
    assert run.returncode == 0, (run.returncode, run.stderr[-2000:])
    assert run.stdout.split() == ["3000"]


def test_the_parse_stack_covers_the_measured_need_of_the_deepest_tree_the_loader_accepts():
    """4 times the 2 kB per level measured, for as many links as the file has."""
    assert footprint.STACK_BYTES_PER_LINK >= 4 * 2048
    assert footprint.parse_stack_bytes(serial_urdf(100)) == footprint.STACK_BASE_BYTES + 101 * footprint.STACK_BYTES_PER_LINK


@pytest.mark.parametrize("n", [100, 160])
def test_the_estimate_of_pinocchios_data_bounds_what_it_takes_within_half(n):
    """One ``pinocchio.Data`` measured (resident pages, zeroed as it is built) against :func:`footprint.data_bytes`,
    in a fresh process: in the suite's own process, pages freed by earlier tests and other threads' allocations
    blur the resident delta."""
    pytest.importorskip("pinocchio")
    code = (
        "import os, sys, pinocchio as pin\n"
        "model = pin.buildModelFromXML(sys.stdin.read())\n"
        "def resident():\n"
        "    with open('/proc/self/statm') as f:\n"
        "        return int(f.read().split()[1]) * os.sysconf('SC_PAGE_SIZE')\n"
        "before = resident()\n"
        "data = model.createData()\n"
        "print(resident() - before)\n")
    out = subprocess.run([sys.executable, "-c", code], input=serial_urdf(n), capture_output=True, text=True,
                         check=True, timeout=120)
    taken = int(out.stdout.split()[-1])
    assert taken <= footprint.data_bytes(n) <= 1.5 * taken + 2 ** 20


def test_a_chain_whose_pinocchio_data_cannot_fit_is_refused_naming_it():
    chain = ps.load_urdf(serial_urdf(1500))           # Pinocchio's Data alone: 34 * 1500^3 bytes = 107 GiB
    need = memory_need(chain, 10, ["mass_matrix"])
    assert need["pinocchio"] > 100 * 2 ** 30
    if need["pinocchio"] < (footprint.memory_available() or 0):
        pytest.skip("this machine has the memory")
    with pytest.raises(InvalidInputError, match=r"robot 'serial1500' \(1500 dof\) .*Pinocchio's Model and Data"):
        ps.validate(chain, samples=10, quantities=["mass_matrix"])


def test_the_derivative_quantities_count_in_the_estimate():
    chain = ps.load_urdf(serial_urdf(30))
    values = memory_need(chain, 10, ["mass_matrix"])
    with_dm = memory_need(chain, 10, ["mass_matrix"], ["dM_dq"], 8)
    assert with_dm["derivatives"] == (2 + 4) * 8 * 8 * 30 ** 3          # ours and Pinocchio's, 4 transients
    assert values["derivatives"] == 0


LIMITED = r"""
import resource, sys
limit = int(sys.argv[1])
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
from phasescrew.cli import main
sys.exit(main(sys.argv[2:]))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS")
def test_validate_refuses_derivatives_that_cannot_fit_under_an_address_space_limit_in_one_line(tmp_path):
    """A 300-joint chain with 10 states: 8 derivative states of dM_dq are 1.7 GB per copy; under 3 GiB of address
    space the run is refused before any work (exit 2, one line naming the derivative samples), not a MemoryError
    traceback (exit 3) minutes later."""
    path = tmp_path / "chain300.urdf"
    path.write_text(serial_urdf(300))
    run = subprocess.run([sys.executable, "-c", LIMITED, str(3 * 2 ** 30), "validate", str(path), "--samples", "10",
                          "--out", str(tmp_path / "r")], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "PYTHONPATH": SRC, "PHASESCREW_BACKEND": "numpy"})
    assert run.returncode == 2, run.stderr[-3000:]
    assert "Traceback" not in run.stderr
    assert "derivative_samples=8" in run.stderr
    assert "the derivative quantities on their states" in run.stderr


def test_validate_ur5_and_a_5000_joint_chain_keeps_ur5s_report(tmp_path):
    """The chain is refused up front (Pinocchio's Data alone is 4 TB) as that robot's error; ur5 is validated."""
    path = tmp_path / "serial5000.urdf"
    path.write_text(serial_urdf(5000))
    out = tmp_path / "r"
    run = subprocess.run([sys.executable, "-m", "phasescrew", "validate", "ur5", str(path), "--samples", "2",
                          "--out", str(out)], capture_output=True, text=True, timeout=180,
                         env={**os.environ, "PYTHONPATH": SRC, "PHASESCREW_BACKEND": "numpy"})
    assert run.returncode == 2, (run.returncode, run.stderr[-3000:])
    index = json.loads((out / "index.json").read_text())
    assert [r["name"] for r in index["robots"]] == ["ur5"]
    assert (out / "ur5.json").is_file()
    [refused] = index["load_errors"]
    assert refused["robot"] == str(path)
    assert "Pinocchio's Model and Data" in refused["error"]


def test_derivative_samples_beyond_the_first_chunk_are_honoured_not_cut():
    chain = ps.load_robot("paper_2dof")
    c = run_comparison(chain, ps.engine, samples=30, chunk=10, derivative_samples=20,
                       quantities=["mass_matrix", "dtau_dq"])
    assert c.derivative_samples == 20
    assert c.derivatives.inputs["q"].shape == (20, 2)
    first = ps.reference.draw_states(chain, 30, 0)["q"][:20]
    assert np.array_equal(c.derivatives.inputs["q"], first)


def test_more_derivative_samples_than_samples_is_an_error_not_a_silent_cut():
    with pytest.raises(InvalidInputError, match="derivative_samples=50 is more than samples=10"):
        check_fits(ps.load_robot("paper_2dof"), ps.engine, samples=10, derivative_samples=50)
    from phasescrew.cli import main
    import io
    err = io.StringIO()
    assert main(["validate", "paper_2dof", "--samples", "10", "--derivative-samples", "50"], stdout=io.StringIO(),
                stderr=err) == 2
    assert "--derivative-samples 50 is more than --samples 10" in err.getvalue()
