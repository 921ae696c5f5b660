"""The comparison room: an implementation against Pinocchio, the runs that start from one comparison.

The implementation protocol (:mod:`.protocol`), one comparison run (:mod:`.comparison`: the plan, the states of
:mod:`.states`, the values of :mod:`.values`, in process or in child processes, :mod:`.isolate`, and the derivative
checks of :mod:`.derivative_checks`; its settings, :class:`RunSettings`, and its values' source,
:class:`ValueSource`, :mod:`.sources`), and the two entry points that start from it: :func:`validate` (a comparison
and its report, :mod:`.validate`) and :func:`diagnose` (a comparison and its diagnosis, :mod:`.diagnose`).

Imports the report room (:mod:`phasescrew.report`: the results a comparison produces), the diagnosis
(:mod:`phasescrew.diagnosis`, which works on values and never runs anything) and the layers below; never the paper's
verdict.
"""

from .comparison import Comparison, Timings, run_comparison
from .diagnose import diagnose
from .protocol import (ARGUMENTS, HAMILTONIAN, QUANTITIES, Declared, Implementation, implementation_label,
                       load_implementation, provided)
from .settings import RunSettings
from .sources import GivenValues, InProcess, Isolated, ValueSource, value_source
from .validate import DEFAULT_ROBOTS, validate

__all__ = ["validate", "diagnose", "DEFAULT_ROBOTS", "QUANTITIES", "HAMILTONIAN", "ARGUMENTS", "load_implementation",
           "implementation_label", "provided", "Implementation", "Declared", "Comparison", "Timings", "run_comparison",
           "RunSettings", "ValueSource", "GivenValues", "InProcess", "Isolated", "value_source"]
