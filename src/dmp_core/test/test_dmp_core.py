"""Property tests for dmp_core (fixed seeds, a few seconds once compiled)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import dmp_core as dc
from dmp_core import DMP, CartesianDMP
from dmp_core import _fit_kernels as fk

PKG_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# --------------------------------------------------------------------------
# demonstrations
def min_jerk(u):
    u = np.clip(u, 0.0, 1.0)
    return 10 * u**3 - 15 * u**4 + 6 * u**5


def smooth_bump(u):
    """Bump with zero velocity and acceleration at both ends, peak 1."""
    u = np.clip(u, 0.0, 1.0)
    return 64.0 * u**3 * (1.0 - u) ** 3


def pose_demo(T=2.0, n=2001, seed=0):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, T, n)
    u = t / T
    mj = min_jerk(u)
    p0 = np.array([0.4, -0.2, 0.5])
    p1 = p0 + rng.uniform(-0.3, 0.3, 3)
    bump = smooth_bump(u)
    p = p0 + np.outer(mj, p1 - p0) + np.outer(bump, [0.0, 0.05, 0.03])
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    ang = 1.2 * mj + 0.2 * bump
    q = np.column_stack([np.cos(ang / 2), np.outer(np.sin(ang / 2), axis)])
    return t, p, q


def bump_demo_1d(T=1.0, n=1001, x0=0.0, g=1.0, bump=0.5):
    t = np.linspace(0.0, T, n)
    u = t / T
    return t, x0 + (g - x0) * min_jerk(u) + bump * smooth_bump(u)


def rot_err(qa, qb):
    return np.linalg.norm(dc.quaternion_error(qa, qb), axis=-1)


@pytest.fixture(scope="module")
def _fitted_once():
    t, p, q = pose_demo()
    return t, p, q, CartesianDMP(n_basis=30).fit(t, p, q)


@pytest.fixture
def fitted(_fitted_once):
    """The learned pose DMP, restored to its learned configuration."""
    t, p, q, dmp = _fitted_once
    dmp.tau = dmp.duration_
    dmp.goal_filter_gain = 0.0
    dmp.phase_stop_gain = 0.0
    dmp.reset()
    dmp.set_goal(p[-1], q[-1])
    return _fitted_once


# --------------------------------------------------------------------------
def test_converges_to_goal(fitted):
    t, p, q, dmp = fitted
    dmp.reset()
    new_p = p[-1] + [0.05, -0.03, 0.04]
    new_q = dc.quaternion_multiply(dc.quaternion_from_rotvec([0.2, -0.1, 0.3]), q[-1])
    dmp.set_goal(new_p, new_q)
    _, P, V, _, Q, W = dmp.rollout(0.002, t_end=2.0 * dmp.tau)
    assert np.linalg.norm(P[-1] - new_p) < 1e-5
    assert rot_err(Q[-1], new_q) < 1e-5
    assert np.abs(V[-1]).max() < 1e-4 and np.abs(W[-1]).max() < 1e-4
    dmp.set_goal(p[-1], q[-1])


def test_reproduces_demo(fitted):
    t, p, q, dmp = fitted
    dmp.reset()
    T, P, V, A, Q, W = dmp.rollout(0.001)
    assert np.allclose(T, t)
    rmse_p = np.sqrt(np.mean(np.sum((P - p) ** 2, axis=1)))
    rmse_r = np.sqrt(np.mean(rot_err(Q, q) ** 2))
    assert rmse_p < 1e-4  # < 0.1 mm
    assert np.degrees(rmse_r) < 0.03


def test_step_equals_rollout(fitted):
    _, _, _, dmp = fitted
    dmp.reset()
    _, P, V, A, Q, W = dmp.rollout(0.004)
    dmp.reset()
    for k in range(1, P.shape[0]):
        p, v, a, q, w = dmp.step(0.004)
    assert np.array_equal(p, P[-1]) and np.array_equal(v, V[-1])
    assert np.array_equal(a, A[-1]) and np.array_equal(q, Q[-1])
    assert np.array_equal(w, W[-1])
    assert dmp.done


def test_tau_scales_time_exactly(fitted):
    _, _, _, dmp = fitted
    dmp.reset()
    T1, P1, V1, A1, Q1, W1 = dmp.rollout(0.002)
    tau = dmp.tau
    dmp.tau = 2.0 * tau
    T2, P2, V2, A2, Q2, W2 = dmp.rollout(0.004)
    dmp.tau = tau
    assert np.allclose(T2, 2.0 * T1)
    np.testing.assert_allclose(P2, P1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(Q2, Q1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(V2, 0.5 * V1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(W2, 0.5 * W1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(A2, 0.25 * A1, rtol=0, atol=1e-10)


def test_tau_learned_in_normalised_time():
    for T in (0.5, 3.0):
        t, y = bump_demo_1d(T=T, n=int(T * 1000) + 1)
        dmp = DMP().fit(t, y)
        assert dmp.tau == pytest.approx(T)
        _, Y, _, _ = dmp.rollout(0.001)
        assert np.sqrt(np.mean((Y[:, 0] - y) ** 2)) < 2e-4


def test_dt_1ms_and_2ms_agree(fitted):
    _, _, _, dmp = fitted
    dmp.reset()
    _, P1, V1, _, Q1, W1 = dmp.rollout(0.001)
    _, P2, V2, _, Q2, W2 = dmp.rollout(0.002)
    assert np.abs(P1[::2] - P2).max() < 1e-6  # 1 micrometre
    assert rot_err(Q1[::2], Q2).max() < 1e-5  # 10 microradians
    assert np.abs(V1[::2] - V2).max() < 5e-5


def test_start_and_goal_shift_adapt_shape():
    """Thesis Fig. 2.6: start +0.4 and goal +0.2 keep the shape."""
    t, y = bump_demo_1d(x0=0.3, g=1.0, bump=0.3)
    dmp = DMP().fit(t, y)
    dmp.reset(position=[0.3 + 0.4])
    dmp.set_goal([1.0 + 0.2])
    _, Y, _, _ = dmp.rollout(0.001, t_end=2.0)
    Y = Y[:, 0]
    assert Y[0] == pytest.approx(0.7)
    assert Y[-1] == pytest.approx(1.2, abs=1e-5)
    offset = Y[:1001] - y
    # the difference is a smooth transition from +0.4 to +0.2: no new bumps
    assert offset.max() <= 0.4 + 1e-6 and offset.min() >= 0.2 - 1e-3
    assert np.all(np.diff(offset) <= 1e-9)
    # the velocity profile keeps the demonstrated shape
    v_demo = np.gradient(y, t)
    v_new = np.gradient(Y[:1001], t)
    assert np.corrcoef(v_demo, v_new)[0, 1] > 0.98


@pytest.mark.parametrize("formulation", ["modified", "original"])
def test_sign_flip_of_goal(formulation):
    """Figs. 2.8/2.9: only the original formulation mirrors the movement.

    The demo 0 -> 1 first rises above its goal (a bump). With the goal moved
    to -0.5 (``g - x0`` changes sign) the original formulation scales the
    whole movement by -0.5 (mirrored: the bump overshoots below the new
    goal), the modified one keeps
    the demonstrated shape plus a smooth offset: its bump stays on the upper
    side and it approaches the new goal from above.
    """
    t, y = bump_demo_1d(x0=0.0, g=1.0, bump=0.5)
    dmp = DMP(formulation=formulation).fit(t, y)
    dmp.set_goal([-0.5])
    _, Y, _, _ = dmp.rollout(0.001, t_end=2.0)
    assert Y[-1, 0] == pytest.approx(-0.5, abs=1e-4)
    Y = Y[: len(t), 0]
    if formulation == "original":
        np.testing.assert_allclose(Y, -0.5 * y, atol=2e-4)  # mirrored
        assert Y.min() < -0.5 - 0.02
    else:
        offset = Y - y
        assert np.all(np.diff(offset) <= 1e-9)  # smooth offset
        assert Y.min() > -0.5 - 1e-4  # not mirrored


def test_modified_copes_with_goal_equal_start():
    t = np.linspace(0.0, 1.0, 1001)
    y = 0.2 + 0.3 * smooth_bump(t)  # a loop back to the start
    dmp = DMP(formulation="modified").fit(t, y)
    _, Y, _, _ = dmp.rollout(0.001)
    assert np.sqrt(np.mean((Y[:, 0] - y) ** 2)) < 1e-4
    orig = DMP(formulation="original").fit(t, y)  # cannot represent it ...
    _, Y, _, _ = orig.rollout(0.001)
    assert np.all(np.isfinite(Y))  # ... but does not blow up
    assert np.abs(Y[:, 0] - 0.2).max() < 1e-5


def test_zero_forcing_is_critically_damped_spring():
    """Fig. 2.1: K = 50, tau = 1, x0 = 1.1, g = 2.2, f = 0."""
    dmp = DMP(formulation="original", k=50.0).initialize([1.1], [2.2], 1.0)
    assert dmp.d == pytest.approx(2.0 * np.sqrt(50.0))
    T, X, V, A = dmp.rollout(0.001)
    w = np.sqrt(50.0)
    x0, g = 1.1, 2.2
    x = g + (x0 - g) * (1 + w * T) * np.exp(-w * T)
    v = (g - x0) * w * w * T * np.exp(-w * T)
    a = (g - x0) * w * w * (1 - w * T) * np.exp(-w * T)
    np.testing.assert_allclose(X[:, 0], x, atol=1e-12)
    np.testing.assert_allclose(V[:, 0], v, atol=1e-10)
    np.testing.assert_allclose(A[:, 0], a, atol=1e-8)
    assert np.all(np.diff(X[:, 0]) > 0) and X[:, 0].max() < g  # no overshoot


def test_quaternion_norm_and_sign(fitted):
    t, p, q, dmp = fitted
    dmp.reset()
    _, _, _, _, Q, _ = dmp.rollout(0.001, t_end=2 * dmp.tau)
    np.testing.assert_allclose(np.linalg.norm(Q, axis=1), 1.0, atol=1e-14)
    # -q for some demo samples: same learned movement
    rng = np.random.default_rng(3)
    flip = np.where(rng.random(len(t)) < 0.5, -1.0, 1.0)[:, None]
    dmp2 = CartesianDMP(n_basis=30).fit(t, p, q * flip)
    _, _, _, _, Q2, _ = dmp2.rollout(0.001, t_end=2 * dmp.tau)
    assert rot_err(Q, Q2).max() < 1e-9
    # -g as goal: same rotation
    dmp2.set_goal(quaternion=-q[-1])
    _, _, _, _, Q3, _ = dmp2.rollout(0.001, t_end=2 * dmp.tau)
    assert rot_err(Q, Q3).max() < 1e-9
    # rotvec / exp round trip and sign invariance
    r = rng.normal(size=(50, 3))
    r *= (rng.uniform(0, np.pi, 50) / np.linalg.norm(r, axis=1))[:, None]
    qq = dc.quaternion_from_rotvec(r)
    np.testing.assert_allclose(dc.rotvec_from_quaternion(qq), r, atol=1e-12)
    np.testing.assert_allclose(dc.rotvec_from_quaternion(-qq), r, atol=1e-12)


def test_no_drift_after_the_end(fitted):
    _, p, _, dmp = fitted
    for goal in (p[-1], p[-1] + [0.05, 0.05, 0.05]):
        dmp.reset()
        dmp.set_goal(goal)
        T, P, V, _, Q, W = dmp.rollout(0.002, t_end=6.0 * dmp.tau)
        after = T >= dmp.tau
        dist = np.linalg.norm(P[after] - goal, axis=1)
        # never more than 0.1 mm farther from the goal than at the end
        assert dist.max() <= max(dist[0], 1e-4)
        # settled: from 2 tau to 6 tau it stays put at the goal
        late = T >= 2.0 * dmp.tau
        assert np.linalg.norm(P[late] - goal, axis=1).max() < 2e-6
        assert np.abs(V[late]).max() < 1e-5 and np.abs(W[late]).max() < 1e-5
    dmp.set_goal(p[-1])


def test_start_from_moving_state():
    """A demo cut out of a longer motion is reproduced from its first sample."""
    t_full = np.linspace(0.0, 2.0, 2001)
    u = t_full / 2.0
    full = np.column_stack([min_jerk(u), 0.5 * min_jerk(u) ** 2, 0.1 * u])
    cut = slice(500, 1601)
    t = t_full[cut] - t_full[cut][0]
    y = full[cut]
    dmp = DMP().fit(t, y)
    assert np.abs(dmp.start_velocity_).max() > 0.1  # moving at the start
    _, Y, V, _ = dmp.rollout(0.001)
    assert np.sqrt(np.mean(np.sum((Y - y) ** 2, axis=1))) < 2e-4
    np.testing.assert_allclose(V[0], np.gradient(y, t, axis=0, edge_order=2)[0], atol=1e-9)
    # take over from a moving arm: position and velocity are continuous
    dmp.reset(position=y[0] + 0.01, velocity=[0.3, -0.2, 0.1])
    x, v, a = dmp.step(0.001)
    assert np.abs(v - [0.3, -0.2, 0.1]).max() < 0.05
    assert np.abs(x - (y[0] + 0.01 + 0.001 * np.array([0.3, -0.2, 0.1]))).max() < 1e-5


def test_cartesian_start_velocity(fitted):
    t, p, q, _ = fitted
    dmp = CartesianDMP().fit(t[300:], p[300:], q[300:])
    assert np.linalg.norm(dmp.start_velocity_) > 0.01
    assert np.linalg.norm(dmp.start_angular_velocity_) > 0.01
    _, P, V, _, Q, W = dmp.rollout(0.001)
    assert np.sqrt(np.mean(np.sum((P - p[300:]) ** 2, axis=1))) < 2e-4
    assert np.degrees(np.sqrt(np.mean(rot_err(Q, q[300:]) ** 2))) < 0.05
    np.testing.assert_allclose(W[0], dmp.start_angular_velocity_)


def test_nonuniform_timestamps():
    rng = np.random.default_rng(1)
    t = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 1500)]))
    u = t
    y = min_jerk(u) + 0.2 * smooth_bump(u)
    dmp = DMP().fit(t, y)
    T, Y, _, _ = dmp.rollout(0.001)
    assert np.sqrt(np.mean((Y[:, 0] - np.interp(T, t, y)) ** 2)) < 3e-4


def test_given_derivatives_match_estimated(fitted):
    t, p, q, dmp = fitted
    w = dc.angular_velocities_from_quaternions(t, q)
    dmp2 = CartesianDMP().fit(t, p, q, velocities=np.gradient(p, t, axis=0), angular_velocities=w)
    assert np.abs(dmp2.weights_ - dmp.weights_).max() < 1e-3 * np.abs(dmp.weights_).max()


def test_ridge_more_accurate_than_lwr():
    t, p, q = pose_demo(seed=5)
    errs = {}
    for reg in ("ridge", "lwr"):
        dmp = CartesianDMP(regression=reg).fit(t, p, q)
        _, P, _, _, Q, _ = dmp.rollout(0.001)
        errs[reg] = np.sqrt(np.mean(np.sum((P - p) ** 2, axis=1)))
    assert errs["ridge"] < 0.1 * errs["lwr"]


def test_kernels_match_numpy_reference():
    t, p, q = pose_demo(n=301)
    rng = np.random.default_rng(2)
    t = np.sort(rng.uniform(0, 2, 301))
    out = np.empty((301, 3))
    fk.gradient(t, p, out, 0)
    np.testing.assert_allclose(out, np.gradient(p, t, axis=0, edge_order=2), rtol=1e-9, atol=1e-9)
    fk.angular_velocity(t, q, out, 0)
    np.testing.assert_allclose(
        out, dc.angular_velocities_from_quaternions(t, q), rtol=1e-9, atol=1e-9
    )
    s = dc.phase(t, 6.9, 2.0)
    f = rng.normal(size=(301, 4))
    c = dc.basis_centers(20, 6.9)
    h = dc.basis_widths(c)
    for reg, ref in (("ridge", dc.ridge_weights), ("lwr", dc.lwr_weights)):
        dmp = DMP(n_basis=20, regression=reg, alpha_s=6.9)
        gram, rhs, den = np.zeros((20, 20)), np.zeros((20, 4)), np.zeros(20)
        fk.regression_sums(
            s, np.ascontiguousarray(f), np.ones(s.size), c, h, reg == "ridge", gram, rhs, den
        )
        np.testing.assert_allclose(
            dmp._finish_weights(gram, rhs, den, reg == "ridge"),
            ref(s, f, c, h),
            rtol=1e-6,
            atol=1e-8,
        )


def test_learning_kernels_match_numpy_reference():
    t, p, q = pose_demo(n=301)
    rng = np.random.default_rng(3)
    q_in = q * rng.choice([-1.0, 1.0], (301, 1)) * rng.uniform(0.5, 2.0, (301, 1))
    q_out = np.empty_like(q_in)
    assert fk.unit_quaternions(q_in, q_out)
    np.testing.assert_array_equal(
        q_out, dc.quaternion_continuous(q_in / np.linalg.norm(q_in, axis=1, keepdims=True))
    )
    q_in[7] = 0.0
    assert not fk.unit_quaternions(q_in, q_out)
    # forcing targets: the same arithmetic as the numpy functions, bit for bit
    ge, yd, ydd = rng.normal(size=(3, 301, 3))
    s = dc.phase(t, 6.9, 2.0)
    amp = np.array([0.3, 0.0, -0.2])
    out = np.empty((301, 3))
    for modified, ref in ((True, dc.forcing_target_modified), (False, dc.forcing_target_original)):
        fk.forcing_targets(ge, yd, ydd, s, amp, 2.0, 150.0, 24.0, modified, out)
        np.testing.assert_array_equal(out, ref(ge, yd, ydd, s, amp, 2.0, 150.0, 24.0))
    # rotation errors from small to half a turn, either sign of w
    ang = np.concatenate([10.0 ** np.linspace(-13, 0, 60), np.linspace(1.0, np.pi, 60)])
    axis = rng.normal(size=(120, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    b = dc.quaternion_from_rotvec(rng.normal(size=(120, 3)))
    a = dc.quaternion_multiply(dc.quaternion_from_rotvec(axis * ang[:, None]), b)
    a[::2] *= -1.0
    r = np.array([fk.quat_log_error(*a[k], *b[k]) for k in range(120)])
    np.testing.assert_allclose(r, dc.quaternion_error(a, b), rtol=1e-14, atol=0.0)


@pytest.mark.parametrize("n", [5, 64, 301])
def test_regression_sums_independent_of_sample_order(n):
    """Blocks of samples in any order, full or partial, give the same sums."""
    rng = np.random.default_rng(n)
    s = dc.phase(np.sort(rng.uniform(0, 2, n)), 6.9, 2.0)
    f = rng.normal(size=(n, 4))
    sw = rng.uniform(0.5, 1.5, n)
    c = dc.basis_centers(20, 6.9)
    h = dc.basis_widths(c)
    perm = rng.permutation(n)
    for normalized in (True, False):
        sums = []
        for k in (np.arange(n), perm):
            out = (np.zeros((20, 20)), np.zeros((20, 4)), np.zeros(20))
            fk.regression_sums(s[k], f[k], sw[k], c, h, normalized, *out)
            sums.append(out)
        for a, b in zip(*sums):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)


def test_phase_stopping_slows_the_phase(fitted):
    _, p, q, dmp = fitted
    dmp.reset()
    dmp.phase_stop_gain = 1000.0
    stuck = p[0].copy()
    for _ in range(200):
        dmp.step(0.002, current_position=stuck, current_quaternion=q[0])
    s_stopped = dmp.phase
    dmp.reset()
    for _ in range(200):  # a robot that follows exactly: no slowing
        dmp.step(0.002)
    s_free = dmp.phase
    dmp.phase_stop_gain = 0.0
    s_nominal = dc.phase(0.4, dmp.alpha_s, dmp.tau)
    assert s_free == pytest.approx(s_nominal, rel=1e-6)
    assert s_stopped > 1.2 * s_nominal


def test_goal_filter_smooths_goal_jump(fitted):
    _, p, _, dmp = fitted

    def accelerations(gain, jump):
        dmp.goal_filter_gain = gain
        dmp.reset()
        acc = []
        k_jump = int(0.5 * dmp.tau / 0.002)
        for k in range(int(1.5 * dmp.tau / 0.002)):
            if k == k_jump and jump:
                dmp.set_goal(p[-1] + [0.05, 0.05, 0.05])
            acc.append(dmp.step(0.002)[2].copy())
        return np.array(acc), dmp.step(0.002)[0].copy()

    ref, _ = accelerations(0.0, False)
    raw, _ = accelerations(0.0, True)
    filt, end = accelerations(10.0, True)
    dmp.goal_filter_gain = 0.0
    dmp.set_goal(p[-1])
    spike_raw = np.linalg.norm(raw - ref, axis=1).max()
    spike_filt = np.linalg.norm(filt - ref, axis=1).max()
    assert spike_filt < 0.3 * spike_raw
    assert np.linalg.norm(end - (p[-1] + 0.05)) < 2e-3


def test_goal_start_and_tau_change_online(fitted):
    _, p, q, dmp = fitted
    dmp.reset()
    for k in range(3000):
        if k == 300:
            dmp.tau = 1.5 * dmp.duration_
        if k == 600:
            dmp.set_start(position=p[0] + 0.01)
        x, v, a, qq, w = dmp.step(0.002)
        assert np.isfinite(x).all() and abs(np.linalg.norm(qq) - 1) < 1e-12
    dmp.tau = dmp.duration_
    assert np.linalg.norm(x - p[-1]) < 1e-4


def test_serialisation_round_trip_is_bit_exact(fitted):
    _, _, _, dmp = fitted
    dmp.reset()
    d = json.loads(json.dumps(dmp.to_dict()))
    for key in (
        "formulation",
        "k",
        "d",
        "alpha_s",
        "centers",
        "widths",
        "weights",
        "start_position",
        "start_quaternion",
        "goal_position",
        "goal_quaternion",
        "start_velocity",
        "start_angular_velocity",
        "duration",
        "goal_filter_gain",
        "phase_stop_gain",
    ):
        assert key in d
    assert np.shape(d["weights"]) == (6, dmp.n_basis)
    other = CartesianDMP.from_dict(d)
    a = dmp.rollout(0.001)
    b = other.rollout(0.001)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)
    t, y = bump_demo_1d()
    d1 = DMP(formulation="original").fit(t, y)
    d2 = DMP.from_dict(json.loads(json.dumps(d1.to_dict())))
    for x, y in zip(d1.rollout(0.001), d2.rollout(0.001)):
        assert np.array_equal(x, y)


def test_bad_input_raises_value_error_naming_argument(fitted):
    t, p, q, dmp = fitted
    with pytest.raises(ValueError, match="positions"):
        CartesianDMP().fit(t, p[:, :2], q)
    with pytest.raises(ValueError, match="quaternions"):
        CartesianDMP().fit(t, p, q[:-1])
    bad = p.copy()
    bad[5, 1] = np.nan
    with pytest.raises(ValueError, match="positions"):
        CartesianDMP().fit(t, bad, q)
    with pytest.raises(ValueError, match=r"^t must be strictly increasing"):
        CartesianDMP().fit(t[::-1], p, q)
    with pytest.raises(ValueError, match="velocities"):
        CartesianDMP().fit(t, p, q, velocities=p[:10])
    zero = q.copy()
    zero[3] = 0.0
    with pytest.raises(ValueError, match="quaternions contains a quaternion with zero norm"):
        CartesianDMP().fit(t, p, zero)
    with pytest.raises(ValueError, match="quaternion"):
        dmp.set_goal(quaternion=[1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="position"):
        dmp.set_goal(position=[np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="current_position"):
        dmp.step(0.001, current_position=np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match="current_quaternion"):
        dmp.step(0.001, current_quaternion=[1.0, 0.0])
    with pytest.raises(ValueError, match="dt"):
        dmp.step(float("nan"))
    with pytest.raises(ValueError, match="tau"):
        dmp.tau = -1.0
    with pytest.raises(ValueError, match="formulation"):
        DMP(formulation="foo")
    with pytest.raises(ValueError, match="n_basis"):
        DMP(n_basis=0)
    with pytest.raises(ValueError, match="positions"):
        DMP().fit(t, np.ones((len(t), 2, 2)))
    dmp.reset()


def test_never_imports_rclpy():
    code = (
        "import sys, dmp_core, numpy as np\n"
        "d = dmp_core.DMP().initialize([0.0], [1.0], 1.0)\n"
        "d.step(0.001)\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in "
        "('rclpy', 'rosidl_runtime_py', 'rclpy_message_converter')]\n"
        "assert not bad, bad\n"
        "print('ok')\n"
    )
    env = dict(os.environ)
    env["PYTHONPATH"] = PKG_ROOT + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
