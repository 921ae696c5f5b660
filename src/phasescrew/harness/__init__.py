"""The harness layer: the implementation protocol, one comparison run (:mod:`.comparison`), :func:`validate`, its
:class:`Report`, the renderers (:mod:`.render`) and the diagnosis of failing quantities (:mod:`.diagnose`,
``phasescrew.diagnose``).

Imports the reference, engine and model layers; never the paper's verdict.
"""

from .comparison import Comparison, run_comparison
from .protocol import (ARGUMENTS, HAMILTONIAN, QUANTITIES, Implementation, implementation_label, load_implementation,
                       provided)
from .render import report_texts, write_report
from .result import SCHEMA, Report
from .validate import DEFAULT_ROBOTS, validate

__all__ = ["validate", "Report", "SCHEMA", "DEFAULT_ROBOTS", "QUANTITIES", "HAMILTONIAN", "ARGUMENTS",
           "load_implementation", "implementation_label", "provided", "Implementation", "Comparison", "run_comparison",
           "report_texts", "write_report"]
