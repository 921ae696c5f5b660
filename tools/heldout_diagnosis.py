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

* **bugs**: the importer bugs of the catalogue planted, one at a time, on seeded random trees
  (5 joints, fixed and free base; not the trees of the test suite) by independent implementations written
  here: phasescrew's engine on a URDF edited here, or its outputs changed here. The true cause is the
  planted bug and its joint or link: per hypothesis, the failing rows, the share its diagnosis names
  (explains, with that id and target), and how many it names wrongly (explains with another id or
  target; the target is 0).

Writes a small JSON summary (default ``reports/diagnosis/heldout.json``) and
prints one line per peer. ``--only bugs`` runs that part alone and keeps the
other parts of the existing file as they were (each part records its own
settings). Run from the repository root::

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


BUG_QUANTITIES = QUANTITIES + ("coriolis_matrix",)


def _el(root, tag, name):
    return next(e for e in root if e.tag == tag and e.get("name") == name)


def _rotation(u, angle):
    u = np.asarray(u, dtype=float)
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _rpy_of(R):
    return (float(np.arctan2(R[2, 1], R[2, 2])), float(-np.arcsin(np.clip(R[2, 0], -1, 1))),
            float(np.arctan2(R[1, 0], R[0, 0])))


class _Engine:
    """phasescrew's engine on another chain (a URDF edited here), optionally with outputs changed here."""

    def __init__(self, chain, change=None):
        self.model, self.change = chain, change or (lambda name, c, args, out: out)
        from phasescrew import engine
        self.engine = engine

    def _call(self, name, chain, *args):
        return self.change(name, self.model, args, getattr(self.engine, name)(self.model, *args))


for _q in BUG_QUANTITIES:
    setattr(_Engine, _q, (lambda q: lambda self, chain, *a: self._call(q, chain, *a))(_q))


def _scaled(chain, joint, k):
    """The engine with ``joint``'s coordinate scaled (an axis used as written): q_true = k q (written here)."""
    from phasescrew import engine
    j = chain.joint_names.index(joint)
    K, Kq = np.ones(chain.nv), np.ones(chain.nq)
    K[chain.v_index[j]], Kq[chain.q_index[j]] = k, k

    class Scaled:
        def mass_matrix(self, c, q):
            return K[:, None] * engine.mass_matrix(chain, q * Kq) * K

        def gravity_torque(self, c, q):
            return K * engine.gravity_torque(chain, q * Kq)

        def coriolis_matrix(self, c, q, v):
            return K[:, None] * engine.coriolis_matrix(chain, q * Kq, v * K) * K

        def inverse_dynamics(self, c, q, v, a):
            return K * engine.inverse_dynamics(chain, q * Kq, v * K, a * K)

        def bias_force(self, c, q, v):
            return K * engine.bias_force(chain, q * Kq, v * K)

        def forward_dynamics(self, c, q, v, tau):
            return engine.forward_dynamics(chain, q * Kq, v * K, tau / K) / K
    return Scaled()


def _frozen(chain, joint):
    from phasescrew import engine
    root = ET.fromstring(chain.urdf_text)
    _el(root, "joint", joint).set("type", "fixed")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        small = ps.load_urdf(ET.tostring(root, encoding="unicode"), floating_base=chain.floating_base)
    iv = [i for n in small.joint_names for i in range(chain.v_index[chain.index(n)],
                                                        chain.v_index[chain.index(n)] + chain.joint_nv[chain.index(n)])]
    iq = [i for n in small.joint_names for i in range(chain.q_index[chain.index(n)],
                                                        chain.q_index[chain.index(n)] + chain.joint_nq[chain.index(n)])]

    def embed(x, axes):
        for ax in axes:
            shape = list(x.shape)
            shape[ax] = chain.nv
            full = np.zeros(shape)
            at = [slice(None)] * len(shape)
            at[ax] = iv
            full[tuple(at)] = x
            x = full
        return x

    class Frozen:
        def mass_matrix(self, c, q):
            return embed(engine.mass_matrix(small, q[:, iq]), (1, 2))

        def gravity_torque(self, c, q):
            return embed(engine.gravity_torque(small, q[:, iq]), (1,))

        def inverse_dynamics(self, c, q, v, a):
            return embed(engine.inverse_dynamics(small, q[:, iq], v[:, iv], a[:, iv]), (1,))
    return Frozen()


def _planted(chain, kind: str, rng) -> tuple | None:
    """``(implementation, expected hypothesis, expected target names[, the robot as its file now reads])`` of one
    bug planted on ``chain`` (``None`` when this tree has no place for it)."""
    text = chain.urdf_text
    root = ET.fromstring(text)
    joints = [j for j in root if j.tag == "joint" and j.get("type") != "fixed"]
    with_mass = [e for e in root if e.tag == "link" and e.find("inertial/mass") is not None
                 and float(e.find("inertial/mass").get("value")) > 0
                 and (chain.floating_base or e.get("name") != root.find("link").get("name"))]
    joint = joints[int(rng.integers(len(joints)))]
    link = with_mass[int(rng.integers(len(with_mass)))]

    def load():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return ps.load_urdf(ET.tostring(root, encoding="unicode"), floating_base=chain.floating_base)
    if kind == "joint_rpy_ignored":
        joint.find("origin").set("rpy", "0 0 0")
        return _Engine(load()), kind, {joint.get("name")}
    if kind == "axis_unnormalised":            # the file's axis twice a unit vector, the importer using it raw
        joint.find("axis").set("xyz", " ".join(repr(2.0 * float(x)) for x in joint.find("axis").get("xyz").split()))
        return _scaled(chain, joint.get("name"), 2.0), kind, {joint.get("name")}, load()
    if kind == "mass_unit":
        for m in root.iter("mass"):
            m.set("value", repr(float(m.get("value")) * 1e-3))
        return _Engine(load()), kind, {e.get("name") for e in with_mass}
    if kind == "inertia_permuted":
        i = link.find("inertial/inertia")
        a, b = i.get("ixx"), i.get("izz")
        i.set("ixx", b)
        i.set("izz", a)
        return _Engine(load()), kind, {link.get("name")}
    if kind == "com_frame":
        jn = next(j for j in root if j.tag == "joint" and j.find("child").get("link") == link.get("name")) \
            if link.get("name") != root.find("link").get("name") else None
        if jn is None or jn.get("type") == "fixed":
            return None
        r, p, y = (float(x) for x in jn.find("origin").get("rpy").split())
        R = _rotation([0, 0, 1], y) @ _rotation([0, 1, 0], p) @ _rotation([1, 0, 0], r)
        o = link.find("inertial/origin")
        c = np.array([float(x) for x in o.get("xyz").split()])
        o.set("xyz", " ".join(repr(float(x)) for x in R.T @ c))
        return _Engine(load()), kind, {link.get("name")}
    if kind == "joint_frozen":
        return _frozen(chain, joint.get("name")), kind, {joint.get("name")}
    if kind == "joint_type":
        joint.set("type", "prismatic")
        return _Engine(load()), kind, {joint.get("name")}
    if kind == "axis_cardinal":
        for j in joints:
            a = np.array([float(x) for x in j.find("axis").get("xyz").split()])
            r, p, y = (float(x) for x in j.find("origin").get("rpy").split())
            R = _rotation([0, 0, 1], y) @ _rotation([0, 1, 0], p) @ _rotation([1, 0, 0], r) \
                @ _rotation(a / np.linalg.norm(a), np.linalg.norm(a))
            j.find("origin").set("rpy", " ".join(repr(x) for x in _rpy_of(R)))
            j.find("axis").set("xyz", "0 0 1")
        return _Engine(load()), kind, {j.get("name") for j in joints}
    if kind == "coriolis_factorization":      # C + r w^T with w orthogonal to v: the same C v, another matrix
        r, e = rng.normal(size=chain.nv), rng.normal(size=chain.nv)

        def other(name, c, args, out):
            if name != "coriolis_matrix":
                return out
            v = args[1]
            w = e - (v @ e / np.sum(v * v, axis=-1))[:, None] * v
            return out + 0.1 * r[None, :, None] * w[:, None, :]
        return _Engine(chain, other), kind, set()
    if kind == "coriolis_scale":
        return _Engine(chain, lambda name, c, args, out: 2.0 * out if name == "coriolis_matrix" else out), kind, set()
    raise ValueError(kind)


BUGS = ("joint_rpy_ignored", "axis_unnormalised", "mass_unit", "inertia_permuted", "com_frame", "joint_frozen",
        "joint_type", "axis_cardinal", "coriolis_factorization", "coriolis_scale")


def bugs_part(trees: int, samples: int) -> dict:
    """The importer bugs planted on random trees (module docstring): per hypothesis, rows, named, wrong."""
    from phasescrew.report.shown import shown
    stats = {b: collections.Counter() for b in BUGS}
    wrong, seconds = [], []
    for seed in range(trees):
        for free in (False, True):
            rng = np.random.default_rng(5000 + seed)
            text = random_urdf(NumpyDraw(rng), 5, serial=False, joint_types=("revolute",), massive_root=free,
                               name=f"bugs_{seed}")
            chain = ps.load_urdf(text, floating_base=free)
            for bug in BUGS:
                planted = _planted(chain, bug, np.random.default_rng([seed, BUGS.index(bug)]))
                if planted is None:
                    stats[bug]["not_planted"] += 1
                    continue
                impl, hyp, target = planted[:3]
                robot = planted[3] if len(planted) > 3 else chain
                t0 = time.perf_counter()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    report = ps.validate(robot, implementation=impl, samples=samples)
                seconds.append(time.perf_counter() - t0)
                stats[bug]["robots"] += 1
                for q, e in report.quantities.items():
                    if e.status.value != "failed":
                        continue
                    s = shown(e.diagnosis)
                    stats[bug]["failing"] += 1
                    names = set(s.target.split(", ")) if s.target else set()
                    if s.explains and s.hypothesis == hyp and names == target:
                        stats[bug]["named"] += 1
                    elif s.explains:
                        stats[bug]["wrong"] += 1
                        wrong.append(f"{bug} {'free' if free else 'fixed'} seed {seed} {q}: {s.label} "
                                     f"(planted: {hyp} {sorted(target)})")
                    else:
                        stats[bug]["unexplained"] += 1
    return {"trees": trees, "samples": samples, "joints": 5, "bases": ["fixed", "free"],
            "per_hypothesis": {b: dict(stats[b]) for b in BUGS}, "wrong": wrong,
            "validate_seconds_max": round(max(seconds), 2) if seconds else None}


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
    parser.add_argument("--only", choices=("random", "shipped", "bugs"), default=None,
                        help="run this part alone; the other parts of --out are kept as they are")
    args = parser.parse_args(argv)
    out = Path(args.out).absolute()
    t0 = time.perf_counter()
    here = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="heldout-") as scratch:
        os.chdir(scratch)                   # peers write into the working folder (CasADi's JIT, MuJoCo's log)
        try:
            doc = {"phasescrew": ps.__version__}
            if args.only is not None and out.is_file():
                doc = {**json.loads(out.read_text()), "phasescrew": ps.__version__}
            if args.only in (None, "random"):
                doc["random"] = random_part(args.trees, args.samples, RANDOM_PEERS)
            if args.only == "shipped" or args.only is None and args.shipped:
                doc["shipped"] = shipped_part(args.samples, SHIPPED_PEERS, args.timeout)
            if args.only in (None, "bugs"):
                t1 = time.perf_counter()
                doc["bugs"] = bugs_part(args.trees, args.samples)
                doc["bugs"]["seconds"] = round(time.perf_counter() - t1, 1)
        finally:
            os.chdir(here)
    if args.only is None:
        doc["seconds"] = round(time.perf_counter() - t0, 1)
    _write(out, doc)
    for part in ("random", "shipped"):
        for peer, s in doc.get(part, {}).get("per_peer", {}).items():
            print(f"{part:8s} {peer:12s} " + ", ".join(f"{k} {v}" for k, v in sorted(s.items())))
    for bug, s in doc.get("bugs", {}).get("per_hypothesis", {}).items():
        print(f"bugs     {bug:24s} " + ", ".join(f"{k} {v}" for k, v in sorted(s.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
