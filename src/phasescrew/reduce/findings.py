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

from .._io import file_stem, jsonable, write_set
from ..errors import URDFWarning
from ..harness import load_implementation
from ..model.registry import resolve_robot
from ..reference.quantities import NAMES
from .check import shown_entry
from .document import Document
from .render import reproducer_files
from .scripts import PEER_SCRIPTS, supported
from .search import MAX_SECONDS, reduce_robot

__all__ = ["Candidate", "plan", "skeleton", "reduce_findings", "SCHEMA", "MAX_SET_BYTES"]

SCHEMA = "phasescrew.upstream/1"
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


def plan(doc: dict) -> list[Candidate]:
    """The groups of ``doc``'s disagreements to reduce (module docstring), in the matrix's order."""
    robots = list(doc["settings"]["robots"])
    rows = [r for r in doc["rows"] if r["status"] == "failed" and r["quantity"] in NAMES and r["peer"] != "phasescrew"]
    tops = {}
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

        def top_elsewhere(h: str) -> bool:
            return any(h == str((shown_entry(x["diagnosis"]) or {}).get("hypothesis")) for x in rows
                       if x["peer"] == r["peer"] and x["robot"] != r["robot"])
        elsewhere = [h for h in _explaining(r["diagnosis"]) if h != key and h in tops[r["peer"]] and top_elsewhere(h)]
        if elsewhere and not top_elsewhere(key):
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
    out, seen = [], {}
    for c in candidates:
        if c.named:
            out.append(c)
            continue
        key = (c.peer, c.hypothesis)
        if key not in seen or _size(c.robot) < _size(seen[key].robot):
            seen[key] = c
    return [c for c in candidates if c.named or seen.get((c.peer, c.hypothesis)) is c]


def reduce_findings(doc: dict, *, max_seconds: float = MAX_SECONDS, seed: int = 0,
                    on_finding: Callable | None = None) -> tuple[dict, list[dict]]:
    """``(files, entries)``: every file of the reproducer sets and the index (relative path -> text), and the
    index's entries. ``on_finding(candidate, i, n)`` before each reduction."""
    candidates = plan(doc)
    todo = [c for c in _chosen(candidates) if c.peer in PEER_SCRIPTS]
    done: list[dict] = []
    for i, c in enumerate(todo):
        if on_finding is not None:
            on_finding(c, i, len(todo))
        impl = load_implementation(c.peer)
        t0 = time.perf_counter()
        reduction = reduce_robot(c.robot, impl, quantity=c.quantity, seed=seed, max_seconds=max_seconds)
        adapter = importlib.import_module(f"phasescrew.peers.{c.peer}")
        made = reproducer_files(reduction, peer=c.peer, adapter=adapter)
        done.append({"candidate": c, "reduction": reduction, "made": made, "skeleton": skeleton(reduction.text),
                     "seconds": time.perf_counter() - t0, "version": str(adapter.peer_version())})
    kept: list[dict] = []
    for d in done:
        c = d["candidate"]
        same = next((k for k in kept if k["candidate"].peer == c.peer and k["candidate"].hypothesis == c.hypothesis
                     and k["skeleton"] == d["skeleton"]), None)
        if same is None:
            d["cells"] = [c]
            kept.append(d)
        elif len(d["reduction"].text) < len(same["reduction"].text):
            d["cells"] = same["cells"] + [c]
            kept[kept.index(same)] = d
        else:
            same["cells"].append(c)
    for c in candidates:                    # the unnamed groups not reduced: listed under their finding
        owner = next((k for k in kept if k["candidate"].peer == c.peer and k["candidate"].hypothesis == c.hypothesis),
                     None)
        if owner is not None and c not in owner["cells"]:
            owner["cells"].append(c)
    files: dict = {}
    entries = []
    for d in kept:
        c, r, made = d["candidate"], d["reduction"], d["made"]
        name = file_stem(f"{c.robot}-{c.hypothesis.replace('+', '-and-')}")
        folder = f"{c.peer}/{name}"
        size = sum(len(t.encode("utf-8")) for t in made.files.values())
        if size > MAX_SET_BYTES:
            raise RuntimeError(f"the reproducer set {folder} is {size} bytes, over {MAX_SET_BYTES}")
        for fname, text in made.files.items():
            files[f"{folder}/{fname}"] = text
        links, joints, moving = r.counts
        entries.append({
            "peer": c.peer, "peer_version": d["version"], "finding": name, "path": folder,
            "hypothesis": r.after.signature.hypothesis, "quantity": r.quantity, "reduced_from": c.robot,
            "evidence": r.after.signature.evidence, "links": links, "joints": joints, "moving_joints": moving,
            "bytes": size, "reduction_seconds": round(d["seconds"], 1), "checks": r.checks, "steps": len(r.steps),
            "stopped": r.stopped, "expected": made.example.source, "script_exit": made.exit_code,
            "skeleton": d["skeleton"],
            "cells": [{"robot": x.robot, "quantities": list(x.quantities), "hypothesis": x.hypothesis,
                       "evidence": x.evidence[x.quantities[0]]} for x in d["cells"]],
        })
    index = {"schema": SCHEMA, "matrix": {"settings": doc["settings"], "versions": doc["versions"],
                                          "peers": doc["peers"]},
             "skipped_peers": sorted({c.peer for c in candidates} - set(PEER_SCRIPTS)), "findings": entries}
    files["index.json"] = json.dumps(jsonable(index), indent=1, allow_nan=False) + "\n"
    files["README.md"] = index_markdown(entries, doc)
    return files, entries


def index_markdown(entries: list[dict], doc: dict) -> str:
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
