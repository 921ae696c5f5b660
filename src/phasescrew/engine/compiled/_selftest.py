"""The self-test of the compiled kernels: each kernel family, once per process, on a tiny fixed chain.

A cache file damaged before its checksum was recorded (:mod:`._diskcache`)
would load and run; this test is what stands between it and a wrong number.
At a kernel's first use in a process (:func:`._runtime.kernel`, called by
:mod:`.api` with :func:`mismatches` on itself), the
quantities of :data:`SELF_TESTS` that kernel computes run on
:func:`selftest_chain` (a floating base, a revolute and a prismatic joint, a
planar joint on a branch: every joint type, a tree, mass everywhere) at the
fixed state :func:`selftest_state`, and are compared with the values the
numpy engine gave there, stored in :mod:`._selftest_values` (a test keeps
them equal to the numpy engine's; ``python -m
phasescrew.engine.compiled._selftest`` prints them anew after a deliberate
change of the formulas).

A kernel added to :data:`.kernels.KERNELS` gets its entry here: the kernel's
name and the :mod:`.api` functions that run it (each with its arguments among
``q, v, a, p, tau`` of the fixed state).
"""

from __future__ import annotations

import warnings

import numpy as np

__all__ = ["SELF_TESTS", "selftest_chain", "selftest_state", "compute", "mismatches", "RTOL"]

#: kernel name -> the api functions (name, argument names[, keyword arguments of :mod:`.api`'s function]) that
#: exercise each of its modes; the stored value is the function's (the numpy engine takes no keywords).
SELF_TESTS = {
    "gravity_kernel": (("gravity_torque", "q"),),
    "rnea_kernel": (("inverse_dynamics", "q v a"), ("bias_force", "q v")),
    "mass_kernel": (("mass_matrix", "q"),),
    "coriolis_kernel": (("coriolis_matrix", "q v"),),
    "lagrangian_kernel": (("kinetic_energy", "q v"), ("potential_energy", "q"), ("momentum", "q v"),
                          ("total_momentum", "q v"), ("momentum_coscrews", "q v")),
    "hamiltonian_kernel": (("hamiltonian", "q p", {"aba": False}), ("dH_dp", "q p", {"aba": False}),
                           ("dH_dq", "q p", {"aba": False}), ("momentum_rate", "q p tau", {"aba": False}),
                           ("dH_dp", "q p", {"aba": True}), ("momentum_rate", "q p tau", {"aba": True})),
    "forward_dynamics_kernel": (("forward_dynamics", "q v tau", {"aba": False}),
                                ("forward_dynamics", "q v tau", {"aba": True})),
    "screws_kernel": (("current_screws", "q"), ("space_jacobian", "q"), ("link_twists", "q v"),
                      ("gravity_coscrews", "q")),
}
#: Relative tolerance, on the scale of each array (the backends agree to about 1e-15 here; cond(M) is small).
RTOL = 1e-9

_URDF = """<robot name="phasescrew_selftest">
<link name="base"><inertial><mass value="2.0"/><origin xyz="0.01 0.02 0.03"/>
 <inertia ixx="0.3" iyy="0.4" izz="0.5" ixy="0.01" ixz="0.02" iyz="0.03"/></inertial></link>
<link name="arm"><inertial><mass value="1.5"/><origin xyz="0.1 0.0 0.2" rpy="0.1 0.2 0.3"/>
 <inertia ixx="0.05" iyy="0.06" izz="0.07" ixy="0.001" ixz="0.002" iyz="0.003"/></inertial></link>
<link name="slider"><inertial><mass value="0.7"/><origin xyz="0.0 0.05 0.1"/>
 <inertia ixx="0.02" iyy="0.03" izz="0.04" ixy="0" ixz="0" iyz="0"/></inertial></link>
<link name="puck"><inertial><mass value="0.4"/><origin xyz="0.03 0.0 0.0"/>
 <inertia ixx="0.01" iyy="0.011" izz="0.012" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.1"/>
 <axis xyz="0 0.6 0.8"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
<joint name="extend" type="prismatic"><parent link="arm"/><child link="slider"/><origin xyz="0.0 0.3 0.0"/>
 <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
<joint name="glide" type="planar"><parent link="base"/><child link="puck"/><origin xyz="0.2 0.0 0.1" rpy="0 0.4 0"/>
 <axis xyz="0 0 1"/></joint>
</robot>"""

_chain = None


def selftest_chain():
    """The fixed chain of the self-test (built from the URDF text above, not from the robot registry)."""
    global _chain
    if _chain is None:
        from ...model import load_urdf
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _chain = load_urdf(_URDF, floating_base=True)
    return _chain


def selftest_state(chain) -> dict[str, np.ndarray]:
    """The fixed state ``q, v, a, p, tau`` (one state each; fixed numbers, no random draw)."""
    nq, nv = chain.nq, chain.nv
    q = 0.3 * np.sin(1.0 + np.arange(nq))
    q[3:7] = (0.9, 0.1, -0.3, 0.2)                   # the free base's quaternion (w, x, y, z), not normalised
    v = 0.5 * np.cos(2.0 + np.arange(nv))
    a = 0.4 * np.sin(3.0 + 0.7 * np.arange(nv))
    p = 0.6 * np.cos(0.5 + 1.3 * np.arange(nv))
    tau = 0.8 * np.sin(0.2 + 0.9 * np.arange(nv))
    return {k: x[None, :] for k, x in dict(q=q, v=v, a=a, p=p, tau=tau).items()}


def compute(engine, names, keywords: bool = True) -> dict[str, np.ndarray]:
    """``{label: value}`` of ``engine``'s functions (a module: :mod:`.api` or :mod:`phasescrew.engine`).

    ``keywords``: pass each entry's keyword arguments (:mod:`.api` only) and label it ``name {keywords}``;
    else call the function without them, labelled by its name.
    """
    chain = selftest_chain()
    state = selftest_state(chain)
    out = {}
    for name, args, *kw in names:
        kwargs = kw[0] if kw and keywords else {}
        label = f"{name} {kwargs}" if kwargs else name
        out[label] = np.asarray(getattr(engine, name)(chain, *(state[k] for k in args.split()), **kwargs))
    return out


def mismatches(kernel: str, engine) -> list[str]:
    """The functions of ``kernel``'s family whose value by ``engine`` (:mod:`.api`) differs from the stored one
    (empty: passed)."""
    from ._selftest_values import EXPECTED
    bad = []
    for label, got in compute(engine, SELF_TESTS.get(kernel, ())).items():
        want = np.asarray(EXPECTED[label.split(" ")[0]], dtype=float).reshape(got.shape)
        scale = max(1.0, float(np.max(np.abs(want))))
        if not (np.all(np.isfinite(got)) and np.max(np.abs(got - want), initial=0.0) <= RTOL * scale):
            err = np.max(np.abs(got - want), initial=0.0) if np.all(np.isfinite(got)) else float("nan")
            bad.append(f"{label} (off by {err:.3g})")
    return bad


def _print_values() -> None:                          # pragma: no cover - a maintainer's tool
    import importlib
    import textwrap
    import types

    modules = [importlib.import_module(f"phasescrew.engine.{m}") for m in ("kinematics", "dynamics", "hamiltonian")]
    numpy_engine = types.SimpleNamespace(**{k: v for m in modules for k, v in vars(m).items()})
    names = [item for family in SELF_TESTS.values() for item in family]
    values = compute(numpy_engine, names, keywords=False)
    print('"""The numpy engine\'s values on the self-test chain (:mod:`._selftest`); generated, do not edit."""')
    print()
    print("EXPECTED = {")
    for name, value in values.items():
        body = ", ".join(repr(float(x)) for x in value.ravel())
        print(f"    {name!r}: [")
        print(textwrap.fill(body, 116, initial_indent=" " * 8, subsequent_indent=" " * 8, break_on_hyphens=False))
        print("    ],")
    print("}")


if __name__ == "__main__":                            # pragma: no cover
    _print_values()
