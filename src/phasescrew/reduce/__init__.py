"""Reduce a disagreement to a minimal reproducer: a small URDF, a script in the peer's own API, a report."""

from .render import Reproducer, reproducer_files, write_reproducer
from .search import MAX_SECONDS, SAMPLES, NothingToReduce, Reduction, Step, reduce_robot

__all__ = ["reduce_robot", "Reduction", "Step", "NothingToReduce", "MAX_SECONDS", "SAMPLES", "Reproducer",
           "reproducer_files", "write_reproducer"]
