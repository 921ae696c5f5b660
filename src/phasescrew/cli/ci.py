"""What CI systems read: ``--junit-xml PATH`` (one test case per robot x quantity, per cell for conformance)
and, when ``GITHUB_STEP_SUMMARY`` names a file, the run's Markdown summary appended to it (GitHub Actions' job
summary). The recipe: docs/ci.md.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

__all__ = ["add_ci_arguments", "write_validate_ci", "write_conformance_ci"]

log = logging.getLogger(__name__)


def add_ci_arguments(parser) -> None:
    parser.add_argument("--junit-xml", default=None, metavar="PATH",
                        help="also write the results as JUnit XML (a test case per robot and quantity, the "
                             "diagnosis in each failure) for CI systems")


def _append_step_summary(markdown: str) -> None:
    path = os.environ.get("GITHUB_STEP_SUMMARY")
    if not path:
        return
    with open(path, "a", encoding="utf-8") as f:           # GitHub's contract: append, one run after another
        f.write(markdown if markdown.endswith("\n") else markdown + "\n")
    log.info("summary appended to GITHUB_STEP_SUMMARY (%s)", path)


def _write(path: str, text: str) -> None:
    from .._io import write_set
    target = Path(path)
    if not target.parent.is_dir():
        target.parent.mkdir(parents=True, exist_ok=True)
    write_set({target: text})
    log.info("JUnit XML written to %s", target)


def write_validate_ci(args, reports, stems) -> None:
    """``--junit-xml`` and the job summary of ``phasescrew validate`` (the reports are written already)."""
    from ..report import render as rp
    from ..report.junit import junit_xml, validate_cases
    if getattr(args, "junit_xml", None):
        _write(args.junit_xml, junit_xml([(f"validate.{s}", validate_cases(r, s)) for r, s in zip(reports, stems)],
                                         name="phasescrew validate"))
    _append_step_summary(rp.index_markdown(reports, stems))


def write_conformance_ci(args, doc: dict, markdown: str) -> None:
    """``--junit-xml`` and the job summary of ``phasescrew conformance``: a suite per peer, a case per cell."""
    from ..report.junit import junit_xml, row_case
    if getattr(args, "junit_xml", None):
        tolerance = float(doc["settings"]["tolerance"])
        suites: dict[str, list] = {}
        for row in doc["rows"]:
            suites.setdefault(f"conformance.{row['peer']}", []).append(row_case(row, tolerance))
        _write(args.junit_xml, junit_xml(suites.items(), name="phasescrew conformance"))
    _append_step_summary(markdown)
