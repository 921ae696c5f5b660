"""The bench's start-up figures: the first calls (compiled forced, and ``"auto"``) and the reference imports are
taken in turn, each trial's ratio kept, and the medians are of those runs; the cold compiles run in one process
and in worker processes (the processes replaced by stand-ins that return known seconds)."""

from __future__ import annotations

import itertools
import os
from pathlib import Path

from phasescrew.bench import fresh


def test_latency_takes_the_runs_in_turn_and_reports_medians_and_the_median_of_per_trial_ratios(monkeypatch):
    seconds = {"warm": iter([1.0, 3.0, 2.0]), "auto": iter([7.0, 0.6, 0.5, 0.4]), "base": iter([7.0, 0.5, 1.0, 0.25]),
               "numba": iter([7.0, 0.3, 0.1, 0.2]), "import": iter([0.4, 0.6, 0.5]), "noscipy": itertools.repeat(9.0)}
    order, cold = [], []

    def fake_run(code, *args, env=None, timeout=0.0):
        if "warm_up(" in code:
            cold.append(args[0])
            return {1: "42.0", 2: "25.0"}[args[0]] if len(cold) < 3 else "0.5"
        if "load_robot" in code:
            kind = "noscipy" if 'sys.modules["scipy"] = None' in code else "warm" if "compiled" in code else "auto"
            order.append(kind)
            return f"{next(seconds[kind])} {kind != 'auto'}"
        kind = "base" if "pinocchio" in code else "import" if "import phasescrew" in code else "numba"
        order.append(kind)
        return str(next(seconds[kind]))

    monkeypatch.setattr(fresh, "_run", fake_run)
    monkeypatch.setattr(fresh, "_announced", lambda env: 0.25)
    res = fresh.latency(trials=3, jobs=2)
    assert order[:3] == ["auto", "base", "numba"]                       # the untimed round that byte-compiles
    assert order[3:13] == ["warm", "auto", "base", "numba", "import"] * 2         # in turn, trial by trial
    assert res["bytecode_cached"] is True
    assert res["warm_import_and_first_call_s"] == 2.0
    assert res["import_numpy_pinocchio_s"] == 0.5
    assert res["auto_import_and_first_call_s"] == 0.5
    assert res["auto_imported_numba"] is False
    assert res["import_numba_s"] == 0.2
    assert res["import_numpy_phasescrew_s"] == 0.5
    assert res["ratio_warm_to_numpy_pinocchio"] == 4.0                  # 2.0 / 0.5, the medians' ratio
    assert res["ratio_warm_to_numpy_pinocchio_per_trial"] == 3.0        # median of 2.0, 3.0, 8.0
    assert res["ratio_auto_to_numpy_pinocchio_range"] == [0.5, 1.6]     # 0.5/1.0 .. 0.4/0.25
    assert res["cold_compile_all_kernels_s"] == 42.0
    assert res["cold_compile_all_kernels_parallel_s"] == 25.0
    assert cold[:2] == [1, 2]
    assert res["compile_message_s"] == 0.25


def test_the_childrens_environment_writes_bytecode_and_puts_this_phasescrew_first(monkeypatch):
    monkeypatch.setenv("PYTHONDONTWRITEBYTECODE", "1")
    env = fresh._env(PHASESCREW_CACHE_DIR="/nowhere")
    assert "PYTHONDONTWRITEBYTECODE" not in env and env["PHASESCREW_CACHE_DIR"] == "/nowhere"
    assert env["PYTHONPATH"].split(os.pathsep)[0] == str(Path(fresh.__file__).resolve().parents[2])
