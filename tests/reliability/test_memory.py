"""O(n) quantities in O(n) memory: the compiled kernels of gravity, potential energy and inverse dynamics allocate
no nv x nv workspace, so a 40,000-joint star computes them within 2 GiB of address space (a child process under
``resource.setrlimit(RLIMIT_AS)``, as on clusters and in containers)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import phasescrew

resource = pytest.importorskip("resource")
SRC = str(Path(phasescrew.__file__).resolve().parents[1])

STAR = r"""
import json, resource, sys
limit = int(sys.argv[1])
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
import numpy as np
import phasescrew as ps
n = int(sys.argv[2])
parts = ['<robot name="star"><link name="hub"><inertial><mass value="1"/>'
         '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>']
for i in range(n):
    parts.append(f'<link name="l{i}"><inertial><mass value="0.5"/><origin xyz="0.1 0 0"/>'
                 f'<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'
                 f'<joint name="j{i}" type="revolute"><parent link="hub"/><child link="l{i}"/>'
                 f'<origin rpy="0 0 {i * 1e-4:.6f}"/><axis xyz="0 1 0"/>'
                 f'<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
parts.append("</robot>")
chain = ps.load_urdf("".join(parts))
del parts
rng = np.random.default_rng(0)
q, v, a = (rng.uniform(-1, 1, (2, chain.nv)) for _ in range(3))
g = ps.gravity_torque(chain, q, backend="compiled")
ep = ps.potential_energy(chain, q, backend="compiled")
tau = ps.inverse_dynamics(chain, q, v, a, backend="compiled")
# the star's joints are independent: joint i's torque depends on q_i only, so compare a few with the numpy engine
# on the same chain (its O(n) quantities are O(n) too)
g_np = ps.gravity_torque(chain, q, backend="numpy")
ep_np = ps.potential_energy(chain, q, backend="numpy")
off = float(np.max(np.abs(g - g_np)) / np.max(np.abs(g_np)))
print(json.dumps({"nv": chain.nv, "finite": bool(np.isfinite(g).all() and np.isfinite(ep).all()
                                                   and np.isfinite(tau).all()),
                  "gravity_off": off, "ep_off": float(np.max(np.abs(ep - ep_np)) / np.max(np.abs(ep_np))),
                  "maxrss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


@pytest.mark.slow
def test_a_40000_joint_star_computes_gravity_potential_energy_and_inverse_dynamics_within_2_gib():
    env = {**os.environ, "PYTHONPATH": SRC, "PHASESCREW_NUM_THREADS": "1"}
    run = subprocess.run([sys.executable, "-c", STAR, str(2 * 2**30), "40000"], env=env, capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout)
    assert out["nv"] == 40000
    assert out["finite"]
    assert out["gravity_off"] < 1e-12
    assert out["ep_off"] < 1e-12
