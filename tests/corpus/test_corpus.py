"""The importer-bug corpus: its files regenerate, Pinocchio's values pass, phasescrew's engine passes every entry,
and every entry is failed by the buggy reading it captures (phasescrew's engine on the misread file) and by
each peer seen doing it, at the version pinned in .ci/constraints.txt."""

from __future__ import annotations

import importlib
import importlib.metadata
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from phasescrew import corpus

ROOT = Path(__file__).resolve().parents[2]
PEER_PACKAGES = {"urdf2casadi": "urdf2casadi", "adam": "adam-robotics", "pybullet": "pybullet", "dart": "dartpy",
                 "rtb": "roboticstoolbox-python", "mujoco": "mujoco"}
SEEN = [(e.name, peer, version) for e in corpus.ENTRIES for peer, version, _ in e.seen_in if peer is not None]
MISREAD = [e.name for e in corpus.ENTRIES if e.misreading or e.floating_base]


@pytest.fixture(scope="module", autouse=True)
def scratch(tmp_path_factory):
    import os
    here = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("corpus-scratch"))      # peers write files into the working folder
    yield
    os.chdir(here)


def test_at_least_twelve_entries_each_saying_what_it_catches():
    assert len(corpus.ENTRIES) >= 12
    assert len({e.name for e in corpus.ENTRIES}) == len(corpus.ENTRIES)
    for e in corpus.ENTRIES:
        assert len(e.catches) > 30, e.name
        assert e.seen_in, e.name
        assert corpus.urdf_text(e).lstrip().startswith("<?xml")


def test_every_entry_has_a_buggy_reading_or_a_peer_that_fails_it():
    for e in corpus.ENTRIES:
        assert e.name in MISREAD or any(n == e.name for n, _, _ in SEEN), e.name


@pytest.mark.parametrize("name", [e.name for e in corpus.ENTRIES])
def test_frozen_values_regenerate_from_pinocchio(name):
    doc, now = corpus.frozen(name), corpus.reference_values(name)
    for k in ("q", "v", "a"):
        assert np.array_equal(doc["states"][k], now["states"][k]), k
    for k in corpus.QUANTITIES:
        assert np.allclose(doc["values"][k], now["values"][k], rtol=1e-12, atol=1e-14), k


def test_make_corpus_check_agrees_with_the_committed_files():
    run = subprocess.run([sys.executable, "-m", "phasescrew.corpus", "--check"], capture_output=True,
                         text=True, env={"PYTHONPATH": str(ROOT / "src"), "PATH": ""})
    assert run.returncode == 0, run.stderr


def test_phasescrew_engine_passes_every_entry():
    results = corpus.check()
    assert [r.entry for r in results] == [e.name for e in corpus.ENTRIES]
    assert all(r.passed for r in results), [str(r) for r in results if not r.passed]


@pytest.mark.parametrize("name", MISREAD)
def test_the_buggy_reading_fails_its_entry(name):
    result, = corpus.check(corpus.misreading(name), [name])
    assert result.caught, str(result)


def test_a_floating_base_by_default_is_an_error_naming_the_shape():
    result, = corpus.check(corpus.misreading("floating_base_by_default"), ["floating_base_by_default"])
    assert result.status == "error"
    assert "(3, 8, 8)" in result.quantities["mass_matrix"][2]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "peer", "version"), SEEN, ids=[f"{n}-{p}" for n, p, _ in SEEN])
def test_the_peer_seen_doing_it_fails_its_entry(name, peer, version):
    try:
        installed = importlib.metadata.version(PEER_PACKAGES[peer])
    except importlib.metadata.PackageNotFoundError:
        pytest.skip(f"{PEER_PACKAGES[peer]} is not installed")
    if installed != version:
        pytest.skip(f"a fact about {peer} {version}; installed: {installed}")
    module = importlib.import_module(f"phasescrew.peers.{peer}")
    result, = corpus.check(module, [name])
    assert result.caught, str(result)


def test_dart_with_its_loader_defaults_floats_the_arm():
    dart = pytest.importorskip("dartpy")

    class DartDefaults:                       # DartLoader as it comes: no option set
        def __init__(self, chain):
            self.sk = dart.utils.DartLoader().parseSkeletonString(chain.urdf_text, "")

        def mass_matrix(self, chain, q):
            out = []
            for qb in q:
                x = np.zeros(self.sk.getNumDofs())
                x[-len(qb):] = qb
                self.sk.setPositions(x)
                out.append(np.asarray(self.sk.getMassMatrix()))
            return np.array(out)
    result, = corpus.check(DartDefaults, ["floating_base_by_default"])
    assert result.status == "error"
    assert "(3, 8, 8)" in result.quantities["mass_matrix"][2]


def test_cli_corpus_writes_the_results(tmp_path):
    from phasescrew.cli import main
    code = main(["conformance", "--corpus", "--peers", "phasescrew", "--no-isolate", "--out", str(tmp_path)])
    assert code == 0
    doc = json.loads((tmp_path / "corpus.json").read_text())
    assert doc["format"] == corpus.FORMAT
    assert len(doc["results"]["phasescrew"]) == len(corpus.ENTRIES)
    assert all(r["status"] == "passed" for r in doc["results"]["phasescrew"])


def test_cli_corpus_refuses_robots(tmp_path, capsys):
    from phasescrew.cli import main
    assert main(["conformance", "ur5", "--corpus", "--out", str(tmp_path)]) == 2
