"""The comparison room: an implementation against Pinocchio, the runs that start from one comparison.

The implementation protocol (:mod:`.protocol`), one comparison run (:mod:`.comparison`: the plan, the states of
:mod:`.states`, the values of :mod:`.values`, in process or in child processes, :mod:`.isolate`, and the derivative
checks of :mod:`.derivative_checks`), and the two entry points that start from it: :func:`validate` (a comparison
and its report, :mod:`.validate`) and :func:`diagnose` (a comparison and its diagnosis, :mod:`.diagnose`).

Imports the report room (:mod:`phasescrew.report`: the results a comparison produces), the diagnosis
(:mod:`phasescrew.diagnosis`, which works on values and never runs anything) and the layers below; never the paper's
verdict.
"""

from .comparison import Comparison, run_comparison
from .diagnose import diagnose
from .protocol import (ARGUMENTS, HAMILTONIAN, QUANTITIES, Implementation, implementation_label, load_implementation,
                       provided)
from .validate import DEFAULT_ROBOTS, validate

__all__ = ["validate", "diagnose", "DEFAULT_ROBOTS", "QUANTITIES", "HAMILTONIAN", "ARGUMENTS", "load_implementation",
           "implementation_label", "provided", "Implementation", "Comparison", "run_comparison"]
