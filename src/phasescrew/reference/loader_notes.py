"""What Pinocchio's URDF loader (urdfdom) does with a file phasescrew rejects or warns about.

:func:`pinocchio_notes` loads the same URDF text with
``pinocchio.buildModelFromXML`` and returns one-line notes for a report:
whether Pinocchio loads it (joints, ``nq``, ``nv``) or refuses it (its
message, with the urdfdom log lines it printed), and where its model differs
from phasescrew's in a way a user must know -- a malformed ``<inertial>``
loaded as massless, a link that is the child of two joints, a zero axis, a
negative mass, an unphysical inertia loaded unchecked, dropped links,
different joint sets or body masses.

This is comparison code: it imports Pinocchio (lazily); the engine never does.
urdfdom writes its log to the C-level stdout/stderr; the notes capture it
(file descriptors 1 and 2 are redirected for the duration of the call), so
nothing is printed.
"""

from __future__ import annotations

import math
import warnings
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

from .._text import names_plus
from ..errors import URDFError, URDFWarning
from ._capture import captured_output as _captured_output, log_lines as _log_lines
from .footprint import MODEL_BYTES_PER_PAIR, memory_available, model_bytes, with_parse_stack
from ..model import urdf as _urdf
from ..model import read_source
from ..model.load import load_urdf

__all__ = ["pinocchio_notes"]

_MAX_LOG_NOTES = 3


def pinocchio_notes(source, *, text: str | None = None) -> list[str]:
    """One-line notes on what Pinocchio does with the URDF ``source`` (a path or a label).

    ``text`` is the URDF text (read from ``source`` when ``None``). Never
    raises: any failure becomes a note.
    """
    try:
        return _notes(source, text)
    except Exception as exc:  # noqa: BLE001 - the contract is "never raises"
        return [f"Pinocchio notes unavailable: {type(exc).__name__}: {exc}"]


# --------------------------------------------------------------------------- helpers

class _Scan:
    """A lenient scan of the XML (defusedxml, DTDs forbidden): links and joints as written."""

    def __init__(self, text: str) -> None:
        from defusedxml.ElementTree import fromstring
        self.ok = False
        self.links: dict[str, dict] = {}
        self.joints: list[dict] = []
        try:
            root = fromstring(text, forbid_dtd=True, forbid_entities=True, forbid_external=True)
        except Exception:  # noqa: BLE001 - any unreadable XML: nothing to scan
            return
        self.ok = True
        for el in root.findall("link"):
            mass = None
            inertial = el.find("inertial")
            if inertial is not None and inertial.find("mass") is not None:
                mass = _float(inertial.find("mass").get("value"))
            self.links.setdefault(el.get("name") or "", {"mass": mass, "inertial": inertial is not None})
        for el in root.findall("joint"):
            axis_el = el.find("axis")
            mimic_el = el.find("mimic")
            p, c = el.find("parent"), el.find("child")
            self.joints.append({
                "name": el.get("name") or "", "type": el.get("type") or "",
                "parent": p.get("link") if p is not None else None,
                "child": c.get("link") if c is not None else None,
                "axis": None if axis_el is None else (axis_el.get("xyz"),),
                "mimic": None if mimic_el is None else mimic_el.get("joint"),
            })

    def parents_of(self) -> dict[str, list[str]]:
        out: dict[str, list[str]] = {}
        for j in self.joints:
            if j["child"] is not None:
                out.setdefault(j["child"], []).append(j["name"])
        return out

    def body_joint(self, link: str) -> str | None:
        """The moving joint whose body holds ``link`` (walking up fixed joints), None if on the base."""
        by_child = {j["child"]: j for j in self.joints}
        seen = set()
        while link in by_child and link not in seen:
            seen.add(link)
            j = by_child[link]
            if j["type"] != "fixed":
                return j["name"]
            link = j["parent"]
        return None


def _float(text) -> float | None:
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


# --------------------------------------------------------------------------- the notes

@dataclass
class _Loaded:
    """One file as both loaders read it: phasescrew's chain (lenient; or its error), Pinocchio's model (or its
    error), what urdfdom logged, and the scan of the XML."""

    pin: Any
    model: Any
    pin_error: BaseException | None
    ours: Any
    ours_error: URDFError | None
    diagnostics: tuple[str, ...]
    log: list[str]
    scan: _Scan
    pin_names: list[str] = field(default_factory=list)
    explained: set[str] = field(default_factory=set)       # the log lines a note already says


def _notes(source, text: str | None) -> list[str]:
    """The notes, in the order of the steps below: the summary, then each difference found."""
    loaded = _load(source, text)
    if isinstance(loaded, list):
        return loaded
    notes = [_summary(loaded)]
    for step in (_unparsed_inertials, _multi_parent_links, _zero_axes, _negative_masses, _planar_axes, _mimics,
                 _from_our_warnings, _dropped_links, _differences, _rest_of_log):
        notes += step(loaded)
    if len(notes) == 1 and loaded.ours is not None:
        notes.append("no difference from phasescrew in joints or body masses")
    return notes


def _load(source, text: str | None) -> _Loaded | list[str]:
    """Both loaders on the file, or the one note that ends it (unreadable, too large, no Pinocchio, refused)."""
    if text is None:
        try:
            text, _file = read_source(source)
        except URDFError as exc:
            return [f"not given to Pinocchio: {exc.reason}"]
    if len(text) > _urdf.MAX_BYTES:
        return [f"not given to Pinocchio: over the {_urdf.MAX_BYTES}-byte cap"]
    try:
        import pinocchio as pin
    except ImportError:
        return ["Pinocchio is not installed: no comparison with its loader"]
    ours = ours_error = None                 # phasescrew's view (lenient), for the differences
    diagnostics: tuple[str, ...] = ()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        try:
            ours = load_urdf(text)
            diagnostics = ours.diagnostics
        except URDFError as exc:
            ours_error = exc

    # Pinocchio's model of a deep tree is O(joints x depth) bytes: not built when it cannot fit.
    links = text.count("<link")
    need = model_bytes(ours) if ours is not None else MODEL_BYTES_PER_PAIR * links * (links + 1) // 2
    available = memory_available()
    if available is not None and need > available:
        return [f"not given to Pinocchio: its model of this tree would need about {need / 2 ** 30:.3g} GiB, more "
                f"than this process may take ({max(available, 0) / 2 ** 30:.3g} GiB)"]
    model, pin_error = None, None
    with _captured_output() as captured:
        try:
            model = with_parse_stack(text, pin.buildModelFromXML, text)
        except Exception as exc:  # noqa: BLE001 - Pinocchio raises ValueError, RuntimeError, ...
            pin_error = exc
    log = _log_lines("".join(captured))
    if model is None:
        why = f"{type(pin_error).__name__}: {pin_error}".strip()
        detail = f" (urdfdom: {'; '.join(log[:_MAX_LOG_NOTES])})" if log else ""
        verdict = "refuses it too" if ours_error is not None else "refuses it (phasescrew loads it)"
        return [f"Pinocchio {verdict}: {why}{detail}"]
    return _Loaded(pin, model, pin_error, ours, ours_error, diagnostics, log, _Scan(text),
                   [model.names[i] for i in range(1, model.njoints)])


def _summary(x: _Loaded) -> str:
    summary = f"Pinocchio loads it: {len(x.pin_names)} joints, nq={x.model.nq}, nv={x.model.nv}"
    if x.ours_error is not None:
        summary += f" (phasescrew rejects it: {x.ours_error.reason})"
    return summary


def _unparsed_inertials(x: _Loaded) -> list[str]:
    """1. ``<inertial>`` elements urdfdom could not parse and skipped."""
    notes = []
    for i, line in enumerate(x.log):
        if line.startswith("Could not parse inertial element for Link [") and line.endswith("]"):
            link = line[len("Could not parse inertial element for Link ["):-1]
            why = x.log[i - 1] if i > 0 else "malformed"
            x.explained.update((line, why))
            notes.append(f"link {link!r}: urdfdom could not parse its <inertial> ({why}); "
                         + _loaded_as(x.model, x.scan, link))
    return notes


def _multi_parent_links(x: _Loaded) -> list[str]:
    """2. A link that is the child of two joints."""
    notes = []
    for link, parents in x.scan.parents_of().items():
        if len(parents) > 1:
            counts = Counter(x.pin_names)
            dup = [n for n, k in counts.items() if k > 1]
            missing = [j["name"] for j in x.scan.joints if j["type"] not in ("fixed", "") and j["name"] not in counts]
            extra = f"; its joints are {names_plus(x.pin_names, 12)}" if dup or missing else ""
            if dup:
                extra += f" ({names_plus(dup)} twice"
                extra += f", {names_plus(missing)} missing)" if missing else ")"
            notes.append(f"link {link!r} is the child of joints {names_plus(parents)}: Pinocchio accepts it{extra}")
    return notes


def _zero_axes(x: _Loaded) -> list[str]:
    """3. Zero axes and axes without ``xyz``."""
    notes, model = [], x.model
    for j in x.scan.joints:
        if j["axis"] is None or j["type"] in ("fixed", "floating", "planar"):
            continue
        xyz = j["axis"][0]
        vals = [_float(t) for t in xyz.split()] if xyz is not None else None
        zero = xyz is None or (vals is not None and len(vals) == 3 and all(v == 0.0 for v in vals))
        if zero and model.existJointName(j["name"]):
            jm = model.joints[model.getJointId(j["name"])]
            axis = _joint_axis(jm)
            what = "<axis> without xyz" if xyz is None else f"<axis xyz={xyz!r}>"
            if axis is not None and not any(abs(a) > 0 for a in axis):
                notes.append(f"joint {j['name']!r}: Pinocchio loads {what} as a zero axis "
                             f"({jm.shortname()}): the joint moves nothing and its mass-matrix row is zero")
            else:
                notes.append(f"joint {j['name']!r}: Pinocchio loads {what} as {jm.shortname()} axis {axis}")
    return notes


def _negative_masses(x: _Loaded) -> list[str]:
    """4. Negative masses, loaded as written."""
    notes, model = [], x.model
    for name, info in x.scan.links.items():
        if info["mass"] is not None and info["mass"] < 0:
            joint = x.scan.body_joint(name)
            where = ""
            if joint is not None and model.existJointName(joint):
                where = f" (body of joint {joint!r}: {float(model.inertias[model.getJointId(joint)].mass):g} kg)"
            notes.append(f"link {name!r}: Pinocchio loads the negative mass {info['mass']:g} as written{where}")
    return notes


def _planar_axes(x: _Loaded) -> list[str]:
    """5. Planar joints whose axis is not z: Pinocchio ignores the axis."""
    notes = []
    for j in x.scan.joints:
        if j["type"] == "planar" and x.model.existJointName(j["name"]):
            xyz = j["axis"][0] if j["axis"] is not None else None
            vals = [_float(t) for t in xyz.split()] if xyz is not None else None
            along_z = (vals is not None and len(vals) == 3 and vals[0] == 0.0 and vals[1] == 0.0
                       and vals[2] is not None and vals[2] > 0.0)
            if not along_z:
                what = f"<axis xyz={xyz!r}>" if xyz is not None else "no <axis> (URDF's default normal 1 0 0)"
                notes.append(f"joint {j['name']!r} (planar, {what}): Pinocchio ignores the axis and moves it in "
                             "the joint frame's xy plane; phasescrew in the plane normal to the axis")
    return notes


def _mimics(x: _Loaded) -> list[str]:
    """6. Mimic joints."""
    mimics = [j["name"] for j in x.scan.joints if j["mimic"] is not None and j["type"] != "fixed"]
    if not mimics:
        return []
    return [f"Pinocchio's buildModelFromXML (mimic=False) loads the <mimic> joints {names_plus(mimics)} as "
            "independent joints, as phasescrew does (mimic=True couples them in both)"]


def _from_our_warnings(x: _Loaded) -> list[str]:
    """7. Unphysical inertias and singular mass matrices, from phasescrew's warnings."""
    notes = []
    bad_inertia = [d for d in x.diagnostics if "inertia is not positive" in d or "triangle inequality" in d]
    if bad_inertia:
        notes.append(f"Pinocchio loads the {len(bad_inertia)} unphysical inertia(s) phasescrew warns about "
                     "as written: it does not check inertia validity")
    if any("massless subtree" in d for d in x.diagnostics):
        joints = x.ours.singular_joints if x.ours is not None else ()
        notes.append(f"Pinocchio loads the massless subtree(s) of {names_plus(joints)} too: its mass matrix "
                     "is singular there as well (no armature in a URDF)")
    return notes


def _dropped_links(x: _Loaded) -> list[str]:
    """8. Links Pinocchio dropped (not below its root)."""
    bodies = {f.name for f in x.model.frames if f.type == x.pin.FrameType.BODY}
    dropped = [name for name in x.scan.links if name and name not in bodies]
    if dropped and x.scan.ok:
        return [f"Pinocchio drops link(s) {names_plus(dropped)}: they are not in its model"]
    return []


def _differences(x: _Loaded) -> list[str]:
    """9. Differences from phasescrew's chain: joint sets and body masses."""
    if x.ours is None:
        return []
    notes, model = [], x.model
    mine, theirs = set(x.ours.joint_names), set(x.pin_names)
    if mine != theirs:
        notes.append(f"joint sets differ: only Pinocchio has {names_plus(sorted(theirs - mine)) or '-'}; "
                     f"only phasescrew has {names_plus(sorted(mine - theirs)) or '-'}")
    for k, name in enumerate(x.ours.joint_names):
        if model.existJointName(name):
            m_pin = float(model.inertias[model.getJointId(name)].mass)
            m_our = float(x.ours.masses[k])
            if not math.isclose(m_pin, m_our, rel_tol=1e-9, abs_tol=1e-12):
                notes.append(f"joint {name!r}: body mass {m_pin:g} kg in Pinocchio, {m_our:g} kg in phasescrew")
    return notes


def _rest_of_log(x: _Loaded) -> list[str]:
    """10. Anything else urdfdom logged."""
    rest = [line for line in x.log if line not in x.explained]
    if not rest:
        return []
    more = f" (+{len(rest) - _MAX_LOG_NOTES} more)" if len(rest) > _MAX_LOG_NOTES else ""
    return ["urdfdom logged: " + "; ".join(rest[:_MAX_LOG_NOTES]) + more]


def _joint_axis(jm):
    try:
        return tuple(float(a) for a in jm.extract().axis)
    except Exception:  # noqa: BLE001 - joints without an axis attribute (RX, RZ, ...)
        return None


def _loaded_as(model, scan: _Scan, link: str) -> str:
    """How Pinocchio loaded ``link``: the body of the moving joint that carries it."""
    joint = scan.body_joint(link)
    if joint is None:
        return "the link is fixed to the base (it plays no role in the dynamics)"
    if not model.existJointName(joint):
        return f"joint {joint!r} is not in Pinocchio's model"
    inertia = model.inertias[model.getJointId(joint)]
    m = float(inertia.mass)
    rot_zero = not bool((abs(inertia.inertia) > 0).any())
    if m == 0.0:
        return f"Pinocchio loads it as massless (body of joint {joint!r}: mass 0)"
    return (f"Pinocchio loads the body of joint {joint!r} with mass {m:g} kg"
            + (" and a zero rotational inertia" if rot_zero else ""))
