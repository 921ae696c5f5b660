"""The frames and the centroidal momentum against Pinocchio on every robot (not a test: it takes minutes).

    python tools/frames_sweep.py [--samples 12] [--trees 40] [--json out.json] [ROBOT ...]

Every example-robot-data robot (and the paper's) that Pinocchio loads, on a fixed base, on a free base
(``floating_base=True``) and, for the robots with ``<mimic>`` tags, with the mimic joints coupled; then
``--trees`` random trees (:func:`phasescrew.model.random_urdf.random_urdf`, every joint type, seeded ``0 ..``)
on every link. Each is one :func:`phasescrew.validate` of phasescrew's engine restricted to the frame-level
and centroidal quantities (every frame of the robot: all its links; ``--frames default`` for the root and the
leaves), ``samples`` states (the free bases' odd ones 10 m to 1 km away). Printed: per robot and model the
worst quantity and its error, the poses' largest rotation error; at the end the worst over all, and the
robots over 1e-9 (or 1e-12 rad). Exit 1 when one is. The slow test ``tests/engine/test_frames_sweep.py`` runs
it on every robot.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings

import numpy as np

import phasescrew as ps
from phasescrew.model.random_urdf import JOINT_TYPES, MULTI_DOF_TYPES, NumpyDraw, random_urdf
from phasescrew.reference.quantities import CENTROIDAL_NAMES, FRAME_NAMES

NAMES = FRAME_NAMES + CENTROIDAL_NAMES
TOLERANCE = 1e-9
ROTATION = 1e-12


def check(chain, samples: int, frames="all") -> dict:
    """One model: ``{"worst", "error", "rotation", "skipped", "failed"}`` of the engine against Pinocchio."""
    chosen = list(chain.frame_names) if frames == "all" else None
    r = ps.validate(chain, quantities=NAMES, samples=samples, seed=1, diagnose=False, frames=chosen)
    compared = {k: q for k, q in r.quantities.items() if k in NAMES and q.status.value != "skipped"}
    worst = max(compared, key=lambda k: compared[k].max_rel_error) if compared else None
    rotation = r.quantities["frame_poses"].max_rotation_error if "frame_poses" in compared else 0.0
    return {"worst": worst, "error": compared[worst].max_rel_error if worst else 0.0, "rotation": rotation,
            "failed": [k for k, q in compared.items() if q.status.value != "passed"],
            "skipped": sorted({q.reason for k, q in r.quantities.items() if k in NAMES and k not in compared})}


def models(robots):
    """``(label, chain)`` of every robot on its bases and mimic model (those Pinocchio and phasescrew load)."""
    for name in robots:
        for label, kw in (("fixed", {}), ("free", {"floating_base": True}), ("mimic", {"mimic": True})):
            if label == "mimic" and "<mimic" not in ps.robot_path(name).read_text(errors="replace"):
                continue
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    chain = ps.load_robot(name, **kw)
            except ps.PhasescrewError as exc:
                yield f"{name} [{label}]", exc
                continue
            if chain.dof == 0:
                continue
            yield f"{name} [{label}]", chain


def trees(count: int):
    for seed in range(count):
        draw = NumpyDraw(np.random.default_rng(seed))
        free = bool(seed % 2)
        text = random_urdf(draw, 2 + seed % 7, joint_types=JOINT_TYPES + MULTI_DOF_TYPES, massless=0.3, massive_root=free,
                           name=f"tree{seed}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield f"random tree {seed} [{'free' if free else 'fixed'}]", ps.load_urdf(text, floating_base=free)


def run(robots, samples: int, n_trees: int, frames="all", out=sys.stdout) -> dict:
    """Every model's result, printed as it goes: ``{label: result or the loader's error}``."""
    results: dict = {}
    t0 = time.perf_counter()
    for label, chain in list(models(robots)) + list(trees(n_trees)):
        if isinstance(chain, Exception):
            results[label] = {"error": " ".join(str(chain).split())}
            continue
        if not float(np.sum(chain.masses)) > 0:
            continue
        try:
            res = check(chain, samples, frames)
        except ps.errors.PinocchioError:            # Pinocchio (urdfdom) refuses the file: nothing to compare
            continue
        results[label] = res
        flag = "" if not res["failed"] and res["rotation"] <= ROTATION else "  <-- OVER"
        print(f"{label:55s} {res['worst'] or '-':45s} {res['error']:.1e}  rotation {res['rotation']:.1e}{flag}",
              file=out)
    done = [r for r in results.values() if "worst" in r]
    worst = max(done, key=lambda r: r["error"]) if done else None
    over = [k for k, r in results.items() if "worst" in r and (r["failed"] or r["rotation"] > ROTATION)]
    print(f"{len(done)} models in {time.perf_counter() - t0:.0f} s; worst {worst['worst'] if worst else '-'} "
          f"{worst['error'] if worst else 0:.2e}, rotations at most "
          f"{max((r['rotation'] for r in done), default=0):.1e} rad; over the tolerance: {over or 'none'}", file=out)
    return results


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("robots", nargs="*")
    p.add_argument("--samples", type=int, default=12)
    p.add_argument("--trees", type=int, default=40)
    p.add_argument("--frames", choices=("all", "default"), default="all")
    p.add_argument("--json", default=None)
    args = p.parse_args(argv)
    robots = args.robots or list(ps.robot_names())
    results = run(robots, args.samples, args.trees, args.frames)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    return int(any("worst" in r and (r["failed"] or r["rotation"] > ROTATION) for r in results.values()))


if __name__ == "__main__":
    sys.exit(main())
