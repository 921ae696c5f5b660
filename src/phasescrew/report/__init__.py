"""The report room: the results of a comparison as data, and their renderers.

:class:`Report` and the per-quantity results (:mod:`.result`, schema ``phasescrew.validate/1``), the diagnosis
entries they carry (:class:`Finding`, :mod:`.finding`), the messages an
implementation logs while it computes (:mod:`.messages`), and what reads them: the JSON, Markdown and HTML texts
(:mod:`.render`), the figures (:mod:`.plots`) and JUnit XML (:mod:`.junit`). A result never renders itself.

Imports the reference layer and the base only: the comparison (:mod:`phasescrew.compare`) and the diagnosis
(:mod:`phasescrew.diagnosis`) sit above it and produce what it holds.
"""

from .finding import Finding
from .render import report_texts, write_report
from .result import SCHEMA, Report

__all__ = ["Report", "SCHEMA", "Finding", "report_texts", "write_report"]
