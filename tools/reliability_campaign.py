"""Re-run the reliability campaign's cases end to end (not a test; run it at a merge).

About 10 minutes on a loaded 2-core machine, 8 of them in case 7 (tiago_dual's 56 derivative states under
3 GiB now fit and run; ``--only`` without 7 takes 2 minutes).

    python tools/reliability_campaign.py [--only NAME,...] [--keep DIR] [--list]

Every case of the outside campaign of round 4 (forked grandchildren, deep chains, lone surrogates, signals and
SIGKILL mid-write, pruning, memory, Markdown injection, the cache's setup errors, read-only and full disks,
output paths, the plugin's isolation, report folders, option checks, the numpy backend, tracked files) is run
as a user would run it: ``python -m phasescrew ...`` or a short script, in a scratch folder, each in its own
process with a time limit. A case prints ``ok`` or ``FAIL`` with what it saw; the exit status is 1 when a case
of severity high or medium fails (2 when only low ones do).

The cases use the numpy backend where the engine is not what is tested (no compile), and the compiled one
with a copy of this checkout's warm kernel cache where it is (the cache cases).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = str(ROOT / "src")
CASES: list = []


def case(name: str, severity: str):
    def register(fn):
        CASES.append((name, severity, fn))
        return fn
    return register


def run(args, cwd, *, env=None, timeout=180, code=None, **kw) -> subprocess.CompletedProcess:
    """``python -m phasescrew ARGS`` (or ``python -c CODE``) in ``cwd``, the numpy backend unless ``env`` says."""
    argv = [sys.executable, "-c", code] if code is not None else [sys.executable, "-m", "phasescrew", *args]
    full = {**os.environ, "PYTHONPATH": SRC + os.pathsep + str(cwd), "PHASESCREW_BACKEND": "numpy", **(env or {})}
    full = {k: v for k, v in full.items() if v is not None}
    try:
        return subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=full, **kw)
    except subprocess.TimeoutExpired as exc:
        return subprocess.CompletedProcess(argv, -999, exc.stdout or "", f"TIMEOUT after {timeout} s")


def serial(n: int) -> str:
    inertial = ('<inertial><origin xyz="0 0 0.05"/><mass value="0.1"/>'
                '<inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>')
    parts = [f'<robot name="serial{n}"><link name="l0">{inertial}</link>']
    for i in range(1, n + 1):
        parts.append(f'<link name="l{i}">{inertial}</link><joint name="j{i}" type="revolute"><parent link="l{i - 1}"/>'
                     f'<child link="l{i}"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>'
                     '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>')
    return "".join(parts) + "</robot>"


IMPLS = textwrap.dedent('''
    import ctypes, os, time
    from phasescrew import engine
    BAD = os.fsdecode(b"/meshes/\\xff.stl")

    def _fork():
        if os.fork() == 0:
            time.sleep(60)
            os._exit(0)

    class Base:
        def gravity_torque(self, chain, q):
            return engine.gravity_torque(chain, q)

    class ForkSegv(Base):
        def mass_matrix(self, chain, q):
            _fork(); ctypes.string_at(0)

    class ForkExit(Base):
        def mass_matrix(self, chain, q):
            _fork(); os._exit(7)

    class Surrogate(Base):
        def mass_matrix(self, chain, q):
            raise RuntimeError(f"cannot parse mesh {BAD}")

    class Slow(Base):
        def mass_matrix(self, chain, q):
            time.sleep(0.3)
            return engine.mass_matrix(chain, q)

    class ExitsAndHangs:
        def mass_matrix(self, chain, q):
            os._exit(7)
        def gravity_torque(self, chain, q):
            time.sleep(120)
''')


def _report(out: Path, stem: str) -> dict:
    return json.loads((out / f"{stem}.json").read_text(encoding="utf-8"))


# ------------------------------------------------------------------------------------------------ high

@case("1 isolated child forks then segfaults: named at once", "high")
def forked_isolated(w: Path):
    t0 = time.monotonic()
    r = run(["validate", "paper_2dof", "--samples", "2", "--isolate", "--implementation", "impls:ForkSegv",
             "--out", str(w / "a")], w, timeout=50)
    took = time.monotonic() - t0
    reason = _report(w / "a", "paper_2dof")["quantities"]["mass_matrix"]["reason"] if r.returncode == 1 else r.stderr
    return r.returncode == 1 and reason == "killed by SIGSEGV in mass_matrix" and took < 30, f"{reason!r} {took:.1f} s"


@case("1 with --timeout a segfault after a fork is a segfault", "high")
def forked_timeout(w: Path):
    r = run(["validate", "paper_2dof", "--samples", "2", "--timeout", "10", "--implementation", "impls:ForkSegv",
             "--out", str(w / "b")], w, timeout=50)
    reason = _report(w / "b", "paper_2dof")["quantities"]["mass_matrix"]["reason"] if r.returncode == 1 else r.stderr
    return "SIGSEGV" in reason and "timed out" not in reason, reason


@case("1 --jobs 2 without isolation: a forking worker's exit is a named worker death", "high")
def forked_jobs(w: Path):
    t0 = time.monotonic()
    r = run(["validate", "paper_2dof", "paper_1dof", "--samples", "2", "--jobs", "2", "--implementation",
             "impls:ForkExit", "--out", str(w / "c")], w, timeout=50)
    took = time.monotonic() - t0
    return r.returncode == 2 and "exited with status 7" in r.stderr and took < 30, f"rc {r.returncode}, {took:.1f} s"


@case("1 corpus.check(isolate=True) without a timeout: a forking implementation's crash named", "high")
def forked_corpus(w: Path):
    code = ("import phasescrew.corpus as c, impls\n"
            "[r] = c.check(impls.ForkSegv, [c.ENTRIES[0].name], isolate=True, timeout=None)\n"
            "print(r.quantities['mass_matrix'][2])")
    r = run([], w, code=code, timeout=50)
    return r.stdout.strip() == "killed by SIGSEGV in mass_matrix", r.stdout.strip() or r.stderr[-300:]


@case("2 a 5000-joint chain: no segfault; validate ur5 serial5000 keeps ur5's report", "high")
def deep_chain(w: Path):
    (w / "serial5000.urdf").write_text(serial(5000))
    r = run(["validate", "ur5", "serial5000.urdf", "--samples", "2", "--out", str(w / "d")], w, timeout=300)
    index = json.loads((w / "d" / "index.json").read_text()) if (w / "d" / "index.json").exists() else {}
    ok = r.returncode == 2 and [x["name"] for x in index.get("robots", [])] == ["ur5"] and index.get("load_errors")
    return bool(ok), f"rc {r.returncode}; refused: {(index.get('load_errors') or [{}])[0].get('error', '')[:90]}"


@case("2 Pinocchio parses a 3000-deep chain under a 4 MiB main stack", "high")
def deep_parse(w: Path):
    (w / "serial3000.urdf").write_text(serial(3000))
    code = ("import resource; resource.setrlimit(resource.RLIMIT_STACK, (4 << 20, 4 << 20))\n"
            "import phasescrew as ps\nfrom phasescrew.reference.pinocchio_model import build_model, import_pinocchio\n"
            "print(build_model(import_pinocchio(), ps.load_urdf('serial3000.urdf')).nv)")
    r = subprocess.run([sys.executable, "-c", "import os, resource, sys; resource.setrlimit(resource.RLIMIT_STACK, "
                        "(4 << 20, 4 << 20)); os.execv(sys.executable, [sys.executable, '-c', sys.argv[1]])", code],
                       cwd=w, capture_output=True, text=True, timeout=120, env={**os.environ, "PYTHONPATH": SRC})
    return r.stdout.strip() == "3000", f"rc {r.returncode} {r.stdout.strip()}"


@case("3 a lone surrogate in an implementation's message: reports written (in process and isolated)", "high")
def surrogate(w: Path):
    seen = []
    for flag in ([], ["--isolate"]):
        out = w / f"s{len(flag)}"
        r = run(["validate", "paper_2dof", "--samples", "2", *flag, "--implementation", "impls:Surrogate",
                 "--out", str(out), "--junit-xml", str(out / "j.xml")], w,
                env={"GITHUB_STEP_SUMMARY": str(w / f"sum{len(flag)}.md")})
        seen.append(r.returncode == 1 and "\\udcff" in (out / "paper_2dof.md").read_text())
    return all(seen), str(seen)


# ------------------------------------------------------------------------------------------------ medium

INTERRUPT = textwrap.dedent('''
    import os, signal, sys
    from pathlib import Path
    out, which, how = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    real, seen = os.replace, []
    def replace(src, dst):
        real(src, dst)
        if Path(dst).parent == out and not Path(dst).name.startswith(".ps-"):
            seen.append(dst)
            if len(seen) == which:
                os.kill(os.getpid(), getattr(signal, how))
    os.replace = replace
    from phasescrew.cli import main
    sys.exit(main(["validate", "paper_2dof", "--samples", "3", "--out", str(out)]))
''')


def _whole(out: Path) -> tuple[bool, str]:
    """The folder holds exactly what its index lists, the index and each report of the same run, no leftover."""
    index = json.loads((out / "index.json").read_text())
    listed = {n for r in index["robots"] for n in r["files"].values()} | {"index.json", "index.md", "index.html"}
    present = {p.name for p in out.iterdir()}
    samples = {index["settings"]["samples"]} | {_report(out, r["files"]["json"][:-5])["settings"]["samples"]
                                                 for r in index["robots"]}
    ok = present == listed and len(samples) == 1
    return ok, f"present-listed {sorted(present - listed)}, listed-present {sorted(listed - present)}, {samples}"


@case("4 SIGINT/SIGTERM right after a rename: one whole set", "medium")
def signal_mid_write(w: Path):
    base = w / "base"
    run(["validate", "paper_2dof", "paper_1dof", "--samples", "2", "--out", str(base)], w)
    bad = []
    for how in ("SIGINT", "SIGTERM"):
        for which in range(1, 7):
            out = w / f"i-{how}-{which}"
            shutil.copytree(base, out)
            r = run([], w, code=INTERRUPT.replace("sys.argv[1]", repr(str(out))).replace(
                "int(sys.argv[2])", str(which)).replace("sys.argv[3]", repr(how)))
            ok, said = _whole(out)
            if r.returncode not in (130, 143) or not ok:
                bad.append(f"{how}@{which}: rc {r.returncode} {said}")
    return not bad, "; ".join(bad) or "12 trials whole"


KILLED = textwrap.dedent('''
    import os, signal, sys
    from pathlib import Path
    out, which = Path(sys.argv[1]), int(sys.argv[2])
    real, seen = os.replace, []
    def replace(src, dst):
        real(src, dst)
        if Path(dst).parent == out and not Path(dst).name.startswith(".ps-"):
            seen.append(dst)
            if len(seen) == which:
                os.kill(os.getpid(), signal.SIGKILL)
    os.replace = replace
    from phasescrew.cli import main
    sys.exit(main(["validate", "paper_2dof", "--samples", "3", "--out", str(out)]))
''')


@case("5 SIGKILL mid-commit: the next run repairs (no orphan, no .ps-*.tmp)", "medium")
def sigkill_mid_write(w: Path):
    base = w / "base5"
    run(["validate", "paper_2dof", "paper_1dof", "--samples", "2", "--out", str(base)], w)
    bad = []
    for which in range(1, 7):
        out = w / f"k{which}"
        shutil.copytree(base, out)
        run([], w, code=KILLED.replace("sys.argv[1]", repr(str(out))).replace("int(sys.argv[2])", str(which)))
        run(["validate", "paper_2dof", "--samples", "4", "--out", str(out)], w)
        ok, said = _whole(out)
        if not ok or any(p.name.startswith(".ps-") for p in out.iterdir()):
            bad.append(f"@{which}: {said}")
    return not bad, "; ".join(bad) or "6 kills repaired"


@case("6 pruning never deletes a user's folder in the cache root", "medium")
def pruning(w: Path):
    import phasescrew.engine.compiled as compiled
    folder = compiled.cache_folder()
    root = w / "cacheroot"
    root.mkdir()
    if (folder / "manifest.json").is_file():
        shutil.copytree(folder, root / folder.name, ignore=shutil.ignore_patterns(".lock", ".in-use"))
    for name in ("kernels-experiments", "kernels-experiments.deleting-1", "kernels-0.0.1-py3.11-numba0.60.0-"
                 "llvmlite0.43.0-0123456789abcdef"):
        (root / name).mkdir()
        (root / name / "data.csv").write_text("a user's data")
        os.utime(root / name, (0, 0))
    run([], w, code="import numpy as np, phasescrew as ps; c = ps.load_robot('ur5'); "
                    "ps.gravity_torque(c, np.zeros(6), backend='compiled')",
        env={"PHASESCREW_CACHE_DIR": str(root), "PHASESCREW_BACKEND": "compiled"}, timeout=600)
    kept = [n for n in ("kernels-experiments", "kernels-experiments.deleting-1") if (root / n / "data.csv").exists()]
    no_manifest = (root / "kernels-0.0.1-py3.11-numba0.60.0-llvmlite0.43.0-0123456789abcdef" / "data.csv").exists()
    return len(kept) == 2 and no_manifest, f"kept {kept}, no-manifest folder kept: {no_manifest}"


LIMITED = ("import resource, sys; limit = 3 * 2 ** 30; resource.setrlimit(resource.RLIMIT_AS, (limit, limit))\n"
           "from phasescrew.cli import main; sys.exit(main(sys.argv[1:]))")


@case("7 large-dof runs under 3 GiB are refused up front (exit 2, no MemoryError traceback)", "medium")
def memory(w: Path):
    (w / "chain300.urdf").write_text(serial(300))
    (w / "chain1000.urdf").write_text(serial(1000))
    bad, said = [], []
    for argv in (["chain300.urdf", "--samples", "10"], ["chain1000.urdf"], ["tiago_dual", "--derivative-samples", "56"]):
        r = subprocess.run([sys.executable, "-c", LIMITED, "validate", *argv, "--out", str(w / "m")], cwd=w,
                           capture_output=True, text=True, timeout=600,
                           env={**os.environ, "PYTHONPATH": SRC, "PHASESCREW_BACKEND": "numpy"})
        refused = r.returncode == 2 and "needs about" in r.stderr
        completed = r.returncode in (0, 1)              # it fits after all (the reference evaluated piecewise)
        if "Traceback" in r.stderr or not (refused or completed):
            bad.append(f"{argv[0]}: rc {r.returncode} {r.stderr.strip()[-160:]}")
        else:
            said.append(f"{argv[0]} {'refused' if refused else 'ran'}")
    return not bad, "; ".join(bad or said)


@case("8 URDF names do not inject Markdown (robot .md, index.md, job summary)", "medium")
def markdown(w: Path):
    try:
        import markdown_it
    except ImportError:
        return None, "markdown-it-py not installed"
    hostile = "x&#10;## INJECTED &lt;img src=x onerror=alert(1)&gt;"
    inertial = ('<inertial><origin xyz="0.5 0 0"/><mass value="1"/>'
                '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>')
    (w / "hostile.urdf").write_text(
        f'<robot name="r{hostile}"><link name="base"/><joint name="j{hostile}" type="revolute"><parent link="base"/>'
        f'<child link="l{hostile}"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
        f'<link name="l{hostile}">{inertial}</link></robot>')
    run(["validate", "hostile.urdf", "--samples", "2", "--out", str(w / "h")], w,
        env={"GITHUB_STEP_SUMMARY": str(w / "summary.md")})
    render = markdown_it.MarkdownIt("commonmark").enable("table").render
    files = [p for p in (w / "h").glob("*.md")] + [w / "summary.md"]
    found = {p.name: [x for x in ("<img", "<h2>INJECTED") if x in render(p.read_text())] for p in files}
    return not any(found.values()), str(found)


@case("9 an unusable cache path is a setup error (exit 2 naming it), below a file or a loop", "medium")
def cache_paths(w: Path):
    (w / "afile").write_text("")
    os.symlink(w / "loop2", w / "loop1")
    os.symlink(w / "loop1", w / "loop2")
    bad = []
    for root in (w / "afile" / "cache", w / "loop1"):
        r = run(["validate", "paper_2dof", "--samples", "2", "--out", str(w / "cp")], w,
                env={"PHASESCREW_CACHE_DIR": str(root), "PHASESCREW_BACKEND": "compiled"})
        if r.returncode != 2 or str(root) not in r.stderr:
            bad.append(f"{root.name}: rc {r.returncode}")
    return not bad, "; ".join(bad) or "both exit 2"


GRAVITY = ("import json, warnings, numpy as np, phasescrew as ps\nc = ps.load_robot('ur5')\n"
           "q = np.random.default_rng(0).uniform(-3, 3, (5, c.nq))\n"
           "with warnings.catch_warnings(record=True) as seen:\n    warnings.simplefilter('always')\n"
           "    g = ps.gravity_torque(c, q, backend='compiled')\n"
           "print(json.dumps({'off': float(abs(g - ps.gravity_torque(c, q, backend='numpy')).max()), "
           "'warnings': [str(x.message) for x in seen if x.category is RuntimeWarning]}))")


@case("9 a read-only warm cache is usable, nothing written", "medium")
def cache_read_only(w: Path):
    import phasescrew.engine.compiled as compiled
    folder = compiled.cache_folder()
    if not (folder / "manifest.json").is_file():
        return None, f"no warm cache at {folder}"
    root = w / "ro"
    shutil.copytree(folder, root / folder.name, ignore=shutil.ignore_patterns(".lock", ".in-use"))
    before = sorted((str(p), p.stat().st_mtime_ns) for p in root.rglob("*"))
    env = {**os.environ, "PYTHONPATH": SRC, "PHASESCREW_CACHE_DIR": str(root)}
    if os.geteuid() == 0:
        r = subprocess.run(["unshare", "--mount", "sh", "-c", f"mount --bind -o ro '{root}' '{root}' && exec \"$@\"",
                            "sh", sys.executable, "-c", GRAVITY], capture_output=True, text=True, timeout=300, env=env)
    else:
        for p in [*root.rglob("*"), root]:
            p.chmod(p.stat().st_mode & 0o555)
        r = subprocess.run([sys.executable, "-c", GRAVITY], capture_output=True, text=True, timeout=300, env=env)
        for p in [root, *root.rglob("*")]:
            p.chmod(p.stat().st_mode | 0o200)
    after = sorted((str(p), p.stat().st_mtime_ns) for p in root.rglob("*"))
    try:
        out = json.loads(r.stdout)
    except ValueError:
        return False, r.stderr[-300:]
    return out["off"] < 1e-12 and not out["warnings"] and before == after, str(out)


@case("9 a full disk runs uncached with one warning", "medium")
def cache_full(w: Path):
    code = ("import resource, signal; signal.signal(signal.SIGXFSZ, signal.SIG_IGN); "
            "resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))\n" + GRAVITY)
    r = run([], w, code=code, env={"PHASESCREW_CACHE_DIR": str(w / "fresh"), "PHASESCREW_BACKEND": "compiled"},
            timeout=900)
    try:
        out = json.loads(r.stdout)
    except ValueError:
        return False, r.stderr[-300:]
    return out["off"] < 1e-12 and len(out["warnings"]) == 1 and "uncached" in out["warnings"][0], str(out)


@case("10 bad --junit-xml / GITHUB_STEP_SUMMARY paths: exit 2 before any work", "medium")
def output_paths(w: Path):
    (w / "folder").mkdir()
    bad = []
    for extra, env in ((["--junit-xml", str(w / "folder")], {}), ([], {"GITHUB_STEP_SUMMARY": str(w / "folder")})):
        t0 = time.monotonic()
        r = run(["validate", "paper_2dof", "--samples", "2", "--implementation", "impls:Slow", "--out",
                 str(w / "o10"), *extra], w, env=env)
        if r.returncode != 2 or "is a folder" not in r.stderr or (w / "o10").exists():
            bad.append(f"rc {r.returncode} {r.stderr.strip()[:120]} ({time.monotonic() - t0:.1f} s)")
    return not bad, "; ".join(bad) or "both refused up front"


@case("12 the pytest plugin: os._exit and a hang are failing items, the JUnit file written", "medium")
def plugin(w: Path):
    r = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "--phasescrew-implementation",
                        "impls:ExitsAndHangs", "--phasescrew-robots", "paper_2dof", "--phasescrew-samples", "2",
                        "--phasescrew-timeout", "3", f"--junitxml={w / 'junit.xml'}", "-q"], cwd=w,
                       capture_output=True, text=True, timeout=180,
                       env={**os.environ, "PYTHONPATH": SRC + os.pathsep + str(w), "PHASESCREW_BACKEND": "numpy"})
    return r.returncode == 1 and (w / "junit.xml").is_file() and "2 failed" in r.stdout, r.stdout.strip()[-120:]


# ------------------------------------------------------------------------------------------------ low

@case("13 a foreign index.json gets none of its files removed", "low")
def foreign_index(w: Path):
    out = w / "fi"
    out.mkdir()
    (out / "thesis.tex").write_text("years of work")
    (out / "index.json").write_text(json.dumps({"robots": [{"files": {"json": "thesis.tex"}}]}))
    run(["validate", "paper_2dof", "--samples", "2", "--out", str(out)], w)
    return (out / "thesis.tex").exists(), "kept" if (out / "thesis.tex").exists() else "deleted"


@case("14 --derivative-samples 50 --samples 10 is exit 2; --out on a symlink loop named", "low")
def options(w: Path):
    a = run(["validate", "paper_2dof", "--samples", "10", "--derivative-samples", "50", "--out", str(w / "o14")], w)
    os.symlink(w / "l2", w / "l1")
    os.symlink(w / "l1", w / "l2")
    b = run(["validate", "paper_2dof", "--samples", "2", "--out", str(w / "l1")], w)
    return a.returncode == 2 and b.returncode == 2 and "loop" in b.stderr, f"{a.stderr.strip()[:80]} | {b.stderr.strip()[:80]}"


@case("15 numpy backend: out= aliasing refused, empty_like(space_jacobian) accepted, batch == alone", "low")
def numpy_backend(w: Path):
    code = textwrap.dedent('''
        import numpy as np, phasescrew as ps
        from phasescrew.reference import draw_states
        c = ps.load_robot("ur5", floating_base=True)
        q = draw_states(c, 6, 0)["q"]; v = draw_states(c, 6, 0)["v"]
        try:
            qq = np.zeros((4, 6)); ps.gravity_torque(ps.load_robot("ur5"), qq, out=qq, backend="numpy"); alias = "accepted"
        except ps.errors.InvalidInputError:
            alias = "refused"
        J = ps.space_jacobian(c, q, backend="numpy"); ps.space_jacobian(c, q, out=np.empty_like(J), backend="numpy")
        e = ps.kinetic_energy(c, q, v, backend="numpy")
        alone = np.array([ps.kinetic_energy(c, q[i:i+1], v[i:i+1], backend="numpy")[0] for i in range(6)])
        print(alias, bool(np.array_equal(e, alone)))
    ''')
    r = run([], w, code=code)
    return r.stdout.split() == ["refused", "True"], r.stdout.strip() or r.stderr[-200:]


@case("16 paper/conformance do not overwrite tracked reports by default", "low")
def tracked(w: Path):
    r = run(["paper", "--quick"], ROOT)
    return r.returncode == 2 and "tracked by git" in r.stderr, r.stderr.strip()[:120]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", default=None, help="comma-separated case numbers or name fragments")
    parser.add_argument("--keep", default=None, help="work in this folder and keep it (default: a temporary one)")
    parser.add_argument("--list", action="store_true", help="list the cases")
    args = parser.parse_args(argv)
    chosen = CASES
    if args.only:
        keys = [k.strip() for k in args.only.split(",") if k.strip()]
        chosen = [c for c in CASES if any(c[0].split()[0] == k or k in c[0] for k in keys)]
    if args.list:
        for name, severity, _ in chosen:
            print(f"{severity:6s} {name}")
        return 0
    base = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="phasescrew-campaign-"))
    base.mkdir(parents=True, exist_ok=True)
    worst = 0
    for i, (name, severity, fn) in enumerate(chosen):
        work = base / f"case{i:02d}"
        work.mkdir(exist_ok=True)
        (work / "impls.py").write_text(IMPLS)
        t0 = time.monotonic()
        try:
            ok, said = fn(work)
        except Exception as exc:  # noqa: BLE001 - a case that breaks is a failed case, said
            ok, said = False, f"{type(exc).__name__}: {exc}"
        word = "skip" if ok is None else "ok" if ok else "FAIL"
        print(f"{word:4s} {severity:6s} {name} ({time.monotonic() - t0:.0f} s): {said}", flush=True)
        if ok is False:
            worst = max(worst, 1 if severity in ("high", "medium") else 2)
    if not args.keep:
        shutil.rmtree(base, ignore_errors=True)
    return 1 if worst == 1 else worst


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sys.exit(main())
