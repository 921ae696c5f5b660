"""URDF mutations for the fuzzers: plain functions of a ``random.Random``, so that the suite's fuzzer
(hypothesis hands it a seeded ``Random`` that shrinks) and the acceptance campaign
(``tools/fuzz_campaign.py``, 10,000 mutants; the suite's fuzzer is ``tests/model/test_urdf_fuzz.py``) apply the same mutations.

:func:`mutate` applies one to three mutations to a valid URDF text and
returns ``str`` or ``bytes`` (the encoding mutations produce bytes, as a
file would hold). The classes (:data:`CLASSES`):

* ``element``: drop, duplicate, move or rename an element, drop an
  attribute, set one to junk, add one, change a joint's type;
* ``text``: replace a number by junk, truncate, insert stray markup;
* ``magnitude``: a number replaced by a huge or tiny one (``1e300``,
  ``-1e-320``, values at the loader's bounds) or scaled by ``10**k``,
  ``|k| <= 330``;
* ``space``: a non-ASCII space (U+00A0, U+3000, U+2003, U+0085, ...) inside
  or around a number;
* ``codec``: an XML declaration naming a codec (``rot13``, ``base64``, ``hex``,
  ``zlib``, ``bz2``, ``uu``, ``quopri``, ``punycode``, ``utf-16``, undefined
  names, ...), the text encoded in that codec or another;
* ``bom``: a byte-order mark that may contradict the encoding of the bytes
  and the declaration; stray non-UTF-8 bytes.

:func:`physics` checks what a load without any warning promises
(:mod:`phasescrew.model.checks`): finite mass matrix and gravity torque,
the mass matrix symmetric and positive semi-definite up to rounding and
the loader's inertia tolerance.
"""

from __future__ import annotations

import codecs
import copy
import math
import random
import re
import time
import warnings
from xml.etree import ElementTree as ET

import numpy as np

from .. import engine
from ..errors import URDFWarning
from ..model import checks
from ..model import urdf as urdf_mod
from ..model.load import load_urdf

JUNK = ["", " ", "nan", "inf", "-inf", "1,5", "1_0", "abc", "1e999", "1e300", "-1e300", "-1", "0", "0 0", "0 0 0",
        "1 2 3 4", "${x}", "$(find p)", "\u0661", "0x10", "-0", "1e-320", "+.5e+2", "\u00e9", "j1", "link0"]
TAGS = ["link", "joint", "inertial", "inertia", "mass", "origin", "axis", "limit", "mimic", "parent", "child",
        "robot", "visual", "banana"]
ATTRS = ["name", "type", "link", "xyz", "rpy", "value", "ixx", "ixy", "izz", "lower", "upper", "joint"]
STRAY = ["<", ">", "&", "&amp;", "\x00", "]]>", "<!DOCTYPE r>", "<!-- -->", "<?pi x?>", '"', "</link>", "<link>",
         "<xacro:if/>", "\ud800", "\n", "<![CDATA[x]]>"]
HUGE_TINY = ["1e300", "-1e300", "1.7e308", "1e200", "1e160", "1e154", "1e100", "1e51", "1e50", "1.1e50", "1e49",
             "1e22", "1e21", "1e10", "1e9", "1.5e9", "1e7", "1e6", "1.0001e6", "1e-9", "1e-50", "1e-100", "1e-300",
             "2.2e-308", "2e-308", "1e-320", "-1e-320", "5e-324", "1e-400", "0.0"]
SPACES = ["\u00a0", "\u3000", "\u2003", "\u0085", "\u2028", "\u2029", "\u1680", "\u202f", "\u205f", "\u2000",
          "\u200b", "\ufeff", "\u180e", "\x1c", "\x1f", "\f", "\v"]
CODECS = ["rot13", "rot_13", "base64", "base64_codec", "hex", "zlib", "bz2", "uu", "quopri", "punycode", "idna",
          "undefined", "unicode_escape", "raw_unicode_escape", "utf-7", "utf-16", "utf-16-le", "utf-32", "cp037",
          "latin-1", "ascii", "utf-8", "UTF8", "utf_8_sig", "koi8-r", "shift_jis", "hz", "mbcs", "nosuch",
          "x-unknown", "palmos", "cp1252", "iso2022_jp"]
BOMS = [b"", codecs.BOM_UTF8, codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE, codecs.BOM_UTF32_LE, codecs.BOM_UTF32_BE]
BODY_CODECS = ["utf-8", "utf-16-le", "utf-16-be", "utf-32-le", "utf-32-be", "latin-1"]
CLASSES = ("element", "text", "magnitude", "space", "codec", "bom")
EPS = np.finfo(float).eps
_NUM = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
_DECL = re.compile(r"^\s*<\?xml[^>]*\?>\s*")


def element_mutation(text: str, rng: random.Random) -> str:
    root = ET.fromstring(text)
    elements = list(root.iter())
    parents = {child: parent for parent in elements for child in parent}
    el = rng.choice(elements)
    op = rng.choice(["drop", "duplicate", "move", "rename", "drop_attr", "junk_attr", "new_attr", "joint_type"])
    parent = parents.get(el)
    if op == "drop" and parent is not None:
        parent.remove(el)
    elif op == "duplicate" and parent is not None:
        parent.insert(list(parent).index(el), copy.deepcopy(el))
    elif op == "move" and parent is not None:
        target = rng.choice(elements)
        if target is not el and el not in list(target.iter()):
            parent.remove(el)
            target.append(el)
    elif op == "rename":
        el.tag = rng.choice(TAGS)
    elif op == "drop_attr" and el.attrib:
        del el.attrib[rng.choice(sorted(el.attrib))]
    elif op == "junk_attr" and el.attrib:
        el.set(rng.choice(sorted(el.attrib)), rng.choice(JUNK))
    elif op == "new_attr":
        el.set(rng.choice(ATTRS), rng.choice(JUNK))
    elif op == "joint_type":
        joints = root.findall("joint")
        if joints:
            rng.choice(joints).set("type", rng.choice(
                ["floating", "planar", "banana", "", "fixed", "revolute", "continuous", "prismatic"]))
    return ET.tostring(root, encoding="unicode")


def _number_span(text: str, rng: random.Random):
    spans = [m.span() for m in _NUM.finditer(text)]
    return rng.choice(spans) if spans else None


def text_mutation(text: str, rng: random.Random) -> str:
    op = rng.choice(["number", "number", "truncate", "insert"])
    if op == "number":
        span = _number_span(text, rng)
        return text if span is None else text[:span[0]] + rng.choice(JUNK) + text[span[1]:]
    cut = rng.randint(0, len(text))
    if op == "truncate":
        return text[:cut]
    return text[:cut] + rng.choice(STRAY) + text[cut:]


def magnitude_mutation(text: str, rng: random.Random) -> str:
    """One to three numbers replaced by a huge or tiny one, or scaled by a power of ten."""
    for _ in range(rng.randint(1, 3)):
        span = _number_span(text, rng)
        if span is None:
            return text
        a, b = span
        if rng.random() < 0.5:
            new = rng.choice(HUGE_TINY)
        else:
            try:
                value = float(text[a:b]) or 1.0
            except ValueError:
                value = 1.0
            value = value if math.isfinite(value) else 1.0          # a number made 1e999 before
            mantissa, _, exponent = f"{value:.6e}".partition("e")     # scaled as text: 1e400 stays 1e400
            new = f"{mantissa}e{int(exponent) + rng.randint(-330, 330)}"
        text = text[:a] + new + text[b:]
    return text


def space_mutation(text: str, rng: random.Random) -> str:
    """A non-ASCII space inside a number, between the numbers of a vector, or around one."""
    span = _number_span(text, rng)
    if span is None:
        return text
    a, b = span
    at = rng.choice([a, b, rng.randint(a, b)])
    sp = rng.choice(SPACES)
    if rng.random() < 0.5 and text[b:b + 1] == " ":           # replace the separating ASCII space
        return text[:b] + sp + text[b + 1:]
    return text[:at] + sp + text[at:]


def codec_mutation(text: str, rng: random.Random) -> bytes:
    """An XML declaration naming a codec; the bytes in that codec, in UTF-8 or in another one."""
    name = rng.choice(CODECS)
    body = _DECL.sub("", text, count=1)
    decl = f'<?xml version="1.0" encoding="{name}"?>\n'
    full = decl + body if rng.random() < 0.9 else body.replace("<robot", decl + "<robot", 1)   # misplaced
    how = rng.choice(["utf-8", "declared", "other"])
    enc = {"utf-8": "utf-8", "declared": name, "other": rng.choice(BODY_CODECS)}[how]
    try:
        data = full.encode(enc)
        if not isinstance(data, bytes):
            raise TypeError
    except Exception:  # noqa: BLE001 - a codec that cannot encode (or is not a text codec): UTF-8
        data = full.encode("utf-8", errors="surrogatepass")
    return data


def bom_mutation(text: str, rng: random.Random) -> bytes:
    """A byte-order mark, a body encoding and maybe a declaration, independently drawn; or stray bytes."""
    if rng.random() < 0.3:
        data = bytearray(text.encode("utf-8", errors="surrogatepass"))
        for _ in range(rng.randint(1, 3)):
            data.insert(rng.randint(0, len(data)), rng.randint(0x80, 0xFF))
        return bytes(data)
    body = _DECL.sub("", text, count=1)
    if rng.random() < 0.6:
        body = f'<?xml version="1.0" encoding="{rng.choice(["utf-8", "utf-16", "utf-32", "latin-1", "ascii"])}"?>\n' + body
    enc = rng.choice(BODY_CODECS)
    try:
        payload = body.encode(enc)
    except UnicodeError:
        payload = body.encode("utf-8", errors="surrogatepass")
    return rng.choice(BOMS) + payload


def _well_formed(text: str) -> bool:
    try:
        ET.fromstring(text)
        return True
    except (ET.ParseError, UnicodeError, ValueError):
        return False


def mutate(text: str, rng: random.Random, rounds: int | None = None, classes=CLASSES,
           log: list | None = None) -> str | bytes:
    """One to three mutations of the URDF ``text`` (classes drawn from ``classes``); ``str`` or ``bytes``.

    ``log`` (a list) receives the class of each mutation applied (``"byte"``
    for the damage done to bytes once encoded).
    """
    out: str | bytes = text
    for _ in range(rng.randint(1, 3) if rounds is None else rounds):
        if isinstance(out, bytes):                     # encoded already: only byte-level damage from here on
            if out and rng.random() < 0.5:
                data = bytearray(out)
                data[rng.randrange(len(data))] = rng.randint(0, 255)
                out = bytes(data)
                if log is not None:
                    log.append("byte")
            continue
        kind = rng.choice(classes)
        if log is not None:
            log.append(kind)
        if kind == "element" and _well_formed(out):
            out = element_mutation(out, rng)
        elif kind in ("element", "text"):
            out = text_mutation(out, rng)
        elif kind == "magnitude":
            out = magnitude_mutation(out, rng)
        elif kind == "space":
            out = space_mutation(out, rng)
        elif kind == "codec":
            out = codec_mutation(out, rng)
        else:
            out = bom_mutation(out, rng)
    return out


# --------------------------------------------------------------------------- what a clean load promises

def load_recorded(data, strict: bool, **options):
    """``(chain or exception, URDF warnings, other warnings as text, seconds)`` of ``load_urdf(data, **options)``.

    Any exception is returned, not raised: what it is, is the finding.
    """
    t0 = time.perf_counter()
    out: object
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            out = load_urdf(data, strict=strict, **options)
        except Exception as exc:  # noqa: BLE001 - URDFError expected, anything else is a finding
            out = exc
    ours = [w for w in caught if issubclass(w.category, URDFWarning)]
    foreign = [f"{w.category.__name__}: {w.message}" for w in caught if not issubclass(w.category, URDFWarning)]
    return out, ours, foreign, time.perf_counter() - t0


def _inertia_allowance(model) -> float:
    total = 0.0
    for link in model.links.values():
        if link.has_inertial:
            lam = np.linalg.eigvalsh(np.asarray(link.inertia))
            total += urdf_mod.INERTIA_RTOL * float(np.abs(lam).sum()) + urdf_mod.INERTIA_ATOL_PER_KG * link.mass
    return total


def _rounding(chain, q) -> np.ndarray:
    """Per state: ``64 dof eps ||E||_F`` with ``E = |J|^T (sum_b |N_b|) |J|``, the error bound of forming
    ``M = sum_b J_b^T N_b J_b`` in floating point (world-origin screws and inertias)."""
    J = np.abs(engine.space_jacobian(chain, q))                      # (B, 6, dof)
    N = np.abs(engine.link_inertias(chain, q)).sum(axis=1)           # (B, 6, 6)
    E = np.swapaxes(J, -1, -2) @ N @ J
    return 64 * chain.dof * EPS * np.linalg.norm(E, axis=(-2, -1))


def physics(chain, data, rng: np.random.Generator) -> dict:
    """Finite M and g at 8 states (the last 2 at the largest translations covered); M symmetric and PSD at the
    first 6 (angles and translations in [-pi, pi] as ``validate`` draws them, then in [-10, 10])."""
    n, nq = chain.dof, chain.nq                  # q has nq numbers (a floating joint's quaternion: 4), M is n x n
    q = np.concatenate([rng.uniform(-np.pi, np.pi, (4, nq)), rng.uniform(-10, 10, (2, nq)),
                        checks.MAX_LENGTH * rng.choice([-1.0, 1.0], (2, nq))])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        M = engine.mass_matrix(chain, q)
        g = engine.gravity_torque(chain, q)
        rounding = _rounding(chain, q[:6])
    out: dict = {"engine_warnings": [f"{w.category.__name__}: {w.message}" for w in caught]}
    out["M_finite"] = bool(np.all(np.isfinite(M)))
    out["g_finite"] = bool(np.all(np.isfinite(g)))
    if not out["M_finite"]:
        return out
    M = M[:6]
    scale = float(np.max(np.abs(M))) if M.size else 0.0
    out["asymmetry"] = float(np.max(np.abs(M - np.swapaxes(M, -1, -2)))) / scale if scale else 0.0
    lam = np.linalg.eigvalsh(M)
    lam_max = np.max(np.abs(lam), axis=-1)
    relative = 64 * n * EPS * lam_max
    allowance = n * _inertia_allowance(urdf_mod.parse_urdf(data)) if np.any(lam[:, 0] < -rounding) else 0.0
    out["psd_relative"] = bool(np.all(lam[:, 0] >= -relative))
    out["psd_rounding"] = bool(np.all(lam[:, 0] >= -rounding))
    out["psd"] = bool(np.all(lam[:, 0] >= -(rounding + allowance)))
    out["min_rel_eig"] = float(np.min(lam[:, 0] / np.where(lam_max > 0, lam_max, 1.0)))
    return out


def clean_load_problems(phys: dict) -> list[str]:
    """What :func:`physics` found wrong with a chain that loaded without a warning (empty: nothing)."""
    out = [f"clean load but not {key}" for key in ("M_finite", "g_finite", "psd") if not phys.get(key, True)]
    if phys.get("asymmetry", 0.0) > 1e-12:
        out.append(f"clean load but M asymmetric ({phys['asymmetry']:.3g} relative)")
    if phys["engine_warnings"]:
        out.append("engine warnings: " + "; ".join(sorted(set(phys["engine_warnings"])))[:300])
    return out
