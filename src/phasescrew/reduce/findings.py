"""The committed findings, reduced: every disagreement of a conformance matrix that a peer's behaviour explains,
as reproducer sets under ``<out>/<peer>/<finding>/`` with an index.

:func:`plan` reads the matrix's document (``conformance.json``, schema ``phasescrew.conformance/1``): every
failing value quantity of a peer whose diagnosis shown (:func:`~.check.shown_entry`) explains it (a peer
behaviour: the diagnosis found what the peer does; an unexplained one is not a finding yet, and derivative
rows follow their values). A cell's quantities are grouped by the hypothesis that explains them; when a
quantity's outputs cannot tell its top hypothesis from another that explains it just as well, and that
other one is a peer's finding elsewhere in the matrix, the quantity joins that finding (one report per
behaviour). Each group is one candidate: reduce the robot, keeping that quantity and hypothesis.
A hypothesis that names nothing (``precision``, ``gravity``) is reduced once per peer, from its smallest
robot; one that names links or joints once per robot, and two reductions of the same hypothesis that end on
the same shape of file (:func:`skeleton`: the joint tree, its types and the signs of its axes) are one
finding, kept from the smaller file.

:func:`reduce_findings` runs them (each bounded by ``max_seconds``) and returns every file of the sets and
of the index (``index.json``, schema ``phasescrew.upstream/1``, and ``README.md``), for one
:func:`~phasescrew._io.write_set`. ``tools/upstream_findings.py`` is the command that regenerates
``reports/upstream/``.
"""

from __future__ import annotations

import importlib
import json
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .. import schemas
from .._io import file_stem, jsonable, write_set
from ..errors import URDFWarning
from ..compare import load_implementation
from ..model.registry import resolve_robot
from ..reference.quantities import NAMES
from .check import shown_entry
from .document import Document
from .render import reproducer_files
from .scripts import PEER_SCRIPTS, supported
from .search import MAX_SECONDS, SAMPLES, OtherDiagnosis, Reduction, reduce_robot

__all__ = ["Candidate", "plan", "skeleton", "reduce_findings", "reduce_one", "SCHEMA", "MAX_SET_BYTES"]

SCHEMA = schemas.UPSTREAM
#: The states of every check, tried in turn until the diagnosis on the original is the matrix's (which used more).
TRY_SAMPLES = (SAMPLES, 32)
#: The largest a committed reproducer set may be (its three files together).
MAX_SET_BYTES = 30_000


@dataclass(frozen=True)
class Candidate:
    """One group to reduce: ``peer``, ``robot``, the ``hypothesis`` that explains ``quantities`` there (the
    matrix's rows, each with its evidence sentence), and whether that hypothesis names links or joints."""

    peer: str
    robot: str
    hypothesis: str
    quantities: tuple
    evidence: dict
    named: bool

    @property
    def quantity(self) -> str:
        """The quantity to reduce: the first of the group's that the peer's script computes."""
        can = supported(self.peer)
        return next((k for k in self.quantities if k in can), self.quantities[0])


def _explaining(entries) -> list[str]:
    return [str(e["hypothesis"]) for e in entries or () if e.get("explains")]


def _top_elsewhere(rows, row, hypothesis: str) -> bool:
    """Whether ``hypothesis`` is the diagnosis shown on another robot's row of the same peer."""
    return any(hypothesis == str((shown_entry(x["diagnosis"]) or {}).get("hypothesis")) for x in rows
               if x["peer"] == row["peer"] and x["robot"] != row["robot"])


def plan(doc: dict) -> list[Candidate]:
    """The groups of ``doc``'s disagreements to reduce (module docstring), in the matrix's order."""
    robots = list(doc["settings"]["robots"])
    rows = [r for r in doc["rows"] if r["status"] == "failed" and r["quantity"] in NAMES and r["peer"] != "phasescrew"]
    tops: dict[str, set] = {}
    for r in rows:
        top = shown_entry(r["diagnosis"])
        if top is not None and top.get("explains"):
            tops.setdefault(r["peer"], set()).add(str(top["hypothesis"]))
    groups: dict = {}
    for r in rows:
        top = shown_entry(r["diagnosis"])
        if top is None or not top.get("explains"):
            continue
        key = str(top["hypothesis"])

        elsewhere = [h for h in _explaining(r["diagnosis"]) if h != key and h in tops[r["peer"]]
                     and _top_elsewhere(rows, r, h)]
        if elsewhere and not _top_elsewhere(rows, r, key):
            key = elsewhere[0]
            top = next(e for e in r["diagnosis"] if e["hypothesis"] == key and e.get("explains"))
        g = groups.setdefault((r["peer"], r["robot"], key), {"quantities": [], "evidence": {}, "named": False})
        g["quantities"].append(r["quantity"])
        g["evidence"][r["quantity"]] = str(top["evidence"])
        g["named"] = g["named"] or top.get("target") is not None
    out = [Candidate(p, rb, h, tuple(g["quantities"]), dict(g["evidence"]), bool(g["named"]))
           for (p, rb, h), g in groups.items()]
    return sorted(out, key=lambda c: (doc["settings"]["peers"].index(c.peer), robots.index(c.robot), c.hypothesis))


def skeleton(text: str) -> str:
    """The shape of a URDF: its joint tree from the root, each joint's type (``R`` revolute or continuous,
    ``P`` prismatic, ``F`` fixed) with ``-`` for an axis with a negative component, and ``*`` for a link
    without ``<inertial>``."""
    doc = Document(text)

    def node(link: str) -> str:
        mark = "" if doc.links()[link].find("inertial") is not None else "*"
        kids = []
        for j in doc.child_joints(link):
            kind = {"revolute": "R", "continuous": "R", "prismatic": "P", "fixed": "F"}.get(doc.kind(j), "?")
            axis = j.find("axis")
            if axis is not None and any(float(x) < 0 for x in axis.get("xyz", "1 0 0").split()):
                kind += "-"
            kids.append(kind + node(doc.child_of(j)))
        return mark + ("(" + ",".join(sorted(kids)) + ")" if kids else "")
    return node(doc.root_link())


def _size(robot: str) -> tuple:
    """``(moving joints, links)`` of a robot (the smaller is reduced first)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        chain = resolve_robot(robot)
    return chain.dof, Document(chain.urdf_text).counts()[0]


def _chosen(candidates: list[Candidate]) -> list[Candidate]:
    """One candidate per peer and unnamed hypothesis (the smallest robot), every named one."""
    out: list[Candidate] = []
    seen: dict[tuple, Candidate] = {}
    for c in candidates:
        if c.named:
            out.append(c)
            continue
        key = (c.peer, c.hypothesis)
        if key not in seen or _size(c.robot) < _size(seen[key].robot):
            seen[key] = c
    return [c for c in candidates if c.named or seen.get((c.peer, c.hypothesis)) is c]


def _as_planned(c: Candidate, max_seconds: float, seed: int) -> Reduction:
    """The reduction of ``c`` on the fewest states (:data:`TRY_SAMPLES`) on which the original's diagnosis is
    the matrix's."""
    impl = load_implementation(c.peer)
    for n in TRY_SAMPLES[:-1]:
        try:
            return reduce_robot(c.robot, impl, quantity=c.quantity, seed=seed, max_seconds=max_seconds, samples=n,
                                expect=c.hypothesis)
        except OtherDiagnosis:
            continue
    return reduce_robot(c.robot, impl, quantity=c.quantity, seed=seed, max_seconds=max_seconds,
                        samples=TRY_SAMPLES[-1], expect=c.hypothesis)


def reduce_one(candidate: Candidate, *, max_seconds: float = MAX_SECONDS, seed: int = 0) -> dict:
    """Reduce one candidate and make its set: a record (JSON-able) with the set's ``files`` and the index entry's
    fields, or ``{"error": reason}`` when it could not be made (the index says so)."""
    c = candidate
    t0, cpu0 = time.perf_counter(), time.process_time()
    try:
        reduction = _as_planned(c, max_seconds, seed)
        reduced_in, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        adapter = importlib.import_module(f"phasescrew.peers.{c.peer}")
        made = reproducer_files(reduction, peer=c.peer, adapter=adapter)
    except Exception as exc:  # noqa: BLE001 - one finding that cannot be made is listed with its reason
        return {"error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:500]}",
                "seconds": round(time.perf_counter() - t0, 1)}
    r, sig = reduction, reduction.after.signature
    assert sig is not None
    assert r.before.signature is not None
    links, joints, moving = r.counts
    size = sum(len(t.encode("utf-8")) for t in made.files.values())
    return {"files": dict(made.files), "peer_version": str(adapter.peer_version()), "hypothesis": sig.hypothesis,
            "quantity": r.quantity, "evidence": sig.evidence, "links": links, "joints": joints,
            "moving_joints": moving, "bytes": size, "reduction_seconds": round(reduced_in, 1),
            "reduction_cpu_seconds": round(cpu, 1),
            "seconds": round(time.perf_counter() - t0, 1), "checks": r.checks, "steps": len(r.steps),
            "stopped": r.stopped, "expected": made.example.source, "script_exit": made.exit_code,
            "skeleton": skeleton(r.text), "local": bool(r.before.signature.targets), "targets": sorted(sig.targets),
            "original": {"links": r.original_counts[0], "joints": r.original_counts[1],
                         "moving_joints": r.original_counts[2]}}


def _cell(c: Candidate) -> dict:
    return {"robot": c.robot, "quantities": list(c.quantities), "hypothesis": c.hypothesis,
            "evidence": c.evidence[c.quantities[0]]}


def reduce_findings(doc: dict, *, max_seconds: float = MAX_SECONDS, seed: int = 0,
                    on_finding: Callable | None = None, cache=None) -> tuple[dict, list[dict]]:
    """``(files, entries)``: every file of the reproducer sets and the index (relative path -> text), and the
    index's entries. ``on_finding(candidate, i, n)`` before each reduction; ``cache``: a folder where each
    candidate's record is kept (and read back on the next run: delete it to start over)."""
    candidates = plan(doc)
    todo = [c for c in _chosen(candidates) if c.peer in PEER_SCRIPTS]
    done: list[tuple[Candidate, dict]] = []
    for i, c in enumerate(todo):
        if on_finding is not None:
            on_finding(c, i, len(todo))
        path = None if cache is None else Path(cache) / f"{file_stem(f'{c.peer}--{c.robot}--{c.hypothesis}')}.json"
        if path is not None and path.is_file():
            record = json.loads(path.read_text(encoding="utf-8"))
        else:
            record = reduce_one(c, max_seconds=max_seconds, seed=seed)
            if path is not None and "error" not in record:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(json.dumps(jsonable(record)), encoding="utf-8")
        done.append((c, record))
    kept: list[dict] = []
    failed = []
    for c, record in done:
        if "error" in record or record["bytes"] > MAX_SET_BYTES:
            reason = record.get("error") or f"the set is {record['bytes']} bytes, over {MAX_SET_BYTES}"
            failed.append({**_cell(c), "peer": c.peer, "reason": reason})
            continue
        same = next((k for k in kept if k["peer"] == c.peer and k["candidate"].hypothesis == c.hypothesis
                     and k["skeleton"] == record["skeleton"]), None)
        entry = {"peer": c.peer, "candidate": c, **record}
        if same is None:
            entry["cells"] = [c]
            kept.append(entry)
        elif record["bytes"] < same["bytes"]:
            entry["cells"] = same["cells"] + [c]
            kept[kept.index(same)] = entry
        else:
            same["cells"].append(c)
    listed = {id(x) for k in kept for x in k["cells"]} | {id(c) for c, r in done if "error" in r or
                                                         r["bytes"] > MAX_SET_BYTES}
    for c in candidates:                    # the unnamed groups not reduced: listed under their finding
        owner = next((k for k in kept if k["peer"] == c.peer and k["candidate"].hypothesis == c.hypothesis), None)
        if owner is not None and not c.named and id(c) not in listed:
            owner["cells"].append(c)
    files: dict = {}
    entries = []
    for k in kept:
        c = k.pop("candidate")
        name = file_stem(f"{c.robot}-{c.hypothesis.replace('+', '-and-')}")
        folder = f"{c.peer}/{name}"
        for fname, text in k.pop("files").items():
            files[f"{folder}/{fname}"] = text
        entries.append({"peer": c.peer, "finding": name, "path": folder, "reduced_from": c.robot,
                        **{key: v for key, v in k.items() if key not in ("peer", "cells")},
                        "cells": [_cell(x) for x in k["cells"]]})
    index = {"schema": SCHEMA, "matrix": {"settings": doc["settings"], "versions": doc["versions"],
                                          "peers": doc["peers"]},
             "skipped_peers": sorted({c.peer for c in candidates} - set(PEER_SCRIPTS)), "findings": entries,
             "not_reduced": failed}
    files["index.json"] = json.dumps(jsonable(index), indent=1, allow_nan=False) + "\n"
    files["README.md"] = index_markdown(entries, doc, failed)
    return files, entries


def index_markdown(entries: list[dict], doc: dict, failed: list[dict] | None = None) -> str:
    """The index a person reads: one row per finding, and the matrix cells each one reproduces."""
    lines = ["# Upstream reproducers of the conformance matrix's findings", "",
             "Every disagreement of the committed conformance matrix (`reports/conformance/conformance.json`) that a "
             "peer's behaviour explains, cut down by `phasescrew reduce` to a small URDF and a script in the peer's "
             "own API (`reproduce.py` exits 1 while the bug is there). Regenerate with "
             "`python tools/upstream_findings.py` (docs: *Reporting a bug upstream*).", "",
             "| peer | finding | diagnosis | moving joints | links | bytes | reduction | cells |",
             "|---|---|---|---|---|---|---|---|"]
    for e in entries:
        cells = "; ".join(f"`{c['robot']}` {', '.join(c['quantities'])}" for c in e["cells"])
        lines.append(f"| {e['peer']} {e['peer_version']} | [{e['finding']}]({e['path']}/REPORT.md) | "
                     f"{e['hypothesis']} ({e['quantity']}) | {e['moving_joints']} | {e['links']} | {e['bytes']} | "
                     f"{e['reduction_seconds']:.0f} s, {e['checks']} checks | {cells} |")
    if failed:
        lines += ["", "Not reduced:", ""] + [f"- {f['peer']} on `{f['robot']}` ({f['hypothesis']}): {f['reason']}"
                                             for f in failed]
    lines += ["", f"Matrix: {doc['settings']['samples']} states per robot, seed {doc['settings']['seed']}, "
              f"Pinocchio {doc['versions'].get('pinocchio')}.", ""]
    return "\n".join(lines)


def write_findings(files: dict, out_dir) -> list[Path]:
    """Write every file of :func:`reduce_findings` under ``out_dir`` as one set (and remove the sets of a
    previous run that this one does not replace)."""
    out = Path(out_dir)
    written = write_set({out / k: v for k, v in files.items()})
    keep = {p.resolve() for p in written}
    for old in sorted(out.glob("*/*/*")):
        if old.is_file() and old.resolve() not in keep and old.name in ("REPORT.md", "reduced.urdf", "reproduce.py"):
            old.unlink()
    for folder in sorted(out.glob("*/*"), reverse=True):
        if folder.is_dir() and not any(folder.iterdir()):
            folder.rmdir()
    return written


__all__ += ["write_findings", "index_markdown"]
