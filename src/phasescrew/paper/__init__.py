"""The paper layer: the paper's formulas as printed, checked equation by equation, and its controllers.

* :mod:`.literal` -- every printed formula, symbol by symbol, split by the paper's sections;
* :mod:`.checks` and :mod:`.verdict` -- each formula in each reading against Pinocchio (``holds``,
  ``fails`` with a counterexample, ``undefined``);
* :mod:`.controllers` -- Theorems 1 and 2, PD and PID simulated in phase space (Section 5);
* :mod:`.bound` -- the numerical error of the engine against the number of joints;
* :mod:`.report` -- ``paper.json`` and ``paper.md`` (``phasescrew paper``).

Imports the engine, the model and the reference layer; never the comparison, the reports or the diagnosis.
"""

from .report import DEFAULT_SAMPLES, SCHEMA, build_report, render_markdown, write_report

__all__ = ["DEFAULT_SAMPLES", "SCHEMA", "build_report", "render_markdown", "write_report"]
