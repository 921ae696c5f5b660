"""The previous home of the comparison, the reports and the diagnosis, kept for user code written against it.

``phasescrew.harness`` re-exports the names it had (:func:`validate`, :class:`Report`, :func:`run_comparison`, ...)
from the rooms that now hold them: :mod:`phasescrew.compare` (the protocol, one comparison run, ``validate``),
:mod:`phasescrew.report` (the results and their renderers) and :mod:`phasescrew.diagnosis` (the diagnosis). Nothing
inside phasescrew imports it; new code imports from those rooms.
"""

from ..compare.comparison import Comparison, run_comparison
from ..compare.protocol import (ARGUMENTS, HAMILTONIAN, QUANTITIES, Implementation, implementation_label,
                                load_implementation, provided)
from ..compare.validate import DEFAULT_ROBOTS, validate
from ..report.render import report_texts, write_report
from ..report.result import SCHEMA, Report

__all__ = ["validate", "Report", "SCHEMA", "DEFAULT_ROBOTS", "QUANTITIES", "HAMILTONIAN", "ARGUMENTS",
           "load_implementation", "implementation_label", "provided", "Implementation", "Comparison", "run_comparison",
           "report_texts", "write_report"]
