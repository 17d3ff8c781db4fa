"""Accuracy of the still-object estimate against a constant-velocity Kalman filter (run by hand).

Synthetic camera-grade tracks of a can: 30 Hz, 5 mm noise per axis (or ``--noise``), 100 ms
latency, 20 % dropouts; still for 2 s, pushed 10 cm over 1 s (minimum jerk), still for 3 s.
Prints, over ``--tracks`` tracks, the median error [mm] of each estimator while the can stands
still before the push, during the push, and from 1 s after the push on (when a grasp needs it).
The peer is the textbook constant-velocity Kalman filter (white-noise acceleration, spectral
density ``q`` [m^2/s^3]), with the true measurement noise; it needs a ``q`` large enough to follow
the push, which is what lets the noise through.
"""

import argparse

import numpy as np

from dmp_lfd.execution.object_estimate import StillObjectEstimate


def truth(t):
    u = np.clip((t - 2.0) / 1.0, 0.0, 1.0)
    return np.outer(10 * u**3 - 15 * u**4 + 6 * u**5, [0.0, 0.10, 0.0])


def kalman_cv(observations, stamps, sigma, q):
    """Constant-velocity Kalman filter, the same 2x2 covariance for the three axes."""
    x = v = None
    out = []
    for z, t in zip(observations, stamps):
        if z is None:
            out.append(out[-1] if out else np.full(3, np.nan))
            continue
        if x is None:
            x, v, P, last = z.copy(), np.zeros(3), np.diag([sigma**2, 0.25]), t
            out.append(x.copy())
            continue
        h, last = t - last, t
        F = np.array([[1.0, h], [0.0, 1.0]])
        P = F @ P @ F.T + q * np.array([[h**3 / 3, h**2 / 2], [h**2 / 2, h]])
        x = x + h * v
        k = P[:, 0] / (P[0, 0] + sigma**2)
        innovation = z - x
        x, v = x + k[0] * innovation, v + k[1] * innovation
        P = P - np.outer(k, P[0, :])
        out.append(x.copy())
    return np.array(out)


def still_estimate(observations, stamps):
    estimate = StillObjectEstimate(gate=0.02, window=1.0)
    out = []
    for z, t in zip(observations, stamps):
        if z is None:
            out.append(out[-1] if out else np.full(3, np.nan))
        else:
            out.append(estimate.update(z, t))
    return np.array(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--tracks", type=int, default=200)
    parser.add_argument("--noise", type=float, default=0.005)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    t = np.arange(0.0, 6.0, 1 / 30)
    phases = {
        "still before": (t > 1.0) & (t < 2.0),
        "during push": (t >= 2.0) & (t <= 3.2),
        "1 s after": t >= 4.0,
    }
    estimators = {"raw observation": None, "still-object estimate": still_estimate}
    estimators.update(
        {
            f"Kalman CV q={q:g}": (lambda o, s, q=q: kalman_cv(o, s, args.noise, q))
            for q in (0.01, 0.1, 1.0)
        }
    )
    errors = {name: {p: [] for p in phases} for name in estimators}
    for _ in range(args.tracks):
        observed = truth(t - 0.1) + rng.normal(0.0, args.noise, (t.size, 3))
        obs = [None if rng.random() < 0.2 else o for o in observed]
        for name, f in estimators.items():
            est = (
                np.array([o if o is not None else np.full(3, np.nan) for o in obs])
                if f is None
                else f(obs, t)
            )
            err = np.linalg.norm(est - truth(t), axis=1) * 1e3
            for p, mask in phases.items():
                errors[name][p].append(np.nanmedian(err[mask]))
    print(
        f"median position error [mm], {args.tracks} tracks, {args.noise * 1e3:g} mm noise, "
        "100 ms latency, 20 % dropouts"
    )
    print(f"{'':24s}" + "".join(f"{p:>15s}" for p in phases))
    for name in estimators:
        print(f"{name:24s}" + "".join(f"{np.median(errors[name][p]):15.2f}" for p in phases))


if __name__ == "__main__":
    main()
