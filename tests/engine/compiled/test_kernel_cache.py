"""The kernel cache phasescrew owns (engine/compiled/_diskcache.py): checksums verified before numba reads a file,
damaged functions discarded and compiled again with one warning, a self-test that turns a wrong kernel into a
clear error naming the folder, and first compiles by several processes at once."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import phasescrew
from phasescrew.engine.compiled import _diskcache, _runtime, _selftest, api
from phasescrew.engine.compiled._diskcache import KernelCache, function_of

SRC = str(Path(phasescrew.__file__).resolve().parents[1])


# --------------------------------------------------------------------------- the manifest (no numba)

def _fake_cache(tmp_path) -> KernelCache:
    cache = KernelCache(tmp_path / "kernels-x")
    sub = cache.folder / "compiled_abc"
    sub.mkdir()
    rng = np.random.default_rng(7)
    for fn in ("kernels.gravity_kernel-56.py311", "_passes.kinematics-23.py311"):
        (sub / f"{fn}.nbi").write_bytes(rng.bytes(300))
        (sub / f"{fn}.1.nbc").write_bytes(rng.bytes(5000))
        (sub / f"{fn}.2.nbc").write_bytes(rng.bytes(4000))
    with cache.locked():
        cache.record()
    return cache


def _flip(path: Path, seed: int) -> None:
    data = bytearray(path.read_bytes())
    rng = np.random.default_rng(seed)
    i = int(rng.integers(len(data)))
    data[i] ^= 1 << int(rng.integers(8))
    path.write_bytes(bytes(data))


FAULTS = ["truncated", "garbage", "empty", *[f"bitflip-{seed}" for seed in range(8)]]


def _damage(path: Path, fault: str) -> None:
    if fault == "truncated":
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 3])
    elif fault == "garbage":
        path.write_bytes(np.random.default_rng(99).bytes(path.stat().st_size))
    elif fault == "empty":
        path.write_bytes(b"")
    else:
        _flip(path, int(fault.split("-")[1]))


def test_cache_file_names_group_a_functions_index_with_its_object_code():
    assert function_of("d/kernels.mass_kernel-73.py311.nbi") == "d/kernels.mass_kernel-73.py311"
    assert function_of("d/kernels.mass_kernel-73.py311.12.nbc") == "d/kernels.mass_kernel-73.py311"
    assert function_of("stray.bin") == "stray.bin"


@pytest.mark.parametrize("fault", FAULTS)
def test_a_damaged_cache_file_discards_its_function_and_keeps_the_others(tmp_path, fault):
    cache = _fake_cache(tmp_path)
    victim = cache.folder / "compiled_abc" / "kernels.gravity_kernel-56.py311.1.nbc"
    _damage(victim, fault)
    with cache.locked():
        gone = cache.verify()
    assert sorted(gone) == sorted(f"compiled_abc/kernels.gravity_kernel-56.py311{s}" for s in (".nbi", ".1.nbc",
                                                                                              ".2.nbc"))
    left = cache.files()
    assert len(left) == 3
    assert all("kinematics" in rel for rel in left)
    assert sorted(cache.read_manifest()) == left
    with cache.locked():
        assert cache.verify() == []                      # what is left is consistent


def test_unrecorded_and_missing_files_are_discarded_with_their_function(tmp_path):
    cache = _fake_cache(tmp_path)
    (cache.folder / "compiled_abc" / "kernels.new_kernel-9.py311.nbi").write_bytes(b"written, never recorded")
    os.unlink(cache.folder / "compiled_abc" / "_passes.kinematics-23.py311.2.nbc")
    with cache.locked():
        gone = cache.verify()
    assert {function_of(rel) for rel in gone} == {"compiled_abc/kernels.new_kernel-9.py311",
                                                 "compiled_abc/_passes.kinematics-23.py311"}
    assert all("gravity" in rel for rel in cache.files())


def test_an_unreadable_manifest_discards_everything(tmp_path):
    cache = _fake_cache(tmp_path)
    cache.manifest_path.write_text("{not json")
    with cache.locked():
        assert len(cache.verify()) == 6
    assert cache.files() == []


def test_record_rechecksums_files_this_process_rewrote(tmp_path):
    cache = _fake_cache(tmp_path)
    before = cache.snapshot()
    index = cache.folder / "compiled_abc" / "kernels.gravity_kernel-56.py311.nbi"
    index.write_bytes(b"a longer index with a second overload")   # as numba does when it adds a signature
    with cache.locked():
        cache.record(before)
        assert cache.verify() == []
    assert json.loads(cache.manifest_path.read_text())["format"] == 1


def test_the_cache_folder_names_version_interpreter_numba_llvmlite_and_source_fingerprint(monkeypatch, tmp_path):
    monkeypatch.setenv("PHASESCREW_CACHE_DIR", str(tmp_path))
    folder = _diskcache.cache_folder()
    assert folder.parent == tmp_path
    name = folder.name
    from importlib.metadata import version
    for part in (phasescrew.__version__, f"py{sys.version_info[0]}.{sys.version_info[1]}",
                 f"numba{version('numba')}", f"llvmlite{version('llvmlite')}", _diskcache.source_fingerprint()[:16]):
        assert part in name


def test_an_unwritable_cache_root_is_a_phasescrew_error_naming_it(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(phasescrew.PhasescrewError, match="PHASESCREW_CACHE_DIR"):
        KernelCache(blocker / "kernels")


# --------------------------------------------------------------------------- the self-test's stored values

def test_the_self_tests_stored_values_are_the_numpy_engines():
    import phasescrew.engine as engine
    from phasescrew.engine.compiled._selftest_values import EXPECTED
    names = [item for family in _selftest.SELF_TESTS.values() for item in family]
    with engine.use_backend("numpy"):
        values = _selftest.compute(engine, names, keywords=False)
    assert set(values) == set(EXPECTED)
    for name, value in values.items():
        np.testing.assert_allclose(value.ravel(), EXPECTED[name], rtol=1e-12, atol=1e-12, err_msg=name)


def test_every_kernel_has_a_self_test_and_passes_it():
    module = _runtime.kernels()
    assert {k.__name__ for k in module.KERNELS} == set(_selftest.SELF_TESTS)
    for k in module.KERNELS:
        assert _selftest.mismatches(k.__name__, api) == []


def test_the_self_test_chain_has_every_joint_type_and_a_branch():
    chain = _selftest.selftest_chain()
    assert set(chain.joint_types) == {"floating", "revolute", "prismatic", "planar"}
    assert len(set(chain.parents)) < chain.n_joints          # two children of one link


# --------------------------------------------------------------------------- real processes, real cache files

CHILD = r"""
import json, sys, warnings
import numpy as np
import phasescrew as ps
from phasescrew.engine.compiled import api, _runtime
warnings.simplefilter("always")
chain = ps.load_robot("ur5")
rng = np.random.default_rng(3)
q = rng.uniform(-3, 3, (4, chain.nq)); v = rng.normal(size=(4, chain.nv)); a = rng.normal(size=(4, chain.nv))
names = sys.argv[1].split(",")
args = {"gravity_torque": (q,), "inverse_dynamics": (q, v, a), "mass_matrix": (q,), "coriolis_matrix": (q, v),
        "kinetic_energy": (q, v), "hamiltonian": (q, v), "forward_dynamics": (q, v, a), "space_jacobian": (q,)}
off = {}
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    for name in names:
        got = getattr(api, name)(chain, *args[name])
        want = getattr(ps, name)(chain, *args[name], backend="numpy")
        off[name] = float(np.max(np.abs(got - want)) / max(1.0, float(np.max(np.abs(want)))))
print(json.dumps({"off": off, "warnings": [str(w.message) for w in caught if "kernel cache" in str(w.message)],
                  "folder": str(_runtime.cache_folder())}))
"""


def _child(cache_root, names, extra_env=None, code=CHILD):
    env = {**os.environ, "PYTHONPATH": SRC, "PHASESCREW_CACHE_DIR": str(cache_root), **(extra_env or {})}
    return subprocess.run([sys.executable, "-c", code, ",".join(names)], env=env, capture_output=True, text=True,
                          timeout=600)


def _warm_copy(tmp_path) -> Path:
    """A copy of this session's (warm) kernel cache under a new root; returns the copy's kernel folder."""
    _runtime.kernels()
    source = _runtime.cache_folder()
    target = tmp_path / "root" / source.name
    shutil.copytree(source, target, ignore=shutil.ignore_patterns(".lock"))
    return target


def _file(folder: Path, function: str, suffix: str) -> Path:
    hits = [p for p in folder.rglob(f"*{function}-*{suffix}")]
    assert hits, f"no cache file for {function} in {folder}"
    return sorted(hits)[0]


def test_damaged_cache_files_are_recompiled_with_one_warning_and_repaired(tmp_path):
    """Truncated, garbage and bit-flipped files: correct numbers after a recompile, then a clean cache."""
    folder = _warm_copy(tmp_path)
    _damage(_file(folder, "kernels.gravity_kernel", ".1.nbc"), "bitflip-0")
    _damage(_file(folder, "kernels.gravity_kernel", ".nbi"), "truncated")
    _damage(_file(folder, "kernels.mass_kernel", ".1.nbc"), "bitflip-1")
    _damage(_file(folder, "_passes.rnea_pass", ".1.nbc"), "garbage")
    names = ["gravity_torque", "mass_matrix", "inverse_dynamics"]
    first = _child(folder.parent, names)
    assert first.returncode == 0, first.stderr[-3000:]
    out = json.loads(first.stdout)
    assert all(off < 1e-12 for off in out["off"].values()), out
    assert len(out["warnings"]) == 1
    assert "discarded" in out["warnings"][0]
    assert str(folder) in out["warnings"][0]
    second = _child(folder.parent, names)
    assert second.returncode == 0, second.stderr[-3000:]
    out2 = json.loads(second.stdout)
    assert out2["warnings"] == []
    assert out2["off"] == out["off"]


SELFTEST_FAILS = r"""
import sys
import numpy as np
import phasescrew as ps
from phasescrew.engine.compiled import _selftest_values
_selftest_values.EXPECTED["gravity_torque"] = [x * 1.001 for x in _selftest_values.EXPECTED["gravity_torque"]]
chain = ps.load_robot("ur5")
try:
    ps.gravity_torque(chain, np.zeros((1, chain.nq)), backend="compiled")
except ps.PhasescrewError as exc:
    print("ERROR", exc)
else:
    print("NO ERROR")
"""


def test_a_kernel_failing_its_self_test_is_a_clear_error_naming_the_folder_and_empties_it(tmp_path):
    folder = _warm_copy(tmp_path)
    run = _child(folder.parent, [], code=SELFTEST_FAILS)
    assert run.returncode == 0, run.stderr[-3000:]
    assert run.stdout.startswith("ERROR")
    assert "self-test" in run.stdout
    assert str(folder) in run.stdout
    assert "gravity_torque" in run.stdout
    assert KernelCache(folder).files() == []
    assert KernelCache(folder).read_manifest() == {}


@pytest.mark.slow
def test_processes_compiling_at_once_share_one_consistent_cache(tmp_path):
    """Three processes start on a cache without the gravity kernel: each gets the right numbers, the cache
    ends complete and recorded, a fourth process finds nothing to discard."""
    folder = _warm_copy(tmp_path)
    KernelCache(folder).discard_functions({function_of(_file(folder, "kernels.gravity_kernel", ".nbi")
                                                       .relative_to(folder).as_posix())})
    env = {**os.environ, "PYTHONPATH": SRC, "PHASESCREW_CACHE_DIR": str(folder.parent)}
    procs = [subprocess.Popen([sys.executable, "-c", CHILD, "gravity_torque"], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(3)]
    outs = [p.communicate(timeout=600) for p in procs]
    for p, (stdout, stderr) in zip(procs, outs):
        assert p.returncode == 0, stderr[-3000:]
        out = json.loads(stdout)
        assert out["off"]["gravity_torque"] < 1e-12
        assert out["warnings"] == []
    after = _child(folder.parent, ["gravity_torque"])
    assert after.returncode == 0
    assert json.loads(after.stdout)["warnings"] == []
    cache = KernelCache(folder)
    assert sorted(cache.read_manifest()) == cache.files()


KERNEL_OF = {"gravity_torque": "gravity_kernel", "inverse_dynamics": "rnea_kernel", "mass_matrix": "mass_kernel",
             "coriolis_matrix": "coriolis_kernel", "kinetic_energy": "lagrangian_kernel",
             "hamiltonian": "hamiltonian_kernel", "forward_dynamics": "forward_dynamics_kernel",
             "space_jacobian": "screws_kernel"}


@pytest.mark.slow
def test_every_kernel_damaged_with_six_bit_flip_seeds_a_truncation_and_garbage_gives_the_numpy_numbers(tmp_path):
    """Each kernel's object code damaged differently (bit flips with seeds 2-7, a truncation, garbage): one
    process recompiles them all with one warning and agrees with the numpy backend; the next finds a clean cache."""
    folder = _warm_copy(tmp_path)
    faults = [f"bitflip-{seed}" for seed in range(2, 8)] + ["truncated", "garbage"]
    for (_quantity, kernel), fault in zip(KERNEL_OF.items(), faults):
        _damage(_file(folder, f"kernels.{kernel}", ".1.nbc"), fault)
    names = list(KERNEL_OF)
    first = _child(folder.parent, names)
    assert first.returncode == 0, first.stderr[-3000:]
    out = json.loads(first.stdout)
    assert all(off < 1e-10 for off in out["off"].values()), out
    assert len(out["warnings"]) == 1
    assert "discarded 16 damaged" in out["warnings"][0]
    second = _child(folder.parent, names)
    assert second.returncode == 0
    assert json.loads(second.stdout)["warnings"] == []
