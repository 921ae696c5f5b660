"""Sweep every MJCF file that gymnasium and dm_control ship: read three ways and checked (not a test: minutes).

    PYTHONPATH=src python tools/mjcf_sweep.py [--samples 20] [--json reports/mjcf/sweep.json] [--md reports/mjcf/sweep.md]

For every ``.xml`` file under the installed ``gymnasium`` and ``dm_control`` packages whose root is ``<mujoco>``:

1. MuJoCo compiles it (``MjModel.from_xml_path``) or not (the file is then counted and left out: an include
   fragment, a missing asset);
2. phasescrew reads it (:func:`phasescrew.load_mjcf`) or refuses it, with the reason;
3. the reading against MuJoCo's compiled model, body by body (:func:`phasescrew.peers.mjcf_reading.compare_reading`:
   mass, centre of mass, inertia, joint axes and anchors, the tree), its worst relative error;
4. phasescrew's engine against the reference (Pinocchio's algorithms on that reading), every quantity;
5. MuJoCo's own row (the ``mujoco`` adapter on the file) and Pinocchio's own MJCF reader (``pinocchio-mjcf``):
   agrees, disagrees (with the explained cause), or refuses (with its message).

Writes the JSON summary and a Markdown table (the docs' table, ``docs/mjcf.md``, includes it), and, first, the
conversion fidelity of MuJoCo's URDF -> MJCF conversion on validate's default robots (``conversion.json``,
``conversion.md`` beside them). Nothing is downloaded: the files are the installed packages' (the ``mjcf`` extra)
and example-robot-data's.
"""

from __future__ import annotations

import argparse
import importlib
import json
import time
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path



def _files() -> list[tuple[str, Path]]:
    out = []
    for package in ("gymnasium", "dm_control"):
        try:
            root = Path(importlib.import_module(package).__file__).parent
        except ImportError:
            continue
        for path in sorted(root.rglob("*.xml")):
            try:
                if ET.parse(path).getroot().tag == "mujoco":
                    out.append((f"{package}/{path.relative_to(root).as_posix()}", path))
            except ET.ParseError:
                continue
    return out


def _row(report) -> dict:
    failed = [k for k, r in report.quantities.items() if r.status.value == "failed"]
    errors = [k for k, r in report.quantities.items() if r.status.value == "error"]
    worst = max((r.max_rel_error for r in report.quantities.values() if r.max_rel_error is not None), default=None)
    out = {"passed": bool(report.passed), "worst": worst, "failed": failed, "errors": errors}
    reason = next((r.reason for r in report.quantities.values() if r.status.value == "error" and r.reason), None)
    if reason:
        out["reason"] = " ".join(reason.split())
    cause = next((r.diagnosis[0]["evidence"] for r in report.quantities.values() if r.diagnosis
                  and r.diagnosis[0].get("explains")), None)
    if cause:
        out["cause"] = cause
    return out


def sweep(samples: int) -> dict:
    import mujoco

    import phasescrew as ps
    from phasescrew.conformance.cells import Guarded
    from phasescrew.peers import mujoco as mj_peer
    from phasescrew.peers import pinocchio_mjcf
    from phasescrew.peers.mjcf_reading import compare_reading
    rows = []
    for name, path in _files():
        t0 = time.perf_counter()
        row: dict = {"file": name}
        try:
            m = mujoco.MjModel.from_xml_path(str(path))
        except Exception as exc:  # noqa: BLE001 - MuJoCo refuses: not a model on its own
            row["mujoco_compiles"] = False
            row["mujoco_error"] = " ".join(str(exc).split())[:200]
            rows.append(row)
            continue
        row.update(mujoco_compiles=True, nv=int(m.nv), nbody=int(m.nbody - 1))
        try:
            chain = ps.load_mjcf(path)
        except ps.PhasescrewError as exc:
            row["loads"], row["refused"] = False, " ".join(str(exc).split())
            rows.append(row)
            continue
        row["loads"] = True
        cmp = compare_reading(path)
        row["reading"] = {"worst": cmp.worst, "agrees": cmp.agrees(), "bodies": len(cmp.bodies),
                          "disagreeing": [b.body for b in cmp.disagreeing()]}
        if chain.dof:
            row["engine"] = _row(ps.validate(chain, samples=samples, diagnose=False, derivative_samples=4))
            row["mujoco"] = _row(ps.validate(chain, samples=samples, implementation=Guarded(mj_peer), diagnose=False,
                                             derivative_samples=4))
            row["pinocchio_mjcf"] = _row(ps.validate(chain, samples=samples, implementation=Guarded(pinocchio_mjcf)))
        row["seconds"] = round(time.perf_counter() - t0, 2)
        rows.append(row)
        print(name, row.get("reading", {}).get("worst"), row.get("engine", {}).get("worst"), flush=True)
    compiled = [r for r in rows if r.get("mujoco_compiles")]
    moving = [r for r in compiled if r.get("loads") and "engine" in r]
    return {
        "schema": "phasescrew.mjcf_sweep/1",
        "versions": {"phasescrew": ps.__version__, "mujoco": mujoco.__version__,
                     "pinocchio": importlib.import_module("pinocchio").__version__,
                     "gymnasium": _version("gymnasium"), "dm_control": _version("dm_control")},
        "samples": samples,
        "counts": {"files": len(rows), "mujoco_compiles": len(compiled),
                   "loads": sum(bool(r.get("loads")) for r in compiled),
                   "refused": sum(r.get("loads") is False for r in compiled),
                   "reading_agrees": sum(bool(r.get("reading", {}).get("agrees")) for r in compiled),
                   "with_joints": len(moving),
                   "engine_passes": sum(r["engine"]["passed"] for r in moving),
                   "mujoco_passes": sum(r["mujoco"]["passed"] for r in moving),
                   "pinocchio_mjcf_passes": sum(r["pinocchio_mjcf"]["passed"] for r in moving)},
        "worst": {"reading": max((r["reading"]["worst"] for r in compiled if "reading" in r), default=None),
                  "engine": max((r["engine"]["worst"] for r in moving if r["engine"]["worst"] is not None),
                                default=None)},
        "rows": rows,
    }


def _version(package: str) -> str:
    from importlib.metadata import version
    try:
        return version(package.replace("_", "-"))
    except Exception:  # noqa: BLE001
        return "unavailable"


def _cell(r: dict | None) -> str:
    if r is None:
        return "-"
    if r["passed"]:
        return f"✓ {r['worst']:.1e}"
    if r.get("errors") and not r.get("failed"):
        return "refuses: " + r.get("reason", "error").split("raised ", 1)[-1][:160]
    text = f"✗ {r['worst']:.1e}" if r["worst"] is not None else "✗"
    return text + (f": {r['cause'].split('; ', 1)[-1][:220]}" if r.get("cause") else "")


def markdown(doc: dict) -> str:
    c = doc["counts"]
    lines = [f"{c['files']} MJCF files in gymnasium {doc['versions']['gymnasium']} and dm_control "
             f"{doc['versions']['dm_control']}; MuJoCo {doc['versions']['mujoco']} compiles {c['mujoco_compiles']}. "
             f"phasescrew loads {c['loads']} and refuses {c['refused']}; its reading agrees with MuJoCo's compiled "
             f"model body by body on {c['reading_agrees']} (worst {doc['worst']['reading']:.1e}). Of the "
             f"{c['with_joints']} with joints, the engine agrees with the reference on {c['engine_passes']} (worst "
             f"{doc['worst']['engine']:.1e}), MuJoCo on {c['mujoco_passes']}, Pinocchio's own MJCF reader on "
             f"{c['pinocchio_mjcf_passes']} ({doc['samples']} states each).", "",
             "| file | nv | reading vs MjModel | engine | mujoco | pinocchio-mjcf |", "|---|---|---|---|---|---|"]
    for r in doc["rows"]:
        if not r.get("mujoco_compiles"):
            continue
        if not r.get("loads"):
            lines.append(f"| `{r['file']}` | {r['nv']} | refused: {r['refused'][:200]} | - | - | - |")
            continue
        rd = r["reading"]
        reading = f"✓ {rd['worst']:.1e}" if rd["agrees"] else f"✗ {rd['worst']:.1e} ({', '.join(rd['disagreeing'][:4])})"
        lines.append(f"| `{r['file']}` | {r['nv']} | {reading} | {_cell(r.get('engine'))} | {_cell(r.get('mujoco'))} "
                     f"| {_cell(r.get('pinocchio_mjcf'))} |".replace("\n", " "))
    skipped = [r["file"] for r in doc["rows"] if not r.get("mujoco_compiles")]
    lines += ["", f"Not compiled by MuJoCo (fragments included by other files, or missing assets): "
                  f"{', '.join(f'`{s}`' for s in skipped)}.", ""]
    return "\n".join(lines)


def conversions(samples: int) -> tuple[dict, str]:
    """MuJoCo's URDF -> MJCF conversion (its URDF compiler, ``mj_saveLastXML``) of validate's default robots (the
    fixed-base arms of example-robot-data), checked body by body: the JSON and a Markdown summary."""
    import tempfile

    import phasescrew as ps
    from phasescrew.conformance.conversion import check_conversion, mujoco_conversion
    from phasescrew._io import jsonable
    from phasescrew.compare.validate import DEFAULT_ROBOTS
    rows, lines = [], ["| robot | keeps the dynamics | M | g | ID | what the conversion changed |", "|---|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as tmp:
        for name in DEFAULT_ROBOTS:
            chain = ps.load_robot(name)
            if not chain.is_one_dof:
                continue
            try:
                path = mujoco_conversion(chain, Path(tmp) / f"{name}.xml")
            except ValueError as exc:               # MuJoCo's URDF compiler refuses the file
                reason = " ".join(str(exc).split())
                rows.append({"robot": name, "refused": reason})
                lines.append(f"| `{name}` | MuJoCo refuses the URDF: {reason[:120]} | | | | |")
                continue
            report = check_conversion(chain, path, samples=samples)
            rows.append({"robot": name, **report.to_dict()})
            d = report.dynamics
            changed = "; ".join(c.split(" (")[0] if c.startswith("numbers") else c for c in report.changes)
            lines.append(f"| `{name}` | {'yes' if report.keeps_dynamics else 'no'} | {d.get('mass_matrix', 0):.1e} | "
                         f"{d.get('gravity_torque', 0):.1e} | {d.get('inverse_dynamics', 0):.1e} | {changed} |")
        doc = json.loads(_scrub(json.dumps(jsonable(rows)), tmp))   # the converted files by name, not this machine's path
        return ({"schema": "phasescrew.mjcf_conversion/1", "samples": samples, "robots": doc},
                _scrub("\n".join(lines) + "\n", tmp))


def _scrub(text: str, tmp: str | None = None) -> str:
    """``text`` without this machine's paths (a committed report holds none): the packages' folder and the
    conversions' temporary folder are dropped, leaving ``dm_control/...`` and the file name."""
    for package in ("gymnasium", "dm_control"):
        try:
            root = Path(importlib.import_module(package).__file__).parent.parent
        except ImportError:
            continue
        text = text.replace(f"{root}/", "")
    return text.replace(f"{tmp}/", "") if tmp else text


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--json", default="reports/mjcf/sweep.json")
    ap.add_argument("--md", default="reports/mjcf/sweep.md")
    ap.add_argument("--conversions-only", action="store_true", help="only the URDF -> MJCF conversions")
    args = ap.parse_args()
    from phasescrew._io import jsonable
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        conv, conv_md = conversions(args.samples)
        Path(args.json).with_name("conversion.json").write_text(json.dumps(jsonable(conv), indent=1) + "\n",
                                                                encoding="utf-8")
        Path(args.md).with_name("conversion.md").write_text(conv_md, encoding="utf-8")
        if args.conversions_only:
            return 0
        doc = sweep(args.samples)
    Path(args.json).write_text(_scrub(json.dumps(jsonable(doc), indent=1)) + "\n", encoding="utf-8")
    Path(args.md).write_text(_scrub(markdown(doc)), encoding="utf-8")
    print(json.dumps(doc["counts"]), doc["worst"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
