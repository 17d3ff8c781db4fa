"""Single-pass numba kernels used when learning from long demonstrations.

They compute the same quantities as the numpy reference functions
(:func:`numpy.gradient` with ``edge_order=2``,
:func:`dmp_core.check_quaternion_array` with
:func:`dmp_core.quaternion_continuous`,
:func:`dmp_core.angular_velocities_from_quaternions`,
:func:`dmp_core.forcing_target_modified` / ``_original``,
:func:`dmp_core.ridge_weights` / :func:`dmp_core.lwr_weights`) without
temporaries; quaternions are wxyz.
"""

import math

import numpy as np

from ._jit import jit
from ._kernels import quat_mul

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
def unit_quaternions(q, out):
    """Normalise wxyz quaternions (n, 4) into ``out`` without sign jumps.

    Each row is divided by its norm (as :func:`check_quaternion_array` does)
    and flipped when it lies in the other hemisphere than its predecessor,
    in one pass. Returns False if a norm is below 1e-12 (``out`` is then
    incomplete).
    """
    for k in range(q.shape[0]):
        nrm = math.sqrt(
            q[k, 0] * q[k, 0] + q[k, 1] * q[k, 1] + q[k, 2] * q[k, 2] + q[k, 3] * q[k, 3]
        )
        if not nrm >= 1e-12:
            return False
        for j in range(4):
            out[k, j] = q[k, j] / nrm
        if (
            k > 0
            and (
                out[k, 0] * out[k - 1, 0]
                + out[k, 1] * out[k - 1, 1]
                + out[k, 2] * out[k - 1, 2]
                + out[k, 3] * out[k - 1, 3]
            )
            < 0.0
        ):
            for j in range(4):
                out[k, j] = -out[k, j]
    return True


@jit
def forcing_targets(goal_error, yd, ydd, s, amplitude, tau, k, d, modified, out):
    """Target forcing term (n, m) of every sample into ``out``.

    modified (thesis eq. 2.6):
    ``f = (tau^2 ydd + D tau yd) / K - (g - y) + (g - x0) s``;
    original (eq. 2.4): ``f = (tau^2 ydd + D tau yd - K (g - y)) / (g - x0)``,
    zero where ``|g - x0| < 1e-10``. The arithmetic is that of
    :func:`forcing_target_modified` / :func:`forcing_target_original`, in the
    same order, so the values are identical; one pass instead of five array
    temporaries. ``out`` may be ``goal_error`` (each entry is read before it
    is written).
    """
    tt = tau * tau
    dt = d * tau
    n, m = out.shape
    if modified:
        for i in range(n):
            for j in range(m):
                out[i, j] = (
                    (tt * ydd[i, j] + dt * yd[i, j]) / k - goal_error[i, j] + amplitude[j] * s[i]
                )
        return
    for i in range(n):
        for j in range(m):
            if abs(amplitude[j]) >= 1e-10:
                out[i, j] = (tt * ydd[i, j] + dt * yd[i, j] - k * goal_error[i, j]) / amplitude[j]
            else:
                out[i, j] = 0.0


@jit
def quat_log_error(aw, ax, ay, az, bw, bx, by, bz):
    """Rotation vector ``2 log(a * conj(b))`` of wxyz quaternions a, b.

    Equal to :func:`dmp_core._kernels.quat_error` to rounding: with
    ``w >= 0`` the angle ``2 atan2(|v|, w)`` is taken from ``atan`` of the
    smaller ratio (half the cost of ``atan2``), and from its Taylor series
    for the small rotations between neighbouring samples.
    """
    w, x, y, z = quat_mul(aw, ax, ay, az, bw, -bx, -by, -bz)
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    vn = math.sqrt(x * x + y * y + z * z)
    if vn < 1e-12:
        sc = 2.0 / w if w > 0.0 else 0.0
    elif vn < 1e-3 * w:
        # atan(r) / r = 1 - r^2/3 + r^4/5 - ...; the next term < 2e-19
        r2 = (vn / w) ** 2
        sc = 2.0 * (1.0 - r2 * (1.0 / 3.0 - r2 * 0.2)) / w
    elif vn < w:
        sc = 2.0 * math.atan(vn / w) / vn
    else:
        sc = 2.0 * (0.5 * math.pi - math.atan(w / vn)) / vn
    return x * sc, y * sc, z * sc


@jit
def goal_errors(q, g, out, col):
    """out[k, col:col+3] = 2 log(g * conj(q[k]))."""
    for k in range(q.shape[0]):
        rx, ry, rz = quat_log_error(g[0], g[1], g[2], g[3], q[k, 0], q[k, 1], q[k, 2], q[k, 3])
        out[k, col] = rx
        out[k, col + 1] = ry
        out[k, col + 2] = rz


@jit
def angular_velocity(t, q, out, col):
    """World-frame angular velocity (second order, non-uniform stamps)."""
    n = t.shape[0]
    # midpoint rates into out rows 0..n-2 first would alias; use a 2-row carry
    r0x, r0y, r0z = quat_log_error(
        q[1, 0], q[1, 1], q[1, 2], q[1, 3], q[0, 0], q[0, 1], q[0, 2], q[0, 3]
    )
    h = t[1] - t[0]
    inv = 1.0 / h
    r0x *= inv
    r0y *= inv
    r0z *= inv
    first = (r0x, r0y, r0z)
    hp = h
    for k in range(1, n - 1):
        r1x, r1y, r1z = quat_log_error(
            q[k + 1, 0], q[k + 1, 1], q[k + 1, 2], q[k + 1, 3], q[k, 0], q[k, 1], q[k, 2], q[k, 3]
        )
        h1 = t[k + 1] - t[k]
        inv = 1.0 / h1  # one division instead of three
        r1x *= inv
        r1y *= inv
        r1z *= inv
        wsum = hp + h1
        inv = 1.0 / wsum
        out[k, col] = (h1 * r0x + hp * r1x) * inv
        out[k, col + 1] = (h1 * r0y + hp * r1y) * inv
        out[k, col + 2] = (h1 * r0z + hp * r1z) * inv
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


# Samples are processed in blocks of BLOCK: their activations are stored
# basis-major, so every loop over a block's samples runs along contiguous
# memory and the sums over them have one accumulator per entry instead of a
# read-modify-write of the Gram matrix for every sample.
BLOCK = 64


@jit(fastmath=True)
def regression_sums(s, f, sw, centers, widths, normalized, gram, rhs, den):
    """Accumulate the normal equations for the forcing-term weights.

    The sums are *added* to ``gram`` (upper triangle), ``rhs`` and ``den``,
    so several sample sets can be accumulated. ``sw`` (n,) are per-sample
    weights (e.g. the time each sample covers).
    normalized=True: ``gram = Phi^T W Phi``, ``rhs = Phi^T W f`` with
    ``Phi_ki = s_k psi_i(s_k) / sum_j psi_j(s_k)`` (ridge regression).
    normalized=False: per-kernel LWR sums ``rhs_i = sum_k s_k psi_i w_k f_k``,
    ``den_i = sum_k s_k^2 psi_i w_k`` (thesis appendix A).

    Parameters
    ----------
    s : array, shape (n,)
        Phase of each sample (any order; sorted phases make blocks cheap).
    f : array, shape (n, m)
        Target forcing term of each sample.
    sw : array, shape (n,)
        Sample weights.
    centers, widths : array, shape (n_basis,)
    normalized : bool
        Ridge (True) or LWR (False) sums.
    gram : array, shape (n_basis, n_basis)
    rhs : array, shape (n_basis, m)
    den : array, shape (n_basis,)
    """
    n = s.shape[0]
    nb = centers.shape[0]
    m = f.shape[1]
    phi = np.empty((nb, BLOCK))
    pw = np.empty((nb, BLOCK))
    fb = np.empty((m, BLOCK))
    sb = np.empty(BLOCK)
    scratch = np.empty(BLOCK)
    for k0 in range(0, n, BLOCK):
        nk = min(BLOCK, n - k0)
        for kk in range(nk):
            sb[kk] = s[k0 + kk]
        lo, hi = _block_activations(sb, nk, centers, widths, normalized, phi, scratch)
        if hi < 0:
            continue
        for j in range(m):
            for kk in range(nk):
                fb[j, kk] = f[k0 + kk, j]
        for i in range(lo, hi + 1):
            for kk in range(nk):
                pw[i, kk] = phi[i, kk] * sw[k0 + kk]
        _accumulate_block(nk, lo, hi, phi, pw, fb, sb, normalized, gram, rhs, den)


@jit  # no fastmath: the bounds must round like the exponents they bound
def _candidate_rows(smin, smax, centers, widths, normalized):
    """Basis functions that can be active for a phase in [smin, smax].

    Each exponent ``a_j(s) = -h_j (s - c_j)^2`` is concave in ``s``, so
    ``max_j min(a_j(smin), a_j(smax))`` bounds every sample's largest
    exponent from below, and ``-h_i dist(c_i, [smin, smax])^2`` bounds
    ``a_i`` from above. Rows outside the returned range ``r0..r1`` are below
    the cutoff for every sample of the block, so skipping them changes
    nothing.
    """
    nb = centers.shape[0]
    low = 0.0  # LWR: the cutoff is absolute
    if normalized:
        low = -1e300
        for j in range(nb):
            d0 = smin - centers[j]
            d1 = smax - centers[j]
            low = max(low, min(-widths[j] * d0 * d0, -widths[j] * d1 * d1))
    lim = -CUTOFF if normalized else -700.0
    r0 = nb
    r1 = -1
    for i in range(nb):
        c = centers[i]
        d = smin - c if c < smin else (c - smax if c > smax else 0.0)
        if -widths[i] * d * d - low > lim:
            r0 = min(r0, i)
            r1 = i
    return r0, r1


@jit(fastmath=True)
def _block_activations(sb, nk, centers, widths, normalized, phi, scratch):
    """phi[:, kk] = activations of the block's sample kk; returns lo, hi.

    Ridge: ``s psi_i / sum_j psi_j``, activations below ``exp(-CUTOFF)`` of
    the largest one set to zero (far below rounding; this also keeps
    subnormal numbers out). LWR: ``s psi_i``, zero below ``exp(-700)``.
    Only rows ``lo..hi`` hold activations (``hi = -1`` if none is active);
    ``scratch`` (BLOCK,) is overwritten.
    """
    lo, hi = _block_exponents(sb, nk, centers, widths, normalized, phi, scratch)
    lim = -CUTOFF if normalized else -700.0
    tot = scratch
    tot[:nk] = 0.0
    for i in range(lo, hi + 1):
        for kk in range(nk):
            a = phi[i, kk]
            p = math.exp(a) if a > lim else 0.0
            phi[i, kk] = p
            tot[kk] += p
    for kk in range(nk):
        tot[kk] = sb[kk] / tot[kk] if normalized else sb[kk]
    for i in range(lo, hi + 1):
        for kk in range(nk):
            phi[i, kk] *= tot[kk]
    return lo, hi


@jit(fastmath=True)
def _block_exponents(sb, nk, centers, widths, normalized, phi, amax):
    """phi[i, kk] = exponent of psi_i at sample kk, minus the sample's largest.

    (LWR: minus nothing.) Returns the range ``lo..hi`` of rows in which some
    sample is above the cutoff; ``amax`` (BLOCK,) is scratch.
    """
    smin = sb[0]
    smax = sb[0]
    for kk in range(1, nk):
        smin = min(smin, sb[kk])
        smax = max(smax, sb[kk])
    r0, r1 = _candidate_rows(smin, smax, centers, widths, normalized)
    for i in range(r0, r1 + 1):
        c = centers[i]
        h = widths[i]
        for kk in range(nk):
            dv = sb[kk] - c
            phi[i, kk] = -h * dv * dv
    amax[:nk] = -1e300 if normalized else 0.0
    if normalized:
        for i in range(r0, r1 + 1):
            for kk in range(nk):
                amax[kk] = max(amax[kk], phi[i, kk])
    lim = -CUTOFF if normalized else -700.0
    lo = r1 + 1
    hi = -1
    for i in range(r0, r1 + 1):
        top = -1e300
        for kk in range(nk):
            a = phi[i, kk] - amax[kk]
            phi[i, kk] = a
            top = max(top, a)
        if top > lim:
            lo = min(lo, i)
            hi = i
    return lo, hi


@jit(fastmath=True)
def _accumulate_block(nk, lo, hi, phi, pw, fb, sb, normalized, gram, rhs, den):
    """Add one block's sums over its nk samples (see regression_sums).

    ``phi`` (n_basis, BLOCK) holds the activations, ``pw`` the same times
    the sample weights, ``fb`` (m, BLOCK) the targets, ``sb`` the phases;
    only rows ``lo..hi`` are used.
    """
    for i in range(lo, hi + 1):
        if normalized:
            for j in range(i, hi + 1):
                acc = 0.0
                for kk in range(nk):
                    acc += pw[i, kk] * phi[j, kk]
                gram[i, j] += acc
        else:
            acc = 0.0
            for kk in range(nk):
                acc += pw[i, kk] * sb[kk]
            den[i] += acc
        for j in range(fb.shape[0]):
            acc = 0.0
            for kk in range(nk):
                acc += pw[i, kk] * fb[j, kk]
            rhs[i, j] += acc
