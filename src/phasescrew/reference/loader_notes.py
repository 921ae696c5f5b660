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

from .._text import names_plus
from ..errors import URDFError, URDFWarning
from ._capture import captured_output as _captured_output, log_lines as _log_lines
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

def _notes(source, text: str | None) -> list[str]:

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

    # phasescrew's view (lenient), for the differences.
    ours = ours_error = None
    diagnostics: tuple[str, ...] = ()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        try:
            ours = load_urdf(text)
            diagnostics = ours.diagnostics
        except URDFError as exc:
            ours_error = exc

    model = pin_error = None
    with _captured_output() as captured:
        try:
            model = pin.buildModelFromXML(text)
        except Exception as exc:  # noqa: BLE001 - Pinocchio raises ValueError, RuntimeError, ...
            pin_error = exc
    log = _log_lines("".join(captured))
    scan = _Scan(text)

    notes: list[str] = []
    if model is None:
        why = f"{type(pin_error).__name__}: {pin_error}".strip()
        detail = f" (urdfdom: {'; '.join(log[:_MAX_LOG_NOTES])})" if log else ""
        verdict = "refuses it too" if ours_error is not None else "refuses it (phasescrew loads it)"
        return [f"Pinocchio {verdict}: {why}{detail}"]

    pin_names = [model.names[i] for i in range(1, model.njoints)]
    summary = (f"Pinocchio loads it: {len(pin_names)} joints, nq={model.nq}, nv={model.nv}")
    if ours_error is not None:
        summary += f" (phasescrew rejects it: {ours_error.reason})"
    notes.append(summary)

    explained: set[str] = set()
    # 1. <inertial> elements urdfdom could not parse and skipped.
    for i, line in enumerate(log):
        if line.startswith("Could not parse inertial element for Link [") and line.endswith("]"):
            link = line[len("Could not parse inertial element for Link ["):-1]
            why = log[i - 1] if i > 0 else "malformed"
            explained.update((line, why))
            notes.append(f"link {link!r}: urdfdom could not parse its <inertial> ({why}); "
                         + _loaded_as(model, scan, link))
    # 2. a link that is the child of two joints.
    for link, parents in scan.parents_of().items():
        if len(parents) > 1:
            counts = Counter(pin_names)
            dup = [n for n, k in counts.items() if k > 1]
            missing = [j["name"] for j in scan.joints if j["type"] not in ("fixed", "") and j["name"] not in counts]
            extra = f"; its joints are {names_plus(pin_names, 12)}" if dup or missing else ""
            if dup:
                extra += f" ({names_plus(dup)} twice"
                extra += f", {names_plus(missing)} missing)" if missing else ")"
            notes.append(f"link {link!r} is the child of joints {names_plus(parents)}: Pinocchio accepts it{extra}")
    # 3. zero axes and axes without xyz.
    for j in scan.joints:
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
    # 4. negative masses, loaded as written.
    for name, info in scan.links.items():
        if info["mass"] is not None and info["mass"] < 0:
            joint = scan.body_joint(name)
            where = ""
            if joint is not None and model.existJointName(joint):
                where = f" (body of joint {joint!r}: {float(model.inertias[model.getJointId(joint)].mass):g} kg)"
            notes.append(f"link {name!r}: Pinocchio loads the negative mass {info['mass']:g} as written{where}")
    # 5. planar joints whose axis is not z: Pinocchio ignores the axis.
    for j in scan.joints:
        if j["type"] == "planar" and model.existJointName(j["name"]):
            xyz = j["axis"][0] if j["axis"] is not None else None
            vals = [_float(t) for t in xyz.split()] if xyz is not None else None
            if vals is None or len(vals) != 3 or None in vals or not (vals[0] == vals[1] == 0.0 and vals[2] > 0.0):
                what = f"<axis xyz={xyz!r}>" if xyz is not None else "no <axis> (URDF's default normal 1 0 0)"
                notes.append(f"joint {j['name']!r} (planar, {what}): Pinocchio ignores the axis and moves it in "
                             "the joint frame's xy plane; phasescrew in the plane normal to the axis")
    # 6. mimic joints.
    mimics = [j["name"] for j in scan.joints if j["mimic"] is not None and j["type"] != "fixed"]
    if mimics:
        notes.append(f"Pinocchio's buildModelFromXML (mimic=False) loads the <mimic> joints "
                     f"{names_plus(mimics)} as independent joints, as phasescrew does (mimic=True couples them "
                     "in both)")
    # 7. unphysical inertias and singular mass matrices, from phasescrew's warnings.
    bad_inertia = [d for d in diagnostics if "inertia is not positive" in d or "triangle inequality" in d]
    if bad_inertia:
        notes.append(f"Pinocchio loads the {len(bad_inertia)} unphysical inertia(s) phasescrew warns about "
                     "as written: it does not check inertia validity")
    if any("massless subtree" in d for d in diagnostics):
        joints = ours.singular_joints if ours is not None else ()
        notes.append(f"Pinocchio loads the massless subtree(s) of {names_plus(joints)} too: its mass matrix "
                     "is singular there as well (no armature in a URDF)")
    # 8. links Pinocchio dropped (not below its root).
    bodies = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    dropped = [name for name in scan.links if name and name not in bodies]
    if dropped and scan.ok:
        notes.append(f"Pinocchio drops link(s) {names_plus(dropped)}: they are not in its model")
    # 9. differences from phasescrew's chain: joint sets and body masses.
    if ours is not None:
        mine, theirs = set(ours.joint_names), set(pin_names)
        if mine != theirs:
            notes.append(f"joint sets differ: only Pinocchio has {names_plus(sorted(theirs - mine)) or '-'}; "
                         f"only phasescrew has {names_plus(sorted(mine - theirs)) or '-'}")
        for j, name in enumerate(ours.joint_names):
            if model.existJointName(name):
                m_pin = float(model.inertias[model.getJointId(name)].mass)
                m_our = float(ours.masses[j])
                if not math.isclose(m_pin, m_our, rel_tol=1e-9, abs_tol=1e-12):
                    notes.append(f"joint {name!r}: body mass {m_pin:g} kg in Pinocchio, {m_our:g} kg in phasescrew")
    # 10. anything else urdfdom logged.
    rest = [line for line in log if line not in explained]
    if rest:
        more = f" (+{len(rest) - _MAX_LOG_NOTES} more)" if len(rest) > _MAX_LOG_NOTES else ""
        notes.append("urdfdom logged: " + "; ".join(rest[:_MAX_LOG_NOTES]) + more)
    if len(notes) == 1 and ours is not None:
        notes.append("no difference from phasescrew in joints or body masses")
    return notes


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
