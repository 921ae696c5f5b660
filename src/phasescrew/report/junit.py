"""JUnit XML of the checks (one test case per robot x quantity) and the one-line failure message they share.

The message of a failing quantity is what a CI log or a pytest failure shows first: the error against the
tolerance, the worst entry ours against Pinocchio's, and the diagnosis sentence (the top cause found by
:func:`phasescrew.diagnose`). :func:`validate_cases` turns a :class:`~phasescrew.report.Report` into cases,
:func:`row_case` one row of the conformance matrix, :func:`junit_xml` any suites of cases into the document
(the schema most CI systems read: ``testsuites > testsuite > testcase`` with ``failure``, ``error`` or
``skipped``).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .shown import cause_sentence
from .result import Report

__all__ = ["Case", "diagnosis_sentence", "failure_message", "validate_cases", "row_case", "junit_xml"]


@dataclass(frozen=True)
class Case:
    """One JUnit test case: ``status`` is ``"passed"``, ``"failed"``, ``"error"`` or ``"skipped"``."""

    classname: str
    name: str
    status: str
    message: str = ""
    details: str = ""


def diagnosis_sentence(entries: Sequence[Mapping[str, Any]]) -> str:
    """What :func:`~.shown.shown` shows of a diagnosis, as a sentence (``"diagnosis: transposed
    [dtau_dq]: agrees with ..."``, ``"diagnosis: unexplained: ..."``), or ``""``."""
    said = cause_sentence(entries)
    return f"diagnosis: {' '.join(said.split())}" if said else ""


def failure_message(quantity: str, status: str, max_rel_error: float | None, tolerance: float,
                    reason: str | None = None, worst: str = "",
                    diagnosis: Sequence[Mapping[str, Any]] = ()) -> str:
    """One line saying why ``quantity`` failed: its error against the tolerance, the worst entry, the diagnosis.

    Parameters
    ----------
    quantity : str
        The API name (``"mass_matrix"``, ...).
    status : str
        ``"failed"`` or ``"error"``.
    max_rel_error : float or None
        The largest per-state relative error (``None`` when the function raised).
    tolerance : float
        The largest relative error that passes.
    reason : str, optional
        The error message (status ``"error"``) or the note of a failure (non-finite output).
    worst : str, optional
        The worst entry, ours against Pinocchio's (``"state 3: M[j1, j1] = 1.0 vs 1.1"``).
    diagnosis : sequence of dict, optional
        The quantity's diagnosis entries, best first.

    Returns
    -------
    str
        ``"mass_matrix: max relative error 2.3e-02 > tolerance 1e-09; state 3: ...; diagnosis: ..."``.
    """
    if status == "error":
        parts = [f"{quantity}: error: {reason}"]
    else:
        err = "n/a" if max_rel_error is None else f"{max_rel_error:.3g}"
        parts = [f"{quantity}: max relative error {err} > tolerance {tolerance:g}"]
        if reason:
            parts.append(reason)
    if worst:
        parts.append(worst)
    sentence = diagnosis_sentence(diagnosis)
    if sentence:
        parts.append(sentence)
    return "; ".join(" ".join(p.split()) for p in parts)


def validate_cases(report: Report, stem: str | None = None) -> list[Case]:
    """One :class:`Case` per quantity of ``report`` (class name: the robot), skipped ones included."""
    from .render import tolerance_used, worst_entry
    robot = stem or report.name
    cases = []
    for name, e in report.quantities.items():
        status = e.status.value
        if status in ("failed", "error"):
            worst = worst_entry(report, name) if status == "failed" else ""
            worst = "" if worst in ("", "-") else worst
            msg = failure_message(name, status, e.max_rel_error, tolerance_used(report, name), e.reason, worst,
                                  e.diagnosis)
            cases.append(Case(robot, name, status, msg, msg))
        elif status == "skipped":
            cases.append(Case(robot, name, status, str(e.reason or "")))
        else:
            cases.append(Case(robot, name, status))
    return cases


def row_case(row: Mapping[str, Any], tolerance: float) -> Case:
    """The :class:`Case` of one conformance row (``peer``, ``robot``, ``quantity``, ``status``, ...)."""
    status = str(row["status"])
    classname = f"{row['peer']}.{row['robot']}"
    if status in ("failed", "error"):
        msg = failure_message(str(row["quantity"]), status, row.get("max_rel_error"),
                              float(row["tolerance"]) if row.get("tolerance") is not None else tolerance,
                              row.get("reason"), "", row.get("diagnosis") or ())
        return Case(classname, str(row["quantity"]), status, msg, msg)
    if status == "skipped":
        return Case(classname, str(row["quantity"]), status, str(row.get("reason") or ""))
    return Case(classname, str(row["quantity"]), "passed")


_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _xml_text(s: str) -> str:
    """``s`` with the characters XML 1.0 cannot hold (control characters of an error message) as ``?``."""
    return _NOT_XML.sub("?", s)


def junit_xml(suites: Iterable[tuple[str, Sequence[Case]]], name: str = "phasescrew") -> str:
    """The JUnit XML document of ``suites`` (``(suite name, cases)`` pairs), UTF-8, with its declaration."""
    root = ET.Element("testsuites", name=name)
    totals = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    for suite_name, cases in suites:
        counts = {"tests": len(cases), "failures": sum(c.status == "failed" for c in cases),
                  "errors": sum(c.status == "error" for c in cases),
                  "skipped": sum(c.status == "skipped" for c in cases)}
        suite = ET.SubElement(root, "testsuite", {"name": _xml_text(suite_name), **{k: str(v) for k, v in counts.items()}})
        for k, v in counts.items():
            totals[k] += v
        for c in cases:
            case = ET.SubElement(suite, "testcase", classname=_xml_text(c.classname), name=_xml_text(c.name))
            if c.status in ("failed", "error"):
                tag = "failure" if c.status == "failed" else "error"
                ET.SubElement(case, tag, message=_xml_text(c.message), type=c.status).text = _xml_text(c.details or c.message)
            elif c.status == "skipped":
                ET.SubElement(case, "skipped", message=_xml_text(c.message))
    for k, v in totals.items():
        root.set(k, str(v))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
