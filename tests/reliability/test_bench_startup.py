"""The bench's start-up figure: the warm start and the reference imports are taken in turn, each trial's ratio
kept, and the medians are of those runs (the processes replaced by stand-ins that return known seconds)."""

from __future__ import annotations

import itertools

from phasescrew.bench import fresh


def test_latency_takes_the_runs_in_turn_and_reports_medians_and_the_median_of_per_trial_ratios(monkeypatch):
    seconds = {"warm": iter([1.0, 3.0, 2.0]), "base": iter([0.5, 1.0, 0.25]), "numba": iter([0.3, 0.1, 0.2]),
               "import": iter([0.4, 0.6, 0.5]), "noscipy": itertools.repeat(9.0)}
    order = []

    def fake_run(code, *args, env=None, timeout=0.0):
        if "warm_up()" in code:
            return "42.0"
        if "load_robot" in code:
            kind = "noscipy" if 'sys.modules["scipy"] = None' in code else "warm"
        elif "pinocchio" in code:
            kind = "base"
        elif "import phasescrew" in code:
            kind = "import"
        else:
            kind = "numba"
        order.append(kind)
        return str(next(seconds[kind]))

    monkeypatch.setattr(fresh, "_run", fake_run)
    res = fresh.latency(trials=3)
    assert order[:8] == ["warm", "base", "numba", "import"] * 2          # in turn, trial by trial
    assert res["warm_import_and_first_call_s"] == 2.0
    assert res["import_numpy_pinocchio_s"] == 0.5
    assert res["import_numba_s"] == 0.2
    assert res["import_numpy_phasescrew_s"] == 0.5
    assert res["ratio_warm_to_numpy_pinocchio"] == 4.0                  # 2.0 / 0.5, the medians' ratio
    assert res["ratio_warm_to_numpy_pinocchio_per_trial"] == 3.0        # median of 2.0, 3.0, 8.0
    assert res["cold_compile_all_kernels_s"] == 42.0
