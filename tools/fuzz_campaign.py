"""Acceptance fuzz campaign of the URDF loader (not a test: run it by hand, it takes minutes).

    python tools/fuzz_campaign.py [--mutants 10000] [--seed 0] [--jobs 2] [--json out.json]

Mutates every URDF that example-robot-data ships (and the paper's robots)
with the suite fuzzer's mutations (``phasescrew.testing.urdf_mutations``: element,
text, magnitude, non-ASCII space, codec and byte-order-mark classes; one to
three each) and checks, for every mutant:

* ``load_urdf`` (lenient and strict) returns a Chain or raises ``URDFError``,
  nothing else; strict never accepts what lenient warns about or refuses;
* no warning other than ``URDFWarning`` escapes the loader (numpy's
  ``RuntimeWarning``, ``DeprecationWarning``, ...);
* every chain loaded without a warning (and the same URDF loaded with
  ``floating_base=True``, when that loads without a warning) has, on 8 states, a finite mass
  matrix and gravity torque (2 of the states at translations and angles of
  +-``checks.MAX_LENGTH``, the largest the loader's guarantee covers), and,
  on the other 6 (4 uniform in [-pi, pi] as ``validate`` draws them, 2 in
  [-10, 10]), a symmetric mass matrix that is positive semi-definite up to
  rounding and the loader's inertia tolerance: ``lambda_min >= -(r + a)``,
  ``r = 64 dof eps ||E||_F`` the floating-point error bound of
  ``M = sum_b J_b^T N_b J_b`` (``E = |J|^T sum_b |N_b| |J|``: the world-origin
  formula loses digits far from the origin), ``a = dof sum_l tol_l``,
  ``tol_l = 1e-4 sum |principal moments| + 1e-12 mass`` the tolerance within
  which link ``l`` loads silently (it can lower an eigenvalue of ``M`` by at
  most ``dof tol_l``). How many pass with ``r`` alone, and with
  ``64 dof eps lambda_max`` alone, is reported too.

Mutant ``i`` is reproducible from ``--seed``, ``--classes`` and ``i`` alone
(``--only i`` re-runs it and prints it); ``--classes magnitude,space`` draws
from some classes only. Prints counts; exit status 1 when a
property fails.
"""

from __future__ import annotations

import argparse
import collections
import json
import multiprocessing
import random
import sys
import time
from pathlib import Path

import numpy as np

import phasescrew as ps
from phasescrew.testing.urdf_mutations import CLASSES, clean_load_problems, load_recorded, mutate, physics

def seed_texts() -> list[tuple[str, str]]:
    out = []
    for name in ps.robot_names():
        path = ps.robot_path(name)
        out.append((name, path.read_text(encoding="utf-8")))
    return out


def mutant(seeds, seed: int, i: int, log: list | None = None, classes=CLASSES):
    rng = random.Random(f"{seed}:{i}")
    name, text = seeds[rng.randrange(len(seeds))]
    return name, mutate(text, rng, classes=classes, log=log)


def run_one(args) -> dict:
    seeds, seed, i, classes = args
    applied: list = []
    name, data = mutant(seeds, seed, i, applied, classes)
    lenient, warned, foreign, t_lenient = load_recorded(data, strict=False)
    strict, _, foreign_strict, t_strict = load_recorded(data, strict=True)
    rec = {"i": i, "seed_robot": name, "classes": sorted(set(applied)), "bytes": isinstance(data, bytes), "seconds": max(t_lenient, t_strict),
           "foreign_warnings": foreign + foreign_strict, "problems": []}
    for mode, out in (("lenient", lenient), ("strict", strict)):
        if not isinstance(out, (ps.Chain, ps.URDFError)):
            rec["problems"].append(f"{mode}: foreign exception {type(out).__name__}: {out}")
        if isinstance(out, ps.URDFError) and ("\n" in str(out) or not str(out)):
            rec["problems"].append(f"{mode}: message not one line")
    if rec["foreign_warnings"]:
        rec["problems"].append("warnings escaped: " + "; ".join(sorted(set(rec["foreign_warnings"])))[:300])
    if isinstance(lenient, ps.Chain):
        rec["outcome"] = "loaded, warned" if (warned or lenient.diagnostics) else "loaded clean"
        if isinstance(strict, ps.Chain) and lenient.diagnostics:
            rec["problems"].append("strict accepted a file lenient warned about")
        if rec["outcome"] == "loaded clean" and lenient.dof > 0:
            phys = physics(lenient, data, np.random.default_rng(i))
            rec["physics"] = phys
            rec["problems"] += clean_load_problems(phys)
            free, free_warned, free_foreign, _ = load_recorded(data, strict=False, floating_base=True)
            if isinstance(free, ps.Chain) and not (free_warned or free.diagnostics):     # the same URDF on a free base
                rec["problems"] += [f"free base: {p}" for p in clean_load_problems(
                    physics(free, data, np.random.default_rng(i + 1)))]
            elif not isinstance(free, (ps.Chain, ps.URDFError)) or free_foreign:
                rec["problems"].append(f"free base: {type(free).__name__}: {free}; {free_foreign}")
    elif isinstance(lenient, ps.URDFError):
        rec["outcome"] = "URDFError"
        rec["kind"] = type(lenient).__name__
        if isinstance(strict, ps.Chain):
            rec["problems"].append("strict accepted what lenient refused")
    else:
        rec["outcome"] = "foreign exception"
    return rec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mutants", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", default=None, help="write every record with a problem and the counts here")
    ap.add_argument("--only", type=int, default=None, help="run mutant I alone and print it")
    ap.add_argument("--classes", default=",".join(CLASSES), help="mutation classes to draw from (comma-separated)")
    args = ap.parse_args(argv)
    seeds = seed_texts()
    classes = tuple(args.classes.split(","))
    if not set(classes) <= set(CLASSES):
        ap.error(f"--classes: choose among {', '.join(CLASSES)}")
    if args.only is not None:
        name, data = mutant(seeds, args.seed, args.only, classes=classes)
        print(f"seed robot {name}; mutant {args.only}:")
        print(data if isinstance(data, str) else repr(data[:2000]))
        print(json.dumps(run_one((seeds, args.seed, args.only, classes)), indent=1, default=str))
        return 0
    t0 = time.perf_counter()
    tasks = [(seeds, args.seed, i, classes) for i in range(args.mutants)]
    if args.jobs > 1:
        with multiprocessing.get_context("fork").Pool(args.jobs) as pool:
            records = list(pool.imap_unordered(run_one, tasks, chunksize=20))
    else:
        records = [run_one(t) for t in tasks]
    wall = time.perf_counter() - t0
    outcomes = collections.Counter(r["outcome"] for r in records)
    kinds = collections.Counter(r.get("kind") for r in records if r["outcome"] == "URDFError")
    bad = [r for r in records if r["problems"]]
    phys = [r["physics"] for r in records if "physics" in r]
    summary = {
        "mutants": len(records), "seed": args.seed, "seed_files": len(seeds), "classes": list(classes),
        "as_bytes": sum(r["bytes"] for r in records), "outcomes": dict(outcomes), "urdf_error_kinds": dict(kinds),
        "clean_chains_checked": len(phys),
        "psd_within_64_dof_eps_of_lambda_max": sum(p.get("psd_relative", False) for p in phys),
        "psd_within_the_rounding_bound_alone": sum(p.get("psd_rounding", False) for p in phys),
        "psd_within_rounding_and_inertia_tolerance": sum(p.get("psd", False) for p in phys),
        "worst_min_rel_eigenvalue": min((p.get("min_rel_eig", 0.0) for p in phys), default=None),
        "worst_asymmetry": max((p.get("asymmetry", 0.0) for p in phys), default=None),
        "outcomes_by_class (a mutant counts once for each class it received)": {
            c: dict(collections.Counter(r["outcome"] for r in records if c in r["classes"]))
            for c in (*classes, "byte")},
        "max_seconds_per_load": max(r["seconds"] for r in records), "wall_seconds": wall,
        "mutants_with_problems": len(bad),
        "problems": collections.Counter(p.split(":")[0] for r in bad for p in r["problems"]),
    }
    print(json.dumps(summary, indent=1, default=str))
    for r in bad[:20]:
        print(f"mutant {r['i']} ({r['seed_robot']}): {'; '.join(r['problems'])[:400]}")
    if args.json:
        Path(args.json).write_text(json.dumps({"summary": summary, "problems": bad}, indent=1, default=str))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
