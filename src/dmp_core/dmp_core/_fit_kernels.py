"""Single-pass numba kernels used when learning from long demonstrations.

They compute the same quantities as the numpy reference functions
(:func:`numpy.gradient` with ``edge_order=2``,
:func:`dmp_core.angular_velocities_from_quaternions`,
:func:`dmp_core.ridge_weights` / :func:`dmp_core.lwr_weights`) without
temporaries; quaternions are wxyz.
"""
import math

import numpy as np

from ._jit import jit
from ._kernels import quat_error

# activations below exp(-CUTOFF) of the largest one are treated as zero
CUTOFF = 50.0


@jit
def gradient(t, y, out, col):
    """out[:, col:col+m] = second-order derivative of y (n, m) w.r.t. t (n,)."""
    n = t.shape[0]
    m = y.shape[1]
    for k in range(1, n - 1):
        h0 = t[k] - t[k - 1]
        h1 = t[k + 1] - t[k]
        a = -h1 / (h0 * (h0 + h1))
        b = (h1 - h0) / (h0 * h1)
        c = h0 / (h1 * (h0 + h1))
        for j in range(m):
            out[k, col + j] = a * y[k - 1, j] + b * y[k, j] + c * y[k + 1, j]
    h0 = t[1] - t[0]
    h1 = t[2] - t[1]
    a = -(2.0 * h0 + h1) / (h0 * (h0 + h1))
    b = (h0 + h1) / (h0 * h1)
    c = -h0 / (h1 * (h0 + h1))
    for j in range(m):
        out[0, col + j] = a * y[0, j] + b * y[1, j] + c * y[2, j]
    h0 = t[n - 2] - t[n - 3]
    h1 = t[n - 1] - t[n - 2]
    a = h1 / (h0 * (h0 + h1))
    b = -(h0 + h1) / (h0 * h1)
    c = (2.0 * h1 + h0) / (h1 * (h0 + h1))
    for j in range(m):
        out[n - 1, col + j] = a * y[n - 3, j] + b * y[n - 2, j] + c * y[n - 1, j]


@jit
def make_continuous(q):
    """Flip quaternion signs in place so neighbours share a hemisphere."""
    for k in range(1, q.shape[0]):
        dot = (q[k, 0] * q[k - 1, 0] + q[k, 1] * q[k - 1, 1]
               + q[k, 2] * q[k - 1, 2] + q[k, 3] * q[k - 1, 3])
        if dot < 0.0:
            for j in range(4):
                q[k, j] = -q[k, j]


@jit
def goal_errors(q, g, out, col):
    """out[k, col:col+3] = 2 log(g * conj(q[k]))."""
    for k in range(q.shape[0]):
        rx, ry, rz = quat_error(g[0], g[1], g[2], g[3],
                                q[k, 0], q[k, 1], q[k, 2], q[k, 3])
        out[k, col] = rx
        out[k, col + 1] = ry
        out[k, col + 2] = rz


@jit
def angular_velocity(t, q, out, col):
    """World-frame angular velocity (second order, non-uniform stamps)."""
    n = t.shape[0]
    # midpoint rates into out rows 0..n-2 first would alias; use a 2-row carry
    r0x, r0y, r0z = quat_error(q[1, 0], q[1, 1], q[1, 2], q[1, 3],
                               q[0, 0], q[0, 1], q[0, 2], q[0, 3])
    h = t[1] - t[0]
    r0x /= h
    r0y /= h
    r0z /= h
    first = (r0x, r0y, r0z)
    hp = h
    for k in range(1, n - 1):
        r1x, r1y, r1z = quat_error(q[k + 1, 0], q[k + 1, 1], q[k + 1, 2],
                                   q[k + 1, 3], q[k, 0], q[k, 1], q[k, 2],
                                   q[k, 3])
        h1 = t[k + 1] - t[k]
        r1x /= h1
        r1y /= h1
        r1z /= h1
        wsum = hp + h1
        out[k, col] = (h1 * r0x + hp * r1x) / wsum
        out[k, col + 1] = (h1 * r0y + hp * r1y) / wsum
        out[k, col + 2] = (h1 * r0z + hp * r1z) / wsum
        if k == 1:
            # start: linear extrapolation of the first two midpoint rates
            f = (t[1] - t[0]) / wsum
            out[0, col] = first[0] - (r1x - first[0]) * f
            out[0, col + 1] = first[1] - (r1y - first[1]) * f
            out[0, col + 2] = first[2] - (r1z - first[2]) * f
        if k == n - 2:
            f = h1 / wsum
            out[n - 1, col] = r1x + (r1x - r0x) * f
            out[n - 1, col + 1] = r1y + (r1y - r0y) * f
            out[n - 1, col + 2] = r1z + (r1z - r0z) * f
        r0x, r0y, r0z = r1x, r1y, r1z
        hp = h1


@jit(fastmath=True)
def regression_sums(s, f, sw, centers, widths, normalized, gram, rhs, den):
    """Accumulate the normal equations for the forcing-term weights.

    The sums are *added* to ``gram`` (upper triangle), ``rhs`` and ``den``,
    so several sample sets can be accumulated. ``sw`` (n,) are per-sample
    weights (e.g. the time each sample covers).
    normalized=True: ``gram = Phi^T W Phi``, ``rhs = Phi^T f`` with
    ``Phi_ki = s_k psi_i(s_k) / sum_j psi_j(s_k)`` (ridge regression).
    normalized=False: per-kernel LWR sums ``rhs_i = sum_k s_k psi_i f_k``,
    ``den_i = sum_k s_k^2 psi_i`` (thesis appendix A).
    """
    n = s.shape[0]
    nb = centers.shape[0]
    m = f.shape[1]
    phi = np.zeros(nb)
    act = np.zeros(nb)
    lim = -CUTOFF if normalized else -700.0
    for k in range(n):
        sk = s[k]
        amax = -1e300
        for i in range(nb):
            dv = sk - centers[i]
            a = -widths[i] * dv * dv
            act[i] = a
            if a > amax:
                amax = a
        if not normalized:
            amax = 0.0
        lo = nb
        hi = -1
        tot = 0.0
        for i in range(nb):
            a = act[i] - amax
            if a > lim:
                p = math.exp(a)
                phi[i] = p
                tot += p
                if i < lo:
                    lo = i
                hi = i
        if hi < 0:
            continue
        wk = sw[k]
        if normalized:
            sc = sk / tot
            for i in range(lo, hi + 1):
                phi[i] = phi[i] * sc if phi[i] > 0.0 else 0.0
            for i in range(lo, hi + 1):
                pi = phi[i]
                pw = pi * wk
                for j in range(m):
                    rhs[i, j] += pw * f[k, j]
                for j in range(i, hi + 1):
                    gram[i, j] += pw * phi[j]
        else:
            for i in range(lo, hi + 1):
                pi = phi[i] * sk * wk
                den[i] += pi * sk
                for j in range(m):
                    rhs[i, j] += pi * f[k, j]
        for i in range(lo, hi + 1):
            phi[i] = 0.0
