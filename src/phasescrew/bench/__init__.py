"""The benchmark layer: the engine timed against Pinocchio side by side (``phasescrew bench``)."""

from .fresh import latency, peak_memory
from .pairs import BATCHED, DERIVATIVES, PER_STATE, ROBOT_BATCH, bench_robot
from .report import render_markdown
from .runner import DEFAULT_ROBOTS, EXPONENT_TARGET, growth, machine_info, run_bench

__all__ = ["ROBOT_BATCH", "BATCHED", "PER_STATE", "DERIVATIVES", "DEFAULT_ROBOTS", "EXPONENT_TARGET", "bench_robot", "growth",
           "machine_info", "peak_memory", "latency", "run_bench", "render_markdown"]
