"""The compiled kernels by name, without numba: which public function each serves, what each costs to compile.

:data:`VALUE_KERNELS` (:mod:`.kernels`) and :data:`DERIVATIVE_KERNELS`
(:mod:`.derivative_kernels`) name every kernel; :data:`KERNELS_OF` says which
kernels a public engine function may run (its own, and on chains with coupled
mimic joints the ones its coupled form calls), so that ``backend="auto"``
(:mod:`phasescrew.engine.backend`) can tell whether a call would be served by
loaded kernels, by kernels in the disk cache, or would need a compile;
:data:`COMPILE_SECONDS` are the measured compile times behind the "about N s"
of the line printed when kernels compile (:mod:`._compile`).
"""

from __future__ import annotations

__all__ = ["VALUE_KERNELS", "DERIVATIVE_KERNELS", "FRAME_KERNELS", "ALL_KERNELS", "KERNELS_OF", "COMPILE_SECONDS", "FIRST_COMPILE_SECONDS",
           "kernels_of", "compile_estimate", "family_of", "balanced"]

#: The kernels of :mod:`.kernels` (the values), in the order :func:`.api.warm_up` loads them.
VALUE_KERNELS = ("gravity_kernel", "rnea_kernel", "mass_kernel", "coriolis_kernel", "lagrangian_kernel",
                 "hamiltonian_kernel", "forward_dynamics_kernel", "screws_kernel")
#: The kernels of :mod:`.derivative_kernels`.
DERIVATIVE_KERNELS = ("rnea_derivatives_kernel", "aba_derivatives_kernel", "gravity_derivative_kernel",
                      "momentum_derivatives_kernel", "mass_derivative_kernel")
#: The kernels of :mod:`.frame_kernels` (the frames, the centre of mass and the centroidal momentum).
FRAME_KERNELS = ("frames_kernel", "centroidal_kernel", "centroidal_derivatives_kernel")
ALL_KERNELS = VALUE_KERNELS + DERIVATIVE_KERNELS + FRAME_KERNELS

_LAGRANGIAN = ("lagrangian_kernel",)
_SCREWS = ("screws_kernel",)
_SOLVES = ("hamiltonian_kernel", "mass_kernel", "lagrangian_kernel")     # coupled chains: numpy's solve with M
#: public function -> the kernels it may run (the second and later ones on chains with coupled mimic joints).
KERNELS_OF = {
    "mass_matrix": ("mass_kernel",), "gravity_torque": ("gravity_kernel",), "coriolis_matrix": ("coriolis_kernel",),
    "inverse_dynamics": ("rnea_kernel",), "bias_force": ("rnea_kernel",),
    "kinetic_energy": _LAGRANGIAN, "potential_energy": _LAGRANGIAN, "momentum": _LAGRANGIAN,
    "total_momentum": _LAGRANGIAN, "momentum_coscrews": _LAGRANGIAN,
    "hamiltonian": _SOLVES, "dH_dp": _SOLVES, "dH_dq": _SOLVES, "momentum_rate": _SOLVES,
    "forward_dynamics": ("forward_dynamics_kernel", "mass_kernel", "rnea_kernel"),
    "current_screws": _SCREWS, "space_jacobian": _SCREWS, "link_twists": _SCREWS, "gravity_coscrews": _SCREWS,
    "inverse_dynamics_derivatives": ("rnea_derivatives_kernel",),
    "gravity_torque_derivative": ("gravity_derivative_kernel",),
    "forward_dynamics_derivatives": ("aba_derivatives_kernel", "rnea_derivatives_kernel", "mass_kernel",
                                     "forward_dynamics_kernel", "rnea_kernel"),
    "momentum_rate_derivatives": ("momentum_derivatives_kernel",),
    "phase_flow_jacobian": ("momentum_derivatives_kernel",),
    "mass_matrix_derivative": ("mass_derivative_kernel",),
    **{f: ("frames_kernel",) for f in ("frame_poses", "frame_velocity", "frame_jacobian", "frame_jacobian_dot_v",
                                        "frame_acceleration")},
    **{f: ("centroidal_kernel",) for f in ("center_of_mass", "com_jacobian", "centroidal_momentum_matrix",
                                            "centroidal_momentum", "centroidal_momentum_rate")},
    "centroidal_derivatives": ("centroidal_derivatives_kernel",),
}
#: The kernels whose work is a derivative's (the unit of ``backend="auto"``'s cost, :func:`family_of`).
_DERIVATIVE_WORK = DERIVATIVE_KERNELS + ("centroidal_derivatives_kernel",)

#: Seconds of each kernel's cold compile (CPU time in one process, numba 0.68 on this project's 2-core
#: machine, after :data:`FIRST_COMPILE_SECONDS`; the per-state passes a kernel shares with one compiled before
#: it are counted once): the estimate the compile line prints; a loaded machine takes longer. Measured in the
#: order of :data:`ALL_KERNELS` on an empty cache, near idle (79.9 s in all): the kernels that factor or solve
#: with M (the articulated-body passes, the block solve) and the centroidal derivatives are the long ones.
COMPILE_SECONDS = {"gravity_kernel": 4.2, "rnea_kernel": 1.9, "mass_kernel": 1.9, "coriolis_kernel": 2.6,
                   "lagrangian_kernel": 2.9, "hamiltonian_kernel": 4.6, "forward_dynamics_kernel": 1.7,
                   "screws_kernel": 1.9, "rnea_derivatives_kernel": 6.0, "aba_derivatives_kernel": 10.6,
                   "gravity_derivative_kernel": 2.1, "momentum_derivatives_kernel": 11.2,
                   "mass_derivative_kernel": 3.0,
                   "frames_kernel": 10.5, "centroidal_kernel": 5.3, "centroidal_derivatives_kernel": 7.7}
#: numba's own set-up at a process's first compile (its typing and lowering registries, LLVM).
FIRST_COMPILE_SECONDS = 2.0


def kernels_of(function: str) -> tuple:
    """The kernels ``function`` may run (empty for a function without a kernel: the numpy engine's only)."""
    return KERNELS_OF.get(function, ())


def family_of(function: str) -> str:
    """``"derivatives"`` for the derivative functions, else ``"values"`` (the unit of ``backend="auto"``'s cost)."""
    kernels = KERNELS_OF.get(function, ())
    return "derivatives" if kernels and kernels[0] in _DERIVATIVE_WORK else "values"


def compile_estimate(names, jobs: int = 1) -> float:
    """About how many seconds compiling ``names`` takes in ``jobs`` processes (:data:`COMPILE_SECONDS`)."""
    groups = balanced(list(names), max(1, int(jobs)))
    return max((FIRST_COMPILE_SECONDS + sum(COMPILE_SECONDS.get(k, 4.0) for k in g) for g in groups if g),
               default=0.0)


def balanced(names: list, jobs: int) -> list[list]:
    """``names`` in at most ``jobs`` groups of about equal compile time (longest first, each to the lightest)."""
    groups: list[list] = [[] for _ in range(max(1, min(jobs, len(names))))]
    load = [0.0] * len(groups)
    for k in sorted(names, key=lambda k: -COMPILE_SECONDS.get(k, 4.0)):
        i = load.index(min(load))
        groups[i].append(k)
        load[i] += COMPILE_SECONDS.get(k, 4.0)
    for g in groups:                               # the catalogue's order within a group (shared passes first)
        g.sort(key=lambda k: ALL_KERNELS.index(k) if k in ALL_KERNELS else len(ALL_KERNELS))
    return [g for g in groups if g]
