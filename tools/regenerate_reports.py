"""Regenerate the reports committed under ``reports/`` (not a test: each takes minutes to an hour).

    python tools/regenerate_reports.py [--only paper,conformance,bench,diagnosis] [--dry-run]

The commands write into the checkout's tracked ``reports/`` only with an explicit ``--out`` (without it,
``phasescrew paper``, ``conformance`` and ``bench`` refuse a default folder that holds tracked files). This
tool gives that ``--out``, with the settings each committed report records (``conformance.json``'s robots,
peers, samples, seed, tolerance, timeout and base model; ``paper.json``'s samples and seed; ``bench.json``'s
robots, repeats, threads and backends), so that a regenerated report differs from the committed one by what
changed in the code or the peers, not by its settings. ``--dry-run`` prints the commands. Review the diff
(``git diff --stat reports/``) before committing it.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPORTS = ROOT / "reports"


def _settings(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def paper() -> list[str]:
    doc = _settings(REPORTS / "paper" / "paper.json")
    return ["paper", "--out", "reports/paper", "--samples", str(doc["samples"]), "--seed", str(doc["seed"])] + \
        (["--quick"] if doc.get("quick") else [])


def conformance() -> list[str]:
    s = _settings(REPORTS / "conformance" / "conformance.json")["settings"]
    argv = ["conformance", *s["robots"], "--out", "reports/conformance", "--peers", ",".join(
        p for p in s["peers"] if p != "phasescrew"), "--samples", str(s["samples"]), "--seed", str(s["seed"]),
        "--tolerance", repr(s["tolerance"])]
    if s.get("isolate", True):
        argv += ["--timeout", repr(s["timeout"])]
    else:
        argv.append("--no-isolate")
    argv += ["--floating-base"] if s.get("floating_base") else []
    argv += ["--mimic"] if s.get("mimic") else []
    return argv


def bench() -> list[str]:
    s = _settings(REPORTS / "bench" / "bench.json")["settings"]
    argv = ["bench", "--out", "reports/bench", "--repeat", str(s["repeat"])]
    for robot in s["robots"]:
        argv += ["--robot", robot]
    for t in s.get("threads") or []:
        argv += ["--threads", str(t)]
    for b in s.get("backends") or []:
        argv += ["--backend", b]
    return argv


COMMANDS = {"paper": paper, "conformance": conformance, "bench": bench}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", default="paper,conformance,bench,diagnosis",
                        help="comma-separated: paper, conformance, bench, diagnosis (default all)")
    parser.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    args = parser.parse_args(argv)
    chosen = [x.strip() for x in args.only.split(",") if x.strip()]
    unknown = [x for x in chosen if x not in (*COMMANDS, "diagnosis")]
    if unknown:
        parser.error(f"unknown report(s) {unknown}")
    runs = [[sys.executable, "-m", "phasescrew", *COMMANDS[x]()] for x in chosen if x in COMMANDS]
    if "diagnosis" in chosen:
        runs.append([sys.executable, str(ROOT / "tools" / "heldout_diagnosis.py"), "--out",
                     "reports/diagnosis/heldout.json"])
    worst = 0
    for cmd in runs:
        print("$ python " + shlex.join(cmd[1:]), flush=True)
        if not args.dry_run:
            worst = max(worst, subprocess.run(cmd, cwd=ROOT).returncode)
    return worst


if __name__ == "__main__":
    sys.exit(main())
