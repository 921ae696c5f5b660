"""What the engine takes as states (phasescrew.engine._inputs): real numbers; complex and text refused;
non-finite states give non-finite outputs for themselves only."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import InvalidInputError
from phasescrew.reference.quantities import BY_NAME, DYNAMICS_NAMES


@pytest.fixture(scope="module")
def ur5():
    return ps.load_robot("ur5")


@pytest.mark.parametrize(("bad", "fragment"), [
    (np.zeros(6) + 1j, "complex"),
    (np.zeros(6, dtype=complex), "complex"),                 # even with no imaginary part
    ([0.0, 0.1, 0.2, 0.3, 0.4, 0.5 + 2e-9j], "complex"),
    (np.array([0.0] * 5 + [1j], dtype=object), "not real numbers"),
    (["0.1"] * 6, "real numbers"),
    (np.array([b"1"] * 6), "real numbers"),
    (np.array(["2020-01-01"] * 6, dtype="datetime64[D]"), "real numbers"),
], ids=["complex", "complex-zero-imag", "list-with-complex", "object-complex", "strings", "bytes", "dates"])
@pytest.mark.parametrize("name", ["mass_matrix", "inverse_dynamics", "forward_dynamics", "hamiltonian"])
def test_complex_or_non_numeric_state_is_a_clear_error(ur5, bad, fragment, name):
    args = [np.zeros(6)] * len(BY_NAME[name].arguments)
    for position in range(len(args)):             # whichever argument it is
        with warnings.catch_warnings():
            warnings.simplefilter("error")        # no ComplexWarning on the way
            with pytest.raises(InvalidInputError, match=fragment):
                getattr(ps, name)(ur5, *args[:position], bad, *args[position + 1:])


def test_integers_booleans_and_float_objects_are_real_states(ur5):
    M = ps.mass_matrix(ur5, np.zeros(6))
    for q in (np.zeros(6, dtype=int), [False] * 6, np.zeros(6, dtype=np.float32), np.array([0.0] * 6, dtype=object)):
        np.testing.assert_array_equal(ps.mass_matrix(ur5, q), M)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("name", DYNAMICS_NAMES)
def test_non_finite_state_gives_non_finite_output_for_itself_only(ur5, name, bad):
    rng = np.random.default_rng(7)
    fn = getattr(ps, name)
    args = [rng.uniform(-1.0, 1.0, (5, 6)) for _ in BY_NAME[name].arguments]
    alone = fn(ur5, *[a[[0, 1, 3, 4]] for a in args])
    args[-1][2, 4] = bad                                   # one number of state 2
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)    # inf may make numpy say "invalid value" (documented)
        out = fn(ur5, *args)
    assert not np.all(np.isfinite(out[2]))
    np.testing.assert_array_equal(out[[0, 1, 3, 4]], alone)


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
@pytest.mark.parametrize("name", DYNAMICS_NAMES)
def test_one_inf_and_one_nan_configuration_are_contained_in_both_backends(ur5, name, backend):
    """An infinite and a NaN angle in a batch: those two states non-finite, the others as alone (no LinAlgError
    from the numpy backend's solves)."""
    rng = np.random.default_rng(11)
    fn = getattr(ps, name)
    args = [rng.uniform(-1.0, 1.0, (5, 6)) for _ in BY_NAME[name].arguments]
    alone = fn(ur5, *[a[[0, 2, 4]] for a in args], backend=backend)
    args[0][1, 2] = np.inf
    args[0][3, 0] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        out = fn(ur5, *args, backend=backend)
    assert not np.all(np.isfinite(out[1]))
    assert not np.all(np.isfinite(out[3]))
    np.testing.assert_array_equal(out[[0, 2, 4]], alone)


def test_a_singular_finite_mass_matrix_state_does_not_fail_the_batch():
    """solve_states: an exactly singular M in one state is NaN there, the other states solved as alone."""
    from phasescrew.engine.numpy._ops import solve_states
    rng = np.random.default_rng(5)
    A = rng.normal(size=(4, 3, 3))
    M = A @ A.transpose(0, 2, 1) + np.eye(3)
    M[2] = 0.0
    b = rng.normal(size=(4, 3))
    x = solve_states(M, b)
    assert np.all(np.isnan(x[2]))
    np.testing.assert_array_equal(x[[0, 1, 3]], np.linalg.solve(M[[0, 1, 3]], b[[0, 1, 3], :, None])[..., 0])


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_a_batch_mismatch_between_q_and_v_names_the_arguments(ur5, backend):
    with pytest.raises(InvalidInputError, match=r"inverse_dynamics: the leading \(batch\) axes.*q \(3, 6\), "
                                                r"v \(4, 6\), a \(3, 6\)"):
        ps.inverse_dynamics(ur5, np.zeros((3, 6)), np.zeros((4, 6)), np.zeros((3, 6)), backend=backend)


@pytest.mark.parametrize(("bad", "fragment"), [
    ([[0.0] * 6, [0.0] * 5], "is not a rectangular array"),
    ([0.0, 0.1, None, 0.3, 0.4, 0.5], "holds None"),
    ([[0.0] * 6, [0.0, None, 0.0, 0.0, 0.0, 0.0]], "holds None"),
    (None, "is None"),
], ids=["ragged", "None-in-list", "None-in-nested-list", "None"])
@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_ragged_lists_and_none_are_clear_errors_naming_the_argument(ur5, bad, fragment, backend):
    with pytest.raises(InvalidInputError, match=f"kinetic_energy: v {fragment}"):
        ps.kinetic_energy(ur5, np.zeros(6), bad, backend=backend)
    with pytest.raises(InvalidInputError, match=f"mass_matrix: q {fragment}"):
        ps.mass_matrix(ur5, bad, backend=backend)


@pytest.mark.parametrize("name", ["mass_matrix", "link_poses", "link_inertias", "integrate", "neutral_configuration"])
def test_a_first_argument_that_is_not_a_chain_is_a_clear_error(name):
    with pytest.raises(InvalidInputError, match=f"{name}: the first argument must be a phasescrew Chain.*got str"):
        getattr(ps, name)("ur5", *([np.zeros(6)] * (2 if name == "integrate" else
                                                     0 if name == "neutral_configuration" else 1)))


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_every_public_engine_function_takes_backend(ur5, backend):
    import inspect
    from phasescrew import engine
    q = np.full(6, 0.3)
    for name in engine.__all__:
        fn = getattr(engine, name)
        if not callable(fn) or isinstance(fn, type) or name in ("get_backend", "set_backend", "use_backend",
                                                                "backend_info", "num_threads", "set_num_threads",
                                                                "prepare_to_fork", "warm_up"):
            continue
        params = list(inspect.signature(fn).parameters)
        assert "backend" in params, name
        states = [q] * sum(p in ("q", "v", "a", "tau", "p") for p in params)
        fn(ur5, *states, **({"frame": "tool0"} if "frame" in params else {}), backend=backend)
    np.testing.assert_array_equal(ps.link_poses(ur5, q, backend=backend)[0], ps.link_poses(ur5, q)[0])
    with pytest.raises(InvalidInputError, match="backend must be one of"):
        ps.link_inertias(ur5, q, backend="gpu")


@pytest.fixture(scope="module", params=[("ur5", True), ("panda", False)], ids=["ur5-free-base", "panda-9-joints"])
def twelve_columns(request):
    """More than eight motion columns: numpy's pairwise sums over the joints would see them."""
    import warnings as w
    with w.catch_warnings():
        w.simplefilter("ignore")
        return ps.load_robot(request.param[0], floating_base=request.param[1])


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
@pytest.mark.parametrize("name", DYNAMICS_NAMES)
def test_every_state_of_a_batch_is_bitwise_the_state_alone(twelve_columns, name, backend):
    from phasescrew.reference import draw_states
    chain = twelve_columns
    st = dict(draw_states(chain, 6, 3))
    st["p"] = st["v"]
    args = [st[a] for a in BY_NAME[name].arguments]
    fn = getattr(ps, name)
    batch = fn(chain, *args, backend=backend)
    alone = np.stack([fn(chain, *[a[i:i + 1] for a in args], backend=backend)[0] for i in range(6)])
    np.testing.assert_array_equal(batch, alone)


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_an_out_that_is_an_input_is_refused_and_the_input_kept(ur5, backend):
    q = np.random.default_rng(2).uniform(-1, 1, (4, 6))
    kept = q.copy()
    with pytest.raises(InvalidInputError, match="out must not overlap the input arrays"):
        ps.gravity_torque(ur5, q, out=q, backend=backend)
    np.testing.assert_array_equal(q, kept)


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_the_space_jacobian_is_c_contiguous_so_empty_like_it_is_a_valid_out(ur5, backend):
    q = np.zeros((4, 6))
    J = ps.space_jacobian(ur5, q, backend=backend)
    assert J.flags.c_contiguous
    out = np.empty_like(J)
    assert ps.space_jacobian(ur5, q, out=out, backend=backend) is out
    strided = np.empty((4, 6, 6)).swapaxes(1, 2)
    with pytest.raises(InvalidInputError, match="not C-contiguous"):
        ps.space_jacobian(ur5, q, out=strided, backend=backend)


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_positional_keyword_and_default_arguments_give_the_same_result_and_leave_the_input_writeable(ur5, backend):
    q = np.random.default_rng(3).uniform(-1.0, 1.0, (4, 6))
    frame = ur5.frame_names[-1]
    f = ps.engine.frame_jacobian
    ref = f(ur5, q, frame=frame, reference="LOCAL", backend=backend)
    np.testing.assert_array_equal(f(ur5, q, frame, backend=backend), ref)            # the default reference
    np.testing.assert_array_equal(f(ur5, q, frame, "LOCAL", backend=backend), ref)
    np.testing.assert_array_equal(f(ur5, q=q, frame=frame, backend=backend), ref)
    assert q.flags.writeable                                         # flattening never froze the caller's array
    with pytest.raises(TypeError):
        f(ur5, q, backend=backend)                                   # the frame missing
    with pytest.raises(TypeError):
        f(ur5, q, frame, "LOCAL", "spatial", backend=backend)        # one argument too many


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_states_that_broadcast_still_broadcast(ur5, backend):
    rng = np.random.default_rng(4)
    q, v = rng.uniform(-1.0, 1.0, (1, 6)), rng.uniform(-1.0, 1.0, (3, 6))
    got = ps.engine.frame_velocity(ur5, q, v, ur5.frame_names[-1], backend=backend)
    want = np.stack([ps.engine.frame_velocity(ur5, q[0], x, ur5.frame_names[-1], backend=backend) for x in v])
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("backend", ["numpy", "compiled"])
def test_a_zero_ball_quaternion_names_its_joint_and_counts_the_states(backend):
    from phasescrew.model.random_mjcf import random_mjcf
    from phasescrew.model.random_urdf import NumpyDraw
    chain = next(c for c in (ps.load_mjcf(random_mjcf(NumpyDraw(np.random.default_rng(s)), 6)) for s in range(40))
                 if list(c.joint_types).count("spherical") >= 2)
    balls = [j for j, t in enumerate(chain.joint_types) if t == "spherical"]
    j = balls[1]                                                     # not the first quaternion of the chain
    q = np.tile(np.asarray(ps.engine.neutral_configuration(chain)), (5, 1))
    qi = chain.q_index[j]
    q[[1, 3], qi:qi + 4] = 0.0
    with pytest.raises(InvalidInputError, match=rf"quaternion q\[{qi}:{qi + 4}\] of spherical joint "
                                                rf"'{chain.joint_names[j]}' is zero in 2 state\(s\)"):
        ps.engine.center_of_mass(chain, q, backend=backend)
