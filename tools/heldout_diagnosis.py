"""Held-out evaluation of the diagnosis: robots it was not tuned on, through the real peers.

Two corpora, neither from example-robot-data:

* **random**: seeded random trees of the one generator
  (:mod:`phasescrew.model.random_urdf`, 4 revolute joints) in which one link's
  inertia is made doubtful -- principal moments breaking the triangle
  inequality, or mass 0 with the inertia kept -- on a fixed and a free base,
  each with its clean twin (the same tree untouched). A failing row whose
  clean twin passes fails because of the injection: its true cause is the
  doctored link, and an explanation names it when its top hypothesis is an
  inertia repair whose target is that link;
* **shipped**: URDFs the installed peer packages ship (pybullet_data,
  pydrake's examples, rtbdata, mujoco's testdata), fixed base, each peer
  isolated in a child process. Their true causes are not known here: the
  figures are the fraction of failing rows explained, and the top causes.

Writes a small JSON summary (default ``reports/diagnosis/heldout.json``) and
prints one line per peer. Run from the repository root::

    PYTHONPATH=src python tools/heldout_diagnosis.py --trees 4 --samples 16
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import re
import sys
import tempfile
import time
import warnings
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

import phasescrew as ps
from phasescrew.diagnosis import REGISTRY
from phasescrew.model.random_urdf import NumpyDraw, random_urdf

REPAIRS = {k for k, h in REGISTRY.items() if h.inertia_repair}
RANDOM_PEERS = ("pybullet", "drake", "mujoco", "idyntree", "adam")
SHIPPED_PEERS = ("pybullet", "drake", "mujoco", "idyntree", "adam", "rtb", "urdf2casadi")
QUANTITIES = ("mass_matrix", "gravity_torque", "inverse_dynamics", "bias_force", "forward_dynamics")

#: (package, path inside it): robots with moving joints that the packages ship.
SHIPPED = (
    ("pybullet_data", "kuka_iiwa/model.urdf"), ("pybullet_data", "franka_panda/panda.urdf"),
    ("pybullet_data", "xarm/xarm6_robot.urdf"), ("pybullet_data", "laikago/laikago.urdf"),
    ("pybullet_data", "a1/a1.urdf"), ("pybullet_data", "aliengo/aliengo.urdf"),
    ("pybullet_data", "quadruped/minitaur.urdf"), ("pybullet_data", "racecar/racecar.urdf"),
    ("pybullet_data", "husky/husky.urdf"), ("pybullet_data", "r2d2.urdf"), ("pybullet_data", "cartpole.urdf"),
    ("pybullet_data", "pendulum5.urdf"), ("pybullet_data", "biped/biped2d_pybullet.urdf"),
    ("pybullet_data", "TwoJointRobot_wo_fixedJoints.urdf"),
    ("pydrake", "share/drake/examples/acrobot/Acrobot.urdf"),
    ("pydrake", "share/drake/examples/pendulum/Pendulum.urdf"),
    ("rtbdata", "xacro/unimation_puma560_description/urdf/puma560_robot.urdf"),
    ("rtbdata", "xacro/lynxmotion_al5d_description/urdf/al5d_robot.urdf"),
    ("rtbdata", "xacro/kuka_description/kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.urdf"),
    ("rtbdata", "xacro/abb_irb140_description/urdf/irb140.urdf"),
    ("mujoco", "testdata/model.urdf"),
)


def doubtful_tree(seed: int, kind: str, free: bool) -> tuple[str, str, str]:
    """``(doubtful urdf, clean urdf, link)``: a random 4-joint tree and the same with ``link`` doctored."""
    rng = np.random.default_rng(1000 + seed)
    clean = random_urdf(NumpyDraw(rng), 4, serial=False, joint_types=("revolute",), massive_root=free,
                        name=f"heldout_{seed}")
    link = f"link{int(rng.integers(0 if free else 1, 5))}"
    root = ET.fromstring(clean)
    el = next(e for e in root if e.tag == "link" and e.get("name") == link)
    if kind == "triangle":
        el.find("inertial/inertia").attrib.update(ixx="0.01", iyy="0.3", izz="0.02", ixy="0", ixz="0", iyz="0")
    else:
        el.find("inertial/mass").set("value", "0")
    return ET.tostring(root, encoding="unicode"), clean, link


def _adapter(peer: str):
    import importlib
    module = importlib.import_module(f"phasescrew.peers.{peer}")
    module.peer_version()
    return module


def _rows(report) -> dict:
    return {k: e for k, e in report.quantities.items() if e.status.value in ("passed", "failed")}


def _names(target) -> set:
    return set(target) if isinstance(target, list) else ({target} if target else set())


def random_part(trees: int, samples: int, peers) -> dict:
    stats = {p: collections.Counter() for p in peers}
    examples = collections.defaultdict(list)
    for seed in range(trees):
        for kind in ("triangle", "massless"):
            for free in (False, True):
                text, clean, link = doubtful_tree(seed, kind, free)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    chain, twin = ps.load_urdf(text, floating_base=free), ps.load_urdf(clean, floating_base=free)
                for peer in peers:
                    module = _adapter(peer)
                    try:
                        with warnings.catch_warnings():
                            warnings.simplefilter("ignore")
                            base = _rows(ps.validate(twin, implementation=module, samples=samples, quantities=QUANTITIES,
                                                     diagnose=False))
                            rows = _rows(ps.validate(chain, implementation=module, samples=samples,
                                                     quantities=QUANTITIES))
                    except Exception as exc:  # noqa: BLE001 - a peer that refuses the file: counted, said
                        stats[peer]["refused"] += 1
                        examples[peer].append(f"{kind} {'free' if free else 'fixed'} seed {seed}: "
                                              f"{type(exc).__name__}: {str(exc)[:120]}")
                        continue
                    stats[peer]["robots"] += 1
                    for q, e in rows.items():
                        if e.status.value != "failed":
                            continue
                        top = e.diagnosis[0]
                        stats[peer]["failing"] += 1
                        stats[peer]["explained"] += bool(top["explains"])
                        if base.get(q) is not None and base[q].status.value == "passed":
                            stats[peer]["injected"] += 1
                            right = top["explains"] and top["hypothesis"] in REPAIRS and _names(top["target"]) == {link}
                            stats[peer]["right_cause"] += bool(right)
                            if q == "mass_matrix":
                                stats[peer]["mass_matrix_injected"] += 1
                                stats[peer]["mass_matrix_right"] += bool(right)
                            if not right and len(examples[peer]) < 6:
                                examples[peer].append(f"{kind} {'free' if free else 'fixed'} seed {seed} {q}: "
                                                      f"{top['hypothesis']} {top['target']} ({link} doctored)")
                        else:
                            stats[peer]["other_cause"] += 1
    return {"trees": trees, "samples": samples, "robots_per_tree": 4,
            "per_peer": {p: dict(stats[p]) for p in peers}, "not_right": dict(examples)}


def _locate(package: str, rel: str) -> Path | None:
    import importlib.util
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(next(iter(spec.submodule_search_locations))) / rel
    return path if path.is_file() else None


def shipped_part(samples: int, peers, timeout: float) -> dict:
    stats = {p: collections.Counter() for p in peers}
    causes = {p: collections.Counter() for p in peers}
    robots, skipped, failing, refusals = [], {}, [], {}
    for package, rel in SHIPPED:
        path = _locate(package, rel)
        name = f"{package}/{rel}"
        if path is None:
            skipped[name] = "not installed"
            continue
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                chain = ps.load_urdf(str(path))
        except Exception as exc:  # noqa: BLE001 - a file phasescrew refuses is not in the corpus (said)
            skipped[name] = f"{type(exc).__name__}: {' '.join(str(exc).split())[:160]}"
            continue
        if chain.dof == 0:
            skipped[name] = "no moving joint"
            continue
        robots.append({"file": name, "dof": chain.dof, "loader_warnings": len(chain.diagnostics)})
        for peer in peers:
            try:
                module = _adapter(peer)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    report = ps.validate(chain, implementation=module, samples=samples, quantities=QUANTITIES,
                                         isolate=True, timeout=timeout)
            except Exception as exc:  # noqa: BLE001 - counted as refused, with the peer's reason
                stats[peer]["refused"] += 1
                refusals[f"{peer} {name}"] = " ".join(str(exc).split())[-160:]
                continue
            rows = _rows(report)
            if not rows:
                stats[peer]["skipped_or_error"] += 1
                continue
            stats[peer]["robots"] += 1
            for q, e in rows.items():
                if e.status.value == "failed":
                    top = e.diagnosis[0] if e.diagnosis else {"hypothesis": "none", "explains": False, "target": None}
                    stats[peer]["failing"] += 1
                    stats[peer]["explained"] += bool(top["explains"])
                    causes[peer][top["hypothesis"]] += 1
                    failing.append({"file": name, "peer": peer, "quantity": q, "hypothesis": top["hypothesis"],
                                    "target": top["target"], "explains": bool(top["explains"]),
                                    "max_rel_error": float(e.max_rel_error)})
    return {"samples": samples, "robots": robots, "skipped": skipped, "refused": refusals, "failing_rows": failing,
            "per_peer": {p: dict(stats[p]) for p in peers}, "top_causes": {p: dict(causes[p]) for p in peers}}


#: A file of an installed package, as the summary names it: its path below site-packages (no machine path).
_MACHINE_PATH = re.compile(r"(?:/[^\s\"':]*)?/(?:site|dist)-packages/")


def _portable(doc):
    """``doc`` with every machine path of an installed package's file cut to the path below site-packages."""
    return json.loads(_MACHINE_PATH.sub("", json.dumps(doc)))


def _write(path: Path, doc: dict) -> None:
    doc = _portable(doc)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".heldout-", suffix=".json")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=1, sort_keys=True)
        f.write("\n")
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trees", type=int, default=4, help="random trees per (kind, base) (default 4)")
    parser.add_argument("--samples", type=int, default=16, help="random states per robot (default 16)")
    parser.add_argument("--no-shipped", dest="shipped", action="store_false", help="only the random part")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per isolated shipped run")
    parser.add_argument("--out", default="reports/diagnosis/heldout.json")
    args = parser.parse_args(argv)
    out = Path(args.out).absolute()
    t0 = time.perf_counter()
    here = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="heldout-") as scratch:
        os.chdir(scratch)                   # peers write into the working folder (CasADi's JIT, MuJoCo's log)
        try:
            doc = {"phasescrew": ps.__version__, "random": random_part(args.trees, args.samples, RANDOM_PEERS)}
            if args.shipped:
                doc["shipped"] = shipped_part(args.samples, SHIPPED_PEERS, args.timeout)
        finally:
            os.chdir(here)
    doc["seconds"] = round(time.perf_counter() - t0, 1)
    _write(out, doc)
    for part in ("random", "shipped"):
        for peer, s in doc.get(part, {}).get("per_peer", {}).items():
            print(f"{part:8s} {peer:12s} " + ", ".join(f"{k} {v}" for k, v in sorted(s.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
