"""The timed pairs: phasescrew's batched functions against Pinocchio, side by side in one process.

Batched pairs, ours at ``T`` threads against Pinocchio's own batched C++ at
``T`` threads (``pin.rneaInParallel`` / ``pin.abaInParallel`` with a
``ModelPool``; one state per contiguous column, its API's layout):

====================== ==========================================
ours                   Pinocchio
====================== ==========================================
``inverse_dynamics``   ``rneaInParallel(T, pool, q, v, a, out)``
``gravity_torque``     ``rneaInParallel(T, pool, q, 0, 0, out)``
``bias_force``         ``rneaInParallel(T, pool, q, v, 0, out)``
``forward_dynamics``   ``abaInParallel(T, pool, q, v, tau, out)``
``momentum_rate``      ``abaInParallel`` (the dynamics in phase space: same inputs, same work per state)
====================== ==========================================

Per-state pairs, against Pinocchio called once per state from a Python loop
(it has no batched form of these; the loop's call overhead, about 1 µs, is on
its side): ``mass_matrix`` -- ``crba``, ``coriolis_matrix`` --
``computeCoriolisMatrix``, ``gravity_torque`` -- ``computeGeneralizedGravity``,
``dH_dp`` -- ``computeMinverse``, ``momentum_rate`` -- ``computeMinverse`` +
``computeCoriolisMatrix`` + ``computeGeneralizedGravity`` (with ``v = M^-1 p``
given, the two small products not timed). Pinocchio's ``crba`` and
``computeMinverse`` fill the upper triangle only; ours return full matrices.
Ours at 1 thread and at every thread count asked for, fresh outputs and, for
M and C on the compiled backend, ``out=`` a reused array (no page faults of
fresh memory). The per-state loops run over at most :data:`PER_STATE_STATES`
states (the time per state of a loop does not depend on its length).

Derivative pairs (per state: Pinocchio 4's Python API has no batched or
parallel derivative call, only ``rneaInParallel`` / ``abaInParallel``):
``inverse_dynamics_derivatives`` -- ``computeRNEADerivatives``,
``forward_dynamics_derivatives`` -- ``computeABADerivatives``,
``gravity_torque_derivative`` -- ``computeGeneralizedGravityDerivatives``;
ours over at most :data:`DERIVATIVE_STATES` states (fresh outputs, and the
first two also with ``out=`` reused arrays: their ``nv x nv`` outputs are
mostly page faults when fresh), Pinocchio's loop over at most
:data:`DERIVATIVE_LOOP_STATES`.

Frame and centroidal pairs (per state): :mod:`.frame_pairs`.

Each pair is timed ``repeat`` times, the two sides alternating so that both
see the same machine load (and in every other run in the opposite order, so
that each side follows the other's neighbours equally often: :func:`interleaved`);
best and median are kept, ratio = ours / Pinocchio (< 1: ours faster).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from .. import engine
from ..reference.metrics import draw_states
from ..reference.pinocchio import PinocchioReference
from .frame_pairs import frame_rows
from .robots import load_bench_robot

__all__ = ["ROBOT_BATCH", "BATCHED", "PER_STATE", "PER_STATE_STATES", "DERIVATIVES", "DERIVATIVE_STATES",
           "DERIVATIVE_LOOP_STATES", "bench_robot", "interleaved"]

#: The robots of the benchmark and their batch (10^4 states; fewer for the large trees): example-robot-data's,
#: then MJCF models with free and ball joints (:mod:`.robots`).
ROBOT_BATCH = {"ur5": 10_000, "xarm7": 10_000, "solo12": 10_000, "talos_reduced": 2_000, "tiago_dual": 1_000,
               "gymnasium/humanoid": 4_000, "dm_control/humanoid_CMU": 2_000,
               "dm_control/model_with_ball_joints": 10_000, "random_mjcf/seed1": 2_000}
BATCHED = {"inverse_dynamics": "rneaInParallel", "gravity_torque": "rneaInParallel(q, 0, 0)",
           "bias_force": "rneaInParallel(q, v, 0)", "forward_dynamics": "abaInParallel",
           "momentum_rate": "abaInParallel"}
PER_STATE = {"mass_matrix": "crba", "coriolis_matrix": "computeCoriolisMatrix",
             "gravity_torque": "computeGeneralizedGravity", "dH_dp": "computeMinverse",
             "momentum_rate": "computeMinverse + computeCoriolisMatrix + computeGeneralizedGravity"}
PER_STATE_STATES = 2000
DERIVATIVES = {"inverse_dynamics_derivatives": "computeRNEADerivatives",
               "forward_dynamics_derivatives": "computeABADerivatives",
               "gravity_torque_derivative": "computeGeneralizedGravityDerivatives"}
#: States of our derivative calls (compiled; the numpy backend takes a tenth) and of Pinocchio's loop: short
#: calls, so that a loaded machine preempts fewer of the timed runs (the time per state does not depend on it).
DERIVATIVE_STATES = 500
DERIVATIVE_LOOP_STATES = 200
_ARGS = {"inverse_dynamics": ("q", "v", "a"), "gravity_torque": ("q",), "bias_force": ("q", "v"),
         "forward_dynamics": ("q", "v", "tau"), "momentum_rate": ("q", "p", "tau"), "mass_matrix": ("q",),
         "coriolis_matrix": ("q", "v"), "dH_dp": ("q", "p"), "inverse_dynamics_derivatives": ("q", "v", "a"),
         "forward_dynamics_derivatives": ("q", "v", "tau"), "gravity_torque_derivative": ("q",)}


def interleaved(fns, repeat: int) -> list[dict]:
    """Seconds of each callable, the callables run in turn ``repeat`` times after one warm-up call each.

    ``fns`` are pairs (ours, Pinocchio's: ``fns[2i]``, ``fns[2i + 1]``), and every other run takes each pair in
    the opposite order: in a fixed order Pinocchio's call always follows ours of the same quantity and ours
    always follows Pinocchio's call of the quantity before, and a call timed right after a longer one of
    another quantity (the caches it evicted) takes longer (measured: Pinocchio's ``computeFrameJacobian`` on
    tiago_dual 5-9 % longer right after its ``computeCentroidalDynamicsDerivatives`` loop than right after
    another run of itself). Alternated, each side follows each neighbour equally often."""
    for f in fns:
        f()
    runs: list[list] = [[] for _ in fns]
    orders = (list(range(len(fns))), [i ^ 1 if (i ^ 1) < len(fns) else i for i in range(len(fns))])
    for k in range(repeat):
        for i in orders[k % 2]:
            t0 = time.perf_counter()
            fns[i]()
            runs[i].append(time.perf_counter() - t0)
    return [{"best": min(r), "median": statistics.median(r)} for r in runs]


def _ours(backend, name, chain, s, out=None):
    f = getattr(engine, name)
    arrays = [s[a] for a in _ARGS[name]]
    return lambda: f(chain, *arrays, out=out, backend=backend)


class _Pinocchio:
    """Pinocchio's side for one robot: the model, a pool, the states in its layout and conventions."""

    def __init__(self, chain, s, threads: int) -> None:
        ref = PinocchioReference(chain)
        self.pin, self.model, self.data = ref.pin, ref.model, ref.data
        self.pool = self.pin.ModelPool(self.model, max(1, threads))
        self.q = np.asfortranarray(ref.to_pin_q(s["q"]).T)          # (nq, B): one state per column
        self.v, self.a, self.tau = (np.asfortranarray(ref.to_pin_v(s[k]).T) for k in ("v", "a", "tau"))
        self.zero = np.zeros_like(self.v, order="F")
        self.out = np.zeros_like(self.v, order="F")
        self.rows = [np.ascontiguousarray(ref.to_pin_q(s["q"][:PER_STATE_STATES]))]
        self.rows.append(np.ascontiguousarray(ref.to_pin_v(s["v"][:PER_STATE_STATES])))
        self.drows = [np.ascontiguousarray(f(s[k][:DERIVATIVE_LOOP_STATES]))
                      for f, k in ((ref.to_pin_q, "q"), (ref.to_pin_v, "v"), (ref.to_pin_v, "a"),
                                   (ref.to_pin_v, "tau"))]

    def derivative(self, name):
        """Pinocchio's derivative call once per state over :data:`DERIVATIVE_LOOP_STATES` states."""
        pin, m, d = self.pin, self.model, self.data
        qs, vs, as_, taus = self.drows
        if name == "inverse_dynamics_derivatives":
            def run():
                for q, v, a in zip(qs, vs, as_):
                    pin.computeRNEADerivatives(m, d, q, v, a)
        elif name == "forward_dynamics_derivatives":
            def run():
                for q, v, tau in zip(qs, vs, taus):
                    pin.computeABADerivatives(m, d, q, v, tau)
        else:
            def run():
                for q in qs:
                    pin.computeGeneralizedGravityDerivatives(m, d, q)
        return run

    def batched(self, name, threads):
        pin, pool, out = self.pin, self.pool, self.out
        if name == "inverse_dynamics":
            return lambda: pin.rneaInParallel(threads, pool, self.q, self.v, self.a, out)
        if name == "gravity_torque":
            return lambda: pin.rneaInParallel(threads, pool, self.q, self.zero, self.zero, out)
        if name == "bias_force":
            return lambda: pin.rneaInParallel(threads, pool, self.q, self.v, self.zero, out)
        return lambda: pin.abaInParallel(threads, pool, self.q, self.v, self.tau, out)

    def per_state(self, name):
        pin, m, d = self.pin, self.model, self.data
        qs, vs = self.rows
        crba, cor, grav, minv = pin.crba, pin.computeCoriolisMatrix, pin.computeGeneralizedGravity, pin.computeMinverse

        def mass_matrix():
            for q in qs:
                crba(m, d, q)

        def coriolis_matrix():
            for q, v in zip(qs, vs):
                cor(m, d, q, v)

        def gravity_torque():
            for q in qs:
                grav(m, d, q)

        def dH_dp():
            for q in qs:
                minv(m, d, q)

        def momentum_rate():
            for q, v in zip(qs, vs):
                minv(m, d, q)
                cor(m, d, q, v)
                grav(m, d, q)
        return {"mass_matrix": mass_matrix, "coriolis_matrix": coriolis_matrix, "gravity_torque": gravity_torque,
                "dH_dp": dH_dp, "momentum_rate": momentum_rate}[name]


def _row(chain, batch, backend, name, threads, peer, peer_threads, per_state, out_reused, t_ours, t_peer, n_peer):
    ours = {k: t_ours[k] / batch * 1e6 for k in ("best", "median")}
    pin = {k: t_peer[k] / n_peer * 1e6 for k in ("best", "median")}
    return {"robot": chain.name, "dof": chain.dof, "batch": batch, "backend": backend, "quantity": name,
            "threads": threads, "peer": peer, "peer_threads": peer_threads, "per_state_loop": per_state,
            "out_reused": out_reused, "ours_best_us": ours["best"], "ours_median_us": ours["median"],
            "peer_best_us": pin["best"], "peer_median_us": pin["median"], "ratio_best": ours["best"] / pin["best"],
            "ratio_median": ours["median"] / pin["median"]}


def bench_robot(name: str, batch: int | None = None, repeat: int = 7, *, threads=(1,), backends=("compiled",),
                seed: int = 0, progress=None) -> list[dict]:
    """Every pair of the module docstring for one robot: a list of rows (µs per state, ratios)."""
    say = progress or (lambda msg: None)
    chain = load_bench_robot(name)
    batch = int(batch or ROBOT_BATCH.get(name, 1000))
    s = draw_states(chain, batch, seed)
    s["p"] = engine.momentum(chain, s["q"], s["v"], backend="numpy")
    pin = _Pinocchio(chain, s, max(threads))
    n_loop = min(batch, PER_STATE_STATES)
    singular = bool(chain.singular_joints)
    rows = []
    previous = engine.num_threads()
    try:
        for backend in backends:
            for th in (threads if backend == "compiled" else (1,)):
                engine.set_num_threads(th)
                say(f"{name}: {backend} backend, {th} thread(s), batched pairs")
                names = [k for k in BATCHED if not (singular and k in ("forward_dynamics", "momentum_rate"))]
                fns = []
                for k in names:
                    fns += [_ours(backend, k, chain, s), pin.batched(k, th)]
                t = interleaved(fns, repeat)
                for i, k in enumerate(names):
                    rows.append(_row(chain, batch, backend, k, th, BATCHED[k], th, False, False, t[2 * i],
                                     t[2 * i + 1], batch))
                say(f"{name}: {backend} backend, {th} thread(s), per-state pairs")
                names = [k for k in PER_STATE if not (singular and k in ("dH_dp", "momentum_rate"))]
                fns, keys = [], []
                for k in names:
                    fns += [_ours(backend, k, chain, s), pin.per_state(k)]
                    keys.append((k, False))
                if backend == "compiled":
                    buf = np.empty((batch, chain.nv, chain.nv))
                    for k in ("mass_matrix", "coriolis_matrix"):
                        fns += [_ours(backend, k, chain, s, out=buf), pin.per_state(k)]
                        keys.append((k, True))
                t = interleaved(fns, repeat)
                for i, (k, reused) in enumerate(keys):
                    rows.append(_row(chain, batch, backend, k, th, PER_STATE[k], 1, True, reused, t[2 * i],
                                     t[2 * i + 1], n_loop))
                say(f"{name}: {backend} backend, {th} thread(s), derivative pairs")
                rows += _derivative_rows(chain, s, pin, backend, th, batch, repeat, singular)
                say(f"{name}: {backend} backend, {th} thread(s), frame and centroidal pairs")
                rows += frame_rows(chain, s, backend, th, repeat, interleaved, _row)
    finally:
        engine.set_num_threads(previous)
    return rows


def _derivative_rows(chain, s, pin, backend, th, batch, repeat, singular) -> list[dict]:
    """The derivative pairs of the module docstring (Pinocchio per state)."""
    nd = min(batch, DERIVATIVE_STATES if backend == "compiled" else DERIVATIVE_STATES // 10)
    sd = {k: np.ascontiguousarray(x[:nd]) for k, x in s.items()}
    names = [k for k in DERIVATIVES if not (singular and k == "forward_dynamics_derivatives")]
    fns, keys = [], []
    for k in names:
        fns += [_ours(backend, k, chain, sd), pin.derivative(k)]
        keys.append((k, False))
        if k != "gravity_torque_derivative":
            bufs = tuple(np.empty((nd, chain.nv, chain.nv)) for _ in range(2 if k.startswith("inverse") else 3))
            fns += [_ours(backend, k, chain, sd, out=bufs), pin.derivative(k)]
            keys.append((k, True))
    t = interleaved(fns, repeat)
    n_loop = min(batch, DERIVATIVE_LOOP_STATES)
    return [_row(chain, nd, backend, k, th, DERIVATIVES[k], 1, True, reused, t[2 * i], t[2 * i + 1], n_loop)
            for i, (k, reused) in enumerate(keys)]
