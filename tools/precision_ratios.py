"""How tight the per-state bound of the solve quantities is (not a test: the arbiter takes minutes on big robots).

    python tools/precision_ratios.py [--samples 6] [--floating-base] ROBOT [ROBOT ...]

``ROBOT``: a registry name, a URDF or MJCF path, ``ur5-light-wrists`` (ur5 with its three wrist links made
1e-4 kg, 1e-10 kg m^2) or ``twin-axes`` (two parallel joint axes 1e-5 m apart: the robot of
``tests/precision_cases.py``). For each robot: one comparison of phasescrew's engine against Pinocchio on
``samples`` states (the solve quantities and ``M``), each state's bound
(``phasescrew.reference.solve_bounds.state_coefficients`` times ``solve_factor``), the answer in extended
precision (``phasescrew.reference.arbiter.extended_values``), and, per quantity, the largest ratio over the
states of the real error (against the extended answer) to the bound, for the engine and for Pinocchio, with
the errors relative to the scale. ``docs/precision.md`` holds the figures measured.
"""

from __future__ import annotations

import argparse
import re
import time
import warnings

import numpy as np

import phasescrew as ps
from phasescrew.compare.comparison import run_comparison
from phasescrew.reference import PinocchioReference
from phasescrew.reference.arbiter import extended_values
from phasescrew.reference.precision import solve_factor
from phasescrew.reference.solve_bounds import SOLVES_M, recursion_depth, state_coefficients

D = 1e-5
TWIN = f"""<robot name="twin_axes"><link name="base"/>
<link name="l1"><inertial><origin xyz="{D / 2!r} 0 0"/><mass value="0.001"/>
<inertia ixx="1e-09" ixy="0" ixz="0" iyy="1e-09" iyz="0" izz="1e-09"/></inertial></link>
<link name="l2"><inertial><origin xyz="0.5 0 0"/><mass value="1.0"/>
<inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
<joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/></joint>
<joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="{D!r} 0 0"/>
<axis xyz="0 0 1"/></joint></robot>"""


def robot(name: str, free: bool):
    if name == "twin-axes":
        return ps.load_urdf(TWIN, floating_base=free)
    if name == "ur5-light-wrists":
        text = ps.load_robot("ur5").urdf_text
        for link in ("wrist_1_link", "wrist_2_link", "wrist_3_link"):
            block = re.search(rf'<link name="{link}".*?</link>', text, re.S).group(0)
            light = re.sub(r'<mass value="[^"]*"', '<mass value="0.0001"', block)
            text = text.replace(block, re.sub(r'(i(?:xx|yy|zz))="[^"]*"', r'\1="1e-10"', light))
        return ps.load_urdf(text, floating_base=free)
    if name.endswith(".xml"):
        return ps.load_mjcf(name)
    if name.endswith(".urdf"):
        return ps.load_urdf(name, floating_base=free)
    return ps.load_robot(name, floating_base=free)


def ratios(chain, samples: int) -> None:
    t0 = time.perf_counter()
    run = run_comparison(chain, ps.engine, samples=samples, derivative_samples=samples,
                         quantities=("mass_matrix",) + SOLVES_M)
    print(f"{chain.name}: depth {recursion_depth(chain)} of {chain.nv} coordinates, cond(M) "
          f"{np.min(run.conditions):.1e} .. {np.max(run.conditions):.1e}", flush=True)
    reference, k, every = PinocchioReference(chain), solve_factor(chain, "float64"), np.arange(samples)
    for name in SOLVES_M:
        if name not in run.errors:
            continue
        d = run.derivatives
        deriv = d is not None and name in d.reference
        inputs = d.inputs if deriv else run.inputs
        ref = dict(d.reference) if deriv else dict(run.reference)
        ours = (d.values if deriv else run.values)[name]
        if deriv:
            ref["mass_matrix"] = run.reference["mass_matrix"][:samples]
            if "v_p" in run.reference:
                ref["v_p"] = run.reference["v_p"][:samples]
        bound = k * state_coefficients(chain, reference, name, inputs, ref, every)
        exact = extended_values(chain, name, {a: inputs[a] for a in ("q", "v", "tau", "p")})

        def error(x, exact=exact):
            d = np.abs(np.asarray(x, dtype=np.longdouble) - exact)
            return np.max(d.reshape(samples, -1), axis=1).astype(float)
        e_ref, e_ours, scale = error(ref[name]), error(ours), float(run.results[name].scale)
        print(f"  {name:16s} error/bound: engine {np.max(e_ours / bound):.1e}  Pinocchio {np.max(e_ref / bound):.1e}"
              f"   error/scale: engine {np.max(e_ours) / scale:.1e}  Pinocchio {np.max(e_ref) / scale:.1e}   "
              f"bound/scale {np.min(bound) / scale:.1e} .. {np.max(bound) / scale:.1e}", flush=True)
    print(f"  ({time.perf_counter() - t0:.0f} s)")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("robots", nargs="+")
    parser.add_argument("--samples", type=int, default=6)
    parser.add_argument("--floating-base", action="store_true")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    for name in args.robots:
        ratios(robot(name, args.floating_base), args.samples)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
