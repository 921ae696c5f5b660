"""Sphinx extension: the Parameters / Returns / Raises sections of the engine's public functions, from the one
quantity registry (:mod:`phasescrew.reference.quantities`: the arguments, the shape per state, the equation,
whether the quantity solves ``M v = p``), so the API reference states shapes and units for every quantity
without a second copy of those facts in each docstring. A function that already has a Returns section keeps
its own.
"""

from __future__ import annotations

#: The state arrays: shape and units (``nq`` configuration and ``nv`` velocity coordinates; ``dof == nv``).
ARGUMENT_TEXT = {
    "q": "``(..., nq)`` joint coordinates, leading batch axes allowed: angles in rad (revolute, continuous), "
         "positions in m (prismatic); a floating joint's position (m) and unit quaternion ``(x, y, z, w)``; order "
         "``chain.joint_names``",
    "v": "``(..., nv)`` joint velocities: rad/s (revolute) or m/s (prismatic); a free joint's twist, angular first",
    "a": "``(..., nv)`` joint accelerations: rad/s² or m/s²",
    "tau": "``(..., nv)`` generalized forces: N·m (revolute) or N (prismatic)",
    "p": "``(..., nv)`` generalized momenta ``p = M v`` (eq. A4): kg·m²/s (revolute) or kg·m/s (prismatic)",
}

#: The units of each quantity's value (SI; "mixed" rows and columns follow the joints' kinds).
UNITS = {
    "mass_matrix": "kg·m² between revolute joints, kg between prismatic ones, kg·m across",
    "gravity_torque": "N·m (revolute) or N (prismatic)",
    "coriolis_matrix": "N·m·s (revolute rows and columns)",
    "inverse_dynamics": "N·m or N",
    "bias_force": "N·m or N",
    "forward_dynamics": "rad/s² or m/s²",
    "kinetic_energy": "J",
    "potential_energy": "J",
    "momentum": "kg·m²/s or kg·m/s",
    "momentum_rate": "N·m or N",
    "dH_dq": "N·m or N",
    "dH_dp": "rad/s or m/s",
    "hamiltonian": "J",
    "space_jacobian": "angular rows dimensionless; linear rows in m (revolute columns) or dimensionless (prismatic)",
    "total_momentum": "angular kg·m²/s, linear kg·m/s",
}


def _shape(shape) -> str:
    dims = ", ".join("dof" if s == "dof" else str(s) for s in shape)
    return f"``(..., {dims})``" if dims else "``(...)``"


def sections(name: str, lines: list[str]) -> list[str]:
    """The field-list lines to add to the docstring ``lines`` of the public function ``name`` (or none)."""
    from phasescrew.reference.quantities import BY_NAME
    short = name.rsplit(".", 1)[-1]
    if short not in BY_NAME or any(line.lstrip().startswith((":returns:", ":return:")) for line in lines):
        return []
    quantity = BY_NAME[short]
    out = ["", ":param chain: the robot (:class:`~phasescrew.Chain`)"]
    out += [f":param {arg}: {ARGUMENT_TEXT[arg]}" for arg in quantity.arguments]
    out += [':param backend: ``"compiled"`` or ``"numpy"`` (default: the current backend)',
            ":param out: an array of the result's shape to write into (optional)",
            f":returns: {_shape(quantity.shape)}, {quantity.meaning} (eq. {quantity.equation}); "
            f"{UNITS.get(short, 'SI units')}",
            ":raises ~phasescrew.errors.InvalidInputError: for arrays of the wrong shape or kind"]
    if quantity.needs_regular_mass:
        out.append(":raises ~phasescrew.SingularMassMatrixError: when a moving joint's whole subtree is massless "
                   "(M singular); the error names the joints")
    return out


def _process(app, what, name, obj, options, lines) -> None:
    if what == "function" and name.startswith("phasescrew."):
        lines.extend(sections(name, lines))


def setup(app):
    app.connect("autodoc-process-docstring", _process, priority=600)   # after napoleon (500)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
