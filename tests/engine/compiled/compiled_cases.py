"""The functions that have a compiled kernel and the arguments each takes (shared by the test modules of this
folder: test modules import this, never each other)."""

from __future__ import annotations

from phasescrew.reference.quantities import BY_NAME, NAMES

#: The public functions outside the registry that have a kernel: (arguments, floor of the error measure).
EXTRAS = {"current_screws": (("q",), "unit"), "link_twists": (("q", "v"), "unit"),
          "momentum_coscrews": (("q", "v"), "mass"), "gravity_coscrews": (("q",), "mass")}
FUNCTIONS = (*NAMES, *EXTRAS)


def spec(name):
    """``(arguments, floor of the error measure, solves M v = p)`` of function ``name``."""
    if name in EXTRAS:
        return EXTRAS[name][0], EXTRAS[name][1], False
    q = BY_NAME[name]
    return q.arguments, q.floor, q.needs_regular_mass
