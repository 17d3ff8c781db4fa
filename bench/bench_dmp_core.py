"""Benchmarks of dmp_core against movement_primitives and pydmps (run by hand).

    python bench/bench_dmp_core.py [--quick] [--learning-only]

Peers are optional (bench/requirements-peers.txt); a missing peer is skipped.
Every figure is a median over repeats measured in this run, and every ratio
compares to a peer measured in the same run. Quaternions are wxyz.
"""

import argparse
import importlib.util
import os
import time

import numpy as np
from timing import median_wall_time

import dmp_core as dc

try:
    import movement_primitives.dmp as mp_dmp

    if importlib.util.find_spec("pytransform3d") is None:  # CartesianDMP's rotations
        raise ImportError("pytransform3d")
except ImportError:  # pragma: no cover
    mp_dmp = None
try:
    import pydmps
    import pydmps.dmp_discrete
except ImportError:  # pragma: no cover
    pydmps = None

T_DEMO = 5.0
P0 = np.array([0.45, -0.25, 0.30])
P1 = np.array([0.60, 0.20, 0.55])
AXIS = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
ANGLE = np.pi / 2
GOAL_SHIFT = np.array([0.05, 0.05, 0.05])  # 8.66 cm


def min_jerk(u):
    u = np.clip(u, 0.0, 1.0)
    return 10 * u**3 - 15 * u**4 + 6 * u**5


def demo(n):
    """5 s minimum-jerk pose demo with n samples (quaternions wxyz)."""
    t = np.linspace(0.0, T_DEMO, n)
    s = min_jerk(t / T_DEMO)
    p = P0 + np.outer(s, P1 - P0)
    q = dc.quaternion_from_rotvec(np.outer(ANGLE * s, AXIS))
    q = dc.quaternion_multiply(q, [1.0, 0.0, 0.0, 0.0])
    return t, p, q


def mp_cartesian_dmp(t, y):
    """movement_primitives' CartesianDMP (30 weights a dimension, 1 ms) imitating poses ``y``.

    ``y`` is (n, 7): positions and wxyz quaternions at the times ``t``.
    """
    d = mp_dmp.CartesianDMP(execution_time=T_DEMO, dt=0.001, n_weights_per_dim=30)
    d.imitate(t, y)
    return d


def pydmps_dmp(p, dt):
    """pydmps' discrete DMP of the positions ``p`` (n, 3), 30 basis functions, step ``dt``."""
    d = pydmps.dmp_discrete.DMPs_discrete(n_dmps=3, n_bfs=30, dt=dt)
    d.imitate_path(y_des=p.T, plot=False)
    return d


def step_times_us(reset, set_goal, step, goals, moves, goal_every=20):
    """Wall time [us] of each step of ``moves`` movements after a warm-up one (discarded).

    Each movement calls ``reset()``, then ``step()`` once per row of ``goals`` [m], with
    ``set_goal(goals[k])`` inside the timed step every ``goal_every`` steps. A lambda around the
    DMP's step adds its own call to every timed step: 14 ns (``timeit``, 42.7 ns against 29.0 ns
    for the bare call), within the run-to-run spread of the dmp_core median (1.02 to 1.14 us).
    """
    movements = []
    for _ in range(moves + 1):
        reset()
        times = []
        for k in range(len(goals)):
            start = time.perf_counter_ns()
            if k % goal_every == 0:
                set_goal(goals[k])
            step()
            times.append(time.perf_counter_ns() - start)
        movements.append(times)
    return np.array(movements[1:], dtype=float).ravel() * 1e-3


def ratio(peer, ours):
    return f"{peer / ours:8.1f}x" if peer is not None else "   (n/a)"


def fmt_ms(x):
    return f"{1e3 * x:9.2f} ms" if x is not None else "     skipped"


def rmse_pose(P, Q, p, q):
    e_p = np.sqrt(np.mean(np.sum((P - p) ** 2, axis=1)))
    e_r = np.sqrt(np.mean(np.sum(dc.quaternion_error(Q, q) ** 2, axis=1)))
    return 1e3 * e_p, np.degrees(e_r)


# --------------------------------------------------------------------------
def bench_learning(quick):
    print("\n== learn a pose DMP, 30 basis functions per dimension ==")
    print(
        f"{'samples':>8} {'dmp_core':>12} {'movement_primitives':>20} {'ratio':>9}"
        f" {'pydmps(3-D pos)':>16} {'ratio':>9}"
    )
    dc.CartesianDMP(30).fit(*demo(200))  # compile / load caches
    for n in (1000, 10000, 60000):
        t, p, q = demo(n)
        ours = median_wall_time(lambda: dc.CartesianDMP(30).fit(t, p, q), 5 if quick else 21)
        mp = None
        if mp_dmp is not None and not (quick and n > 10000):
            Y = np.hstack([p, q])
            mp = median_wall_time(lambda: mp_cartesian_dmp(t, Y), 1 if n > 10000 else 3)
        pyd = None
        if pydmps is not None:
            pyd = median_wall_time(lambda: pydmps_dmp(p, 1.0 / n), 3)
        print(
            f"{n:8d} {fmt_ms(ours)} {fmt_ms(mp):>20} {ratio(mp, ours)}"
            f" {fmt_ms(pyd):>16} {ratio(pyd, ours)}"
        )


def bench_step(quick):
    print("\n== step a pose DMP at 1 kHz, goal changed at 50 Hz (per step) ==")
    t, p, q = demo(5001)
    n_moves = 2 if quick else 5
    rng = np.random.default_rng(0)
    dmp = dc.CartesianDMP(30).fit(t, p, q)
    goals = p[-1] + rng.normal(scale=0.01, size=(5000, 3))
    ours = step_times_us(dmp.reset, dmp.set_goal, lambda: dmp.step(0.001), goals, n_moves)
    print(
        f"dmp_core            median {np.median(ours):7.2f} us   "
        f"p99 {np.percentile(ours, 99):7.2f} us   ({ours.size} steps)"
    )
    if mp_dmp is not None:
        d = mp_cartesian_dmp(t, np.hstack([p, q]))
        y0 = np.hstack([p[0], q[0]])
        state = []  # [pose (7,), velocity (6,)] of the movement

        def mp_reset():
            d.reset()
            d.configure(start_y=y0, goal_y=np.hstack([p[-1], q[-1]]))
            state[:] = [y0.copy(), np.zeros(6)]

        def mp_step():
            state[:] = d.step(*state)

        mp = step_times_us(
            mp_reset,
            lambda g: d.configure(goal_y=np.hstack([g, q[-1]])),
            mp_step,
            goals,
            max(1, n_moves // 2),
        )
        print(
            f"movement_primitives median {np.median(mp):7.2f} us   "
            f"p99 {np.percentile(mp, 99):7.2f} us   ratio (median) "
            f"{np.median(mp) / np.median(ours):6.1f}x"
        )
    if pydmps is not None:
        d = pydmps_dmp(p, 0.001)
        pyd = step_times_us(
            d.reset_state,
            lambda g: setattr(d, "goal", g.copy()),
            lambda: d.step(tau=1.0 / T_DEMO),
            goals,
            1,
        )
        print(
            f"pydmps (3-D pos)    median {np.median(pyd):7.2f} us   "
            f"p99 {np.percentile(pyd, 99):7.2f} us   ratio (median) "
            f"{np.median(pyd) / np.median(ours):6.1f}x"
        )


def bench_rollout(quick):
    print("\n== batch rollout of a 5 s pose DMP at 1 ms ==")
    t, p, q = demo(5001)
    dmp = dc.CartesianDMP(30).fit(t, p, q)
    dmp.rollout(0.001)
    ours = median_wall_time(lambda: dmp.rollout(0.001), 5 if quick else 21)
    print(f"dmp_core             {fmt_ms(ours)}")
    if mp_dmp is not None:
        d = mp_cartesian_dmp(t, np.hstack([p, q]))
        mp = median_wall_time(lambda: d.open_loop(), 3)
        print(f"movement_primitives  {fmt_ms(mp)}   ratio {ratio(mp, ours)}")
    if pydmps is not None:
        d = pydmps_dmp(p, 0.001)
        pyd = median_wall_time(lambda: d.rollout(timesteps=5001, tau=1.0 / T_DEMO), 3)
        print(f"pydmps (3-D pos)     {fmt_ms(pyd)}   ratio {ratio(pyd, ours)}")


def bench_accuracy():
    print("\n== reproduction of the 5 s minimum-jerk pose demo (1 ms) ==")
    t, p, q = demo(5001)
    for n_basis in (10, 20, 30):
        for reg in ("ridge", "lwr"):
            dmp = dc.CartesianDMP(n_basis, regression=reg).fit(t, p, q)
            _, P, _, _, Q, _ = dmp.rollout(0.001)
            e_p, e_r = rmse_pose(P, Q, p, q)
            print(f"dmp_core {reg:5s} n_basis={n_basis:2d}: RMSE {e_p:8.4f} mm {e_r:8.4f} deg")
    if mp_dmp is not None:
        d = mp_cartesian_dmp(t, np.hstack([p, q]))
        _, Y = d.open_loop()
        n = min(len(Y), len(p))
        e_p, e_r = rmse_pose(Y[:n, :3], Y[:n, 3:], p[:n], q[:n])
        print(f"movement_primitives n_weights=30: RMSE {e_p:8.4f} mm {e_r:8.4f} deg")


def _our_goal_run(dmp, shift, dt=0.001, t_end=T_DEMO + 1.0):
    dmp.set_goal(dmp.goal_position_, dmp.goal_quaternion_)
    dmp.reset()
    P, A = [], []
    k_mid = int(round(0.5 * T_DEMO / dt))
    for k in range(int(round(t_end / dt))):
        if shift is not None and k == k_mid:
            dmp.set_goal(dmp.goal_position_ + shift)
        x, v, a, qq, w = dmp.step(dt)
        P.append(x.copy())
        A.append(np.linalg.norm(a))
    return np.array(P), np.array(A)


def bench_goal_change_and_drift():
    print("\n== goal moved by 8.7 cm at mid-movement; drift after the end ==")
    t, p, q = demo(5001)
    k_after = int(round((T_DEMO + 0.5) / 0.001)) - 1
    new_goal = p[-1] + GOAL_SHIFT
    base = dc.CartesianDMP(30).fit(t, p, q)
    _, A_ref = _our_goal_run(base, None)
    peak_ref = A_ref.max()
    print(f"unperturbed peak acceleration {peak_ref:.4f} m/s^2")
    for gain in (0.0, 10.0, 20.0, 25.0, 30.0, 40.0):
        base.goal_filter_gain = gain
        P, A = _our_goal_run(base, GOAL_SHIFT)
        err = np.linalg.norm(P[k_after] - new_goal)
        print(
            f"dmp_core goal_filter_gain={gain:4.1f}: |p - g_new| 0.5 s after the"
            f" end {1e3 * err:7.3f} mm, peak acc {A.max() / peak_ref:5.2f}x"
        )
    base.goal_filter_gain = 0.0
    base.set_goal(p[-1], q[-1])
    base.reset()
    _, P, _, _, _, _ = base.rollout(0.001, t_end=T_DEMO + 1.0)
    k_end = int(round(T_DEMO / 0.001))
    drift = np.linalg.norm(P[k_end:] - P[k_end], axis=1).max()
    print(
        f"dmp_core drift in the 1 s after the end: {1e3 * drift:.4f} mm "
        f"(distance to goal at the end {1e3 * np.linalg.norm(P[k_end] - p[-1]):.4f} mm)"
    )
    if mp_dmp is not None:
        d = mp_cartesian_dmp(t, np.hstack([p, q]))
        d.configure(start_y=np.hstack([p[0], q[0]]))
        _, Y = d.open_loop(run_t=T_DEMO + 1.0)
        drift = np.linalg.norm(Y[k_end:, :3] - Y[k_end, :3], axis=1).max()
        print(f"movement_primitives drift in the 1 s after the end: {1e3 * drift:.4f} mm")


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument(
        "--quick", action="store_true", help="fewer repeats, skip the 60k-sample peer fit"
    )
    ap.add_argument("--learning-only", action="store_true", help="only the learning table")
    args = ap.parse_args()
    print(
        f"numba: {dc.HAVE_NUMBA}; movement_primitives: {mp_dmp is not None}; "
        f"pydmps: {pydmps is not None}; load average (1, 5, 15 min): "
        + ", ".join(f"{x:.2f}" for x in os.getloadavg())
        + f" on {os.cpu_count()} CPUs"
    )
    bench_learning(args.quick)
    if args.learning_only:
        return
    bench_step(args.quick)
    bench_rollout(args.quick)
    bench_accuracy()
    bench_goal_change_and_drift()


if __name__ == "__main__":
    main()
