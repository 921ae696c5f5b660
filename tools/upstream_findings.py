"""Regenerate ``reports/upstream/``: the committed conformance matrix's peer findings, reduced to reproducers.

Reads ``reports/conformance/conformance.json``, plans the findings (every disagreement a peer's behaviour
explains; :func:`phasescrew.reduce.findings.plan`), reduces each with ``phasescrew reduce``'s library call
(bounded by ``--max-seconds`` per finding), checks every ``reproduce.py`` by running it (it must exit 1),
and writes every set and the index (``index.json``, ``README.md``) as one all-or-nothing set. Prints one line
per finding with its size and time. Run from the repository root::

    python tools/upstream_findings.py [--matrix reports/conformance/conformance.json] [--out reports/upstream]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from phasescrew.reduce.findings import reduce_findings, write_findings
from phasescrew.reduce.search import MAX_SECONDS


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--matrix", default="reports/conformance/conformance.json", help="the conformance.json to read")
    parser.add_argument("--out", default="reports/upstream", help="where the sets and the index are written")
    parser.add_argument("--max-seconds", type=float, default=MAX_SECONDS, help="time bound of each reduction")
    parser.add_argument("--seed", type=int, default=0, help="seed of the states of every check")
    parser.add_argument("--cache", default=None, help="a folder keeping each finding's record between runs")
    args = parser.parse_args(argv)
    doc = json.loads(Path(args.matrix).read_text(encoding="utf-8"))
    t0 = time.perf_counter()

    def said(candidate, i, n):
        print(f"[{i + 1}/{n}, {time.perf_counter() - t0:.0f} s] {candidate.peer} on {candidate.robot}: {candidate.hypothesis} "
              f"({', '.join(candidate.quantities)}) ...", file=sys.stderr, flush=True)
    files, entries = reduce_findings(doc, max_seconds=args.max_seconds, seed=args.seed, on_finding=said,
                                     cache=args.cache)
    write_findings(files, args.out)
    for e in entries:
        print(f"{e['path']}: {e['moving_joints']} moving joints, {e['links']} links, {e['bytes']} bytes, "
              f"{e['reduction_seconds']:.0f} s ({e['checks']} checks); cells: "
              + ", ".join(c["robot"] for c in e["cells"]))
    for f in json.loads(files["index.json"])["not_reduced"]:
        print(f"not reduced: {f['peer']} on {f['robot']} ({f['hypothesis']}): {f['reason']}")
    print(f"{len(entries)} findings in {args.out} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
