"""Flat-array integration kernels shared by :class:`DMP` and :class:`CartesianDMP`.

Everything here works on preallocated float64 arrays and scalars so that numba
compiles it to allocation-free machine code (see :mod:`dmp_core._jit`).
Quaternions are **wxyz** (scalar first).

One step of length ``dt`` with ``h = dt / tau``:

1. phase: ``s <- s * exp(-alpha_s h / (1 + alpha_e err^2))`` (thesis eq. 2.2,
   phase stopping of Ijspeert et al. 2013, tracking error held over the step);
2. goal filter: ``tau gdot = alpha_g (g_target - g)`` solved exactly
   (Ijspeert et al. 2013); for orientations the filtered goal moves along the
   geodesic (slerp) towards the target;
3. transformation system (thesis eq. 2.1 or 2.5): the exact solution of the
   linear spring ``x' = v, v' = -K x - D v + u(sigma)`` over the step with the
   input ``u`` (goal + forcing term) interpolated linearly between both ends;
4. orientation (Ude et al. 2014): the same linear step in the tangent space at
   the current orientation, one corrector pass evaluates the spring at the
   predicted end orientation with the exact log map, then
   ``q <- exp(x / 2) * q`` and renormalisation.
"""

import math

import numpy as np

from ._jit import jit

# --------------------------------------------------------------------------
# layouts
# parameters shared by both kernels
P_K, P_D, P_ALPHA, P_ALPHA_G, P_ALPHA_E, P_TAU, P_FORM = 0, 1, 2, 3, 4, 5, 6
P_HEAD = 7
# Cartesian parameters: start position, start quaternion, goal targets
CP_X0, CP_Q0, CP_GT, CP_QT = 7, 10, 14, 17
CP_SIZE = 21
# Cartesian state
CS_P, CS_V, CS_A = 0, 3, 6  # position, velocity [m/s], acc [m/s^2]
CS_Q, CS_W, CS_WD = 9, 13, 16  # quaternion wxyz, omega, omega dot
CS_S, CS_T = 19, 20  # phase, time
CS_GP, CS_GQ = 21, 24  # filtered goal position / quaternion
CS_F = 28  # forcing term at the current phase (6)
CS_TC = 34  # memoised transition coefficients (6)
CS_SIZE = 40
# Cartesian measurement buffer: flag, position (3), quaternion (4)
CM_SIZE = 8


# --------------------------------------------------------------------------
# scalar helpers
@jit
def transition_coefficients(k, d, h):
    """Exact first-order-hold discretisation of ``x'' + D x' + K x = u``.

    Returns ``(c0, c1, p0, p1, q1)`` such that for a step of normalised length
    ``h`` with input ``u0`` at the start and ``u1`` at the end
    ``x1 = c0 x0 + c1 v0 + p0 u0 + p1 (u1 - u0)`` and
    ``v1 = -K c1 x0 + (c0 - D c1) v0 + c1 u0 + q1 (u1 - u0)``;
    ``exp(A h) = c0 I + c1 A`` for ``A = [[0, 1], [-K, -D]]``.
    """
    alpha = -0.5 * d
    disc = 0.25 * d * d - k
    e = math.exp(alpha * h)
    if disc > 0.0:
        b = math.sqrt(disc)
        sh = math.sinh(b * h) / b
        ch = math.cosh(b * h)
    elif disc < 0.0:
        b = math.sqrt(-disc)
        sh = math.sin(b * h) / b
        ch = math.cos(b * h)
    else:
        sh = h
        ch = 1.0
    c1 = e * sh
    c0 = e * (ch - alpha * sh)
    p0 = (1.0 - c0) / k
    p1 = (h - c1 - d * p0) / (k * h)
    q1 = p0 / h
    return c0, c1, p0, p1, q1


@jit
def cached_transition(k, d, h, state, o):
    """transition_coefficients() memoised in state[o:o+6] = (h, c0..q1)."""
    if state[o] != h:
        c0, c1, p0, p1, q1 = transition_coefficients(k, d, h)
        state[o] = h
        state[o + 1] = c0
        state[o + 2] = c1
        state[o + 3] = p0
        state[o + 4] = p1
        state[o + 5] = q1
    return state[o + 1], state[o + 2], state[o + 3], state[o + 4], state[o + 5]


@jit
def quat_mul(aw, ax, ay, az, bw, bx, by, bz):
    """Hamilton product of two wxyz quaternions given as scalars."""
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


@jit
def quat_rotvec(w, x, y, z):
    """Rotation vector ``2 log(q)`` of a wxyz quaternion (sign-invariant)."""
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    vn = math.sqrt(x * x + y * y + z * z)
    if vn < 1e-12:
        sc = 2.0 / w if w > 0.0 else 0.0
    else:
        sc = 2.0 * math.atan2(vn, w) / vn
    return x * sc, y * sc, z * sc


@jit
def quat_from_rotvec(rx, ry, rz):
    """wxyz quaternion ``exp(r / 2)`` of a rotation vector."""
    th = math.sqrt(rx * rx + ry * ry + rz * rz)
    if th < 1e-8:
        sc = 0.5 - th * th / 48.0
    else:
        sc = math.sin(0.5 * th) / th
    return math.cos(0.5 * th), rx * sc, ry * sc, rz * sc


@jit
def quat_error(aw, ax, ay, az, bw, bx, by, bz):
    """Rotation vector ``2 log(a * conj(b))`` of wxyz quaternions a, b."""
    w, x, y, z = quat_mul(aw, ax, ay, az, bw, -bx, -by, -bz)
    return quat_rotvec(w, x, y, z)


@jit
def forcing(s, basis, n_dims, out, offset):
    """``out[offset + j] = s * sum_i w_ji psi_i(s) / sum_i psi_i(s)`` (eq. 2.3).

    ``basis`` has shape (2 + n_dims, n_basis): centres, widths, weights.
    """
    n = basis.shape[1]
    amax = -1e300
    for i in range(n):
        dv = s - basis[0, i]
        a = -basis[1, i] * dv * dv
        if a > amax:
            amax = a
    for j in range(n_dims):
        out[offset + j] = 0.0
    tot = 0.0
    for i in range(n):
        dv = s - basis[0, i]
        a = -basis[1, i] * dv * dv - amax
        if a > -50.0:  # smaller activations are far below rounding
            psi = math.exp(a)
            tot += psi
            for j in range(n_dims):
                out[offset + j] += basis[2 + j, i] * psi
    sc = s / tot
    for j in range(n_dims):
        out[offset + j] *= sc


@jit
def system_input(k, modified, g, e0, s, f):
    """Input ``u`` of one transformation system (thesis eq. 2.5 or 2.1).

    modified: ``K (g - e0 s + f)``; original: ``K g + e0 f``. For a
    position ``g`` is the (filtered) goal and ``e0 = g - x0``; for an
    orientation ``g`` is the goal error ``2log(g * conj(q))`` and
    ``e0 = 2log(g * conj(q0))``.
    """
    if modified:
        return k * (g - e0 * s + f)
    return k * g + e0 * f


@jit
def spring_step(k, d, tau, c0, c1, p0, p1, q1, x, xd, u0, u1):
    """One exact step of the linear spring (step 3 of the module docstring).

    ``c0 .. q1`` come from :func:`cached_transition`; the step starts at
    position ``x`` with velocity ``xd`` (per second) while the input goes
    from ``u0`` to ``u1``. Returns the new position, velocity and
    acceleration (per second and per second squared).
    """
    du = u1 - u0
    v = tau * xd
    xn = c0 * x + c1 * v + p0 * u0 + p1 * du
    vn = -k * c1 * x + (c0 - d * c1) * v + c1 * u0 + q1 * du
    return xn, vn / tau, (u1 - k * xn - d * vn) / (tau * tau)


# --------------------------------------------------------------------------
# N-dimensional positional DMP
# params: head (7), x0 (n), g_target (n)
# state:  x (n), xd (n), xdd (n), g filtered (n), f (n), s, t, memo (6)
@jit
def dmp_step(dt, state, params, basis, meas):
    """Advance an N-D positional DMP by ``dt`` seconds in place.

    ``meas`` is ``[flag, y_measured (n)]``; flag > 0 enables phase stopping
    for this step. Returns 0, or 1 if the measurement holds NaN/inf.
    """
    n = basis.shape[0] - 2
    k = params[P_K]
    d = params[P_D]
    tau = params[P_TAU]
    h = dt / tau
    modified = params[P_FORM] > 0.5
    ox0 = P_HEAD
    ogt = P_HEAD + n
    sx, sv, sa, sg, sf = 0, n, 2 * n, 3 * n, 4 * n
    ss = 5 * n
    s = state[ss]
    err2 = 0.0
    if meas[0] > 0.0:
        for i in range(n):
            e = meas[1 + i] - state[sx + i]
            err2 += e * e
        if not math.isfinite(err2):
            return 1
    s1 = s * math.exp(-params[P_ALPHA] * h / (1.0 + params[P_ALPHA_E] * err2))
    ag = params[P_ALPHA_G]
    dec = math.exp(-ag * h) if ag > 0.0 else 0.0
    c0, c1, p0, p1, q1 = cached_transition(k, d, h, state, ss + 2)
    # forcing at the end of the step, stored after use of the old values
    for i in range(n):
        f0 = state[sf + i]
        g0 = state[sg + i]
        gt = params[ogt + i]
        g1 = gt + (g0 - gt) * dec
        x0 = params[ox0 + i]
        state[sg + i] = g1
        # temporary: u0
        state[sa + i] = system_input(k, modified, g0, g0 - x0, s, f0)
    forcing(s1, basis, n, state, sf)
    for i in range(n):
        f1 = state[sf + i]
        g1 = state[sg + i]
        x0 = params[ox0 + i]
        u1 = system_input(k, modified, g1, g1 - x0, s1, f1)
        state[sx + i], state[sv + i], state[sa + i] = spring_step(
            k, d, tau, c0, c1, p0, p1, q1, state[sx + i], state[sv + i], state[sa + i], u1
        )
    state[ss] = s1
    state[ss + 1] += dt
    return 0


@jit
def dmp_rollout(dt, n_steps, state, params, basis, meas, pos, vel, acc):
    """Step ``n_steps`` times, storing the initial and every next state."""
    n = basis.shape[0] - 2
    for i in range(n):
        pos[0, i] = state[i]
        vel[0, i] = state[n + i]
        acc[0, i] = state[2 * n + i]
    for k in range(1, n_steps + 1):
        dmp_step(dt, state, params, basis, meas)
        for i in range(n):
            pos[k, i] = state[i]
            vel[k, i] = state[n + i]
            acc[k, i] = state[2 * n + i]


@jit
def dmp_init_state(state, params, basis, x, xd):
    """Reset the N-D state: position, velocity, phase 1, goal = target."""
    n = basis.shape[0] - 2
    k = params[P_K]
    d = params[P_D]
    tau = params[P_TAU]
    modified = params[P_FORM] > 0.5
    forcing(1.0, basis, n, state, 4 * n)
    for i in range(n):
        g = params[P_HEAD + n + i]
        x0 = params[P_HEAD + i]
        state[i] = x[i]
        state[n + i] = xd[i]
        state[3 * n + i] = g
        u = system_input(k, modified, g, g - x0, 1.0, state[4 * n + i])
        state[2 * n + i] = (u - k * x[i] - d * tau * xd[i]) / (tau * tau)
    state[5 * n] = 1.0
    state[5 * n + 1] = 0.0


# --------------------------------------------------------------------------
# Cartesian DMP: 3 positions + 1 unit quaternion on one phase
@jit
def cartesian_step(dt, state, params, basis, meas):
    """Advance a Cartesian DMP by ``dt`` seconds in place.

    ``meas`` is ``[flag, p (3), q wxyz (4)]``; flag > 0 enables phase
    stopping for this step. Returns 0, or 1 if the measurement is not finite.
    """
    k = params[P_K]
    d = params[P_D]
    tau = params[P_TAU]
    h = dt / tau
    modified = params[P_FORM] > 0.5
    s = state[CS_S]
    qw = state[CS_Q]
    qx = state[CS_Q + 1]
    qy = state[CS_Q + 2]
    qz = state[CS_Q + 3]
    # 1. phase
    err2 = 0.0
    if meas[0] > 0.0:
        for i in range(3):
            e = meas[1 + i] - state[CS_P + i]
            err2 += e * e
        rx, ry, rz = quat_error(meas[4], meas[5], meas[6], meas[7], qw, qx, qy, qz)
        err2 += rx * rx + ry * ry + rz * rz
        if not math.isfinite(err2):
            return 1
    s1 = s * math.exp(-params[P_ALPHA] * h / (1.0 + params[P_ALPHA_E] * err2))
    # 2. goal filter
    ag = params[P_ALPHA_G]
    dec = math.exp(-ag * h) if ag > 0.0 else 0.0
    gw = state[CS_GQ]
    gx = state[CS_GQ + 1]
    gy = state[CS_GQ + 2]
    gz = state[CS_GQ + 3]
    if ag > 0.0:
        rx, ry, rz = quat_error(
            params[CP_QT], params[CP_QT + 1], params[CP_QT + 2], params[CP_QT + 3], gw, gx, gy, gz
        )
        a = 1.0 - dec
        dw, dx, dy, dz = quat_from_rotvec(a * rx, a * ry, a * rz)
        g1w, g1x, g1y, g1z = quat_mul(dw, dx, dy, dz, gw, gx, gy, gz)
        nrm = math.sqrt(g1w * g1w + g1x * g1x + g1y * g1y + g1z * g1z)
        g1w /= nrm
        g1x /= nrm
        g1y /= nrm
        g1z /= nrm
    else:
        g1w = params[CP_QT]
        g1x = params[CP_QT + 1]
        g1y = params[CP_QT + 2]
        g1z = params[CP_QT + 3]
    c0, c1, p0, p1, q1 = cached_transition(k, d, h, state, CS_TC)
    # forcing at both ends of the step
    f0_0 = state[CS_F]
    f0_1 = state[CS_F + 1]
    f0_2 = state[CS_F + 2]
    f0_3 = state[CS_F + 3]
    f0_4 = state[CS_F + 4]
    f0_5 = state[CS_F + 5]
    forcing(s1, basis, 6, state, CS_F)
    # 3. position
    for i in range(3):
        if i == 0:
            f0 = f0_0
        elif i == 1:
            f0 = f0_1
        else:
            f0 = f0_2
        f1 = state[CS_F + i]
        g0 = state[CS_GP + i]
        gt = params[CP_GT + i]
        g1 = gt + (g0 - gt) * dec
        x0 = params[CP_X0 + i]
        u0 = system_input(k, modified, g0, g0 - x0, s, f0)
        u1 = system_input(k, modified, g1, g1 - x0, s1, f1)
        state[CS_P + i], state[CS_V + i], state[CS_A + i] = spring_step(
            k, d, tau, c0, c1, p0, p1, q1, state[CS_P + i], state[CS_V + i], u0, u1
        )
        state[CS_GP + i] = g1
    # 4. orientation in the tangent space at q
    q0w = params[CP_Q0]
    q0x = params[CP_Q0 + 1]
    q0y = params[CP_Q0 + 2]
    q0z = params[CP_Q0 + 3]
    ex, ey, ez = quat_error(gw, gx, gy, gz, qw, qx, qy, qz)
    a0x, a0y, a0z = quat_error(gw, gx, gy, gz, q0w, q0x, q0y, q0z)
    if ag > 0.0:
        a1x, a1y, a1z = quat_error(g1w, g1x, g1y, g1z, q0w, q0x, q0y, q0z)
        mx, my, mz = quat_error(g1w, g1x, g1y, g1z, gw, gx, gy, gz)
    else:
        a1x, a1y, a1z = a0x, a0y, a0z
        mx, my, mz = 0.0, 0.0, 0.0
    u0x = system_input(k, modified, ex, a0x, s, f0_3)
    u0y = system_input(k, modified, ey, a0y, s, f0_4)
    u0z = system_input(k, modified, ez, a0z, s, f0_5)
    f1x = state[CS_F + 3]
    f1y = state[CS_F + 4]
    f1z = state[CS_F + 5]
    etax = tau * state[CS_W]
    etay = tau * state[CS_W + 1]
    etaz = tau * state[CS_W + 2]
    # predictor: goal error at the end of the step = start error + goal motion
    gex = ex + mx
    gey = ey + my
    gez = ez + mz
    xx = 0.0
    xy = 0.0
    xz = 0.0
    for it in range(2):
        u1x = system_input(k, modified, gex, a1x, s1, f1x)
        u1y = system_input(k, modified, gey, a1y, s1, f1y)
        u1z = system_input(k, modified, gez, a1z, s1, f1z)
        xx = c1 * etax + p0 * u0x + p1 * (u1x - u0x)
        xy = c1 * etay + p0 * u0y + p1 * (u1y - u0y)
        xz = c1 * etaz + p0 * u0z + p1 * (u1z - u0z)
        if it == 0:
            # corrector: exact goal error at the predicted end orientation,
            # expressed in the tangent space at the start orientation
            dw, dx, dy, dz = quat_from_rotvec(xx, xy, xz)
            pw, px, py, pz = quat_mul(dw, dx, dy, dz, qw, qx, qy, qz)
            rx, ry, rz = quat_error(g1w, g1x, g1y, g1z, pw, px, py, pz)
            gex = rx + xx
            gey = ry + xy
            gez = rz + xz
    cd = c0 - d * c1
    nex = cd * etax + c1 * u0x + q1 * (u1x - u0x)
    ney = cd * etay + c1 * u0y + q1 * (u1y - u0y)
    nez = cd * etaz + c1 * u0z + q1 * (u1z - u0z)
    dw, dx, dy, dz = quat_from_rotvec(xx, xy, xz)
    pw, px, py, pz = quat_mul(dw, dx, dy, dz, qw, qx, qy, qz)
    nrm = math.sqrt(pw * pw + px * px + py * py + pz * pz)
    state[CS_Q] = pw / nrm
    state[CS_Q + 1] = px / nrm
    state[CS_Q + 2] = py / nrm
    state[CS_Q + 3] = pz / nrm
    state[CS_W] = nex / tau
    state[CS_W + 1] = ney / tau
    state[CS_W + 2] = nez / tau
    t2 = tau * tau
    state[CS_WD] = (u1x - k * xx - d * nex) / t2
    state[CS_WD + 1] = (u1y - k * xy - d * ney) / t2
    state[CS_WD + 2] = (u1z - k * xz - d * nez) / t2
    state[CS_GQ] = g1w
    state[CS_GQ + 1] = g1x
    state[CS_GQ + 2] = g1y
    state[CS_GQ + 3] = g1z
    state[CS_S] = s1
    state[CS_T] += dt
    return 0


@jit
def cartesian_init_state(state, params, basis, p, v, q, w):
    """Reset the Cartesian state to pose (p, q wxyz) and velocity (v, w)."""
    k = params[P_K]
    d = params[P_D]
    tau = params[P_TAU]
    modified = params[P_FORM] > 0.5
    forcing(1.0, basis, 6, state, CS_F)
    t2 = tau * tau
    for i in range(3):
        g = params[CP_GT + i]
        x0 = params[CP_X0 + i]
        u = system_input(k, modified, g, g - x0, 1.0, state[CS_F + i])
        state[CS_P + i] = p[i]
        state[CS_V + i] = v[i]
        state[CS_A + i] = (u - k * p[i] - d * tau * v[i]) / t2
        state[CS_GP + i] = g
        state[CS_W + i] = w[i]
    for i in range(4):
        state[CS_Q + i] = q[i]
        state[CS_GQ + i] = params[CP_QT + i]
    gw = params[CP_QT]
    gx = params[CP_QT + 1]
    gy = params[CP_QT + 2]
    gz = params[CP_QT + 3]
    ex, ey, ez = quat_error(gw, gx, gy, gz, q[0], q[1], q[2], q[3])
    ax, ay, az = quat_error(
        gw, gx, gy, gz, params[CP_Q0], params[CP_Q0 + 1], params[CP_Q0 + 2], params[CP_Q0 + 3]
    )
    ux = system_input(k, modified, ex, ax, 1.0, state[CS_F + 3])
    uy = system_input(k, modified, ey, ay, 1.0, state[CS_F + 4])
    uz = system_input(k, modified, ez, az, 1.0, state[CS_F + 5])
    state[CS_WD] = (ux - d * tau * w[0]) / t2
    state[CS_WD + 1] = (uy - d * tau * w[1]) / t2
    state[CS_WD + 2] = (uz - d * tau * w[2]) / t2
    state[CS_S] = 1.0
    state[CS_T] = 0.0


@jit
def cartesian_rollout(dt, n_steps, state, params, basis, meas, pos, vel, acc, quat, omega, omegad):
    """Step ``n_steps`` times, storing the initial and every next state."""
    for k in range(n_steps + 1):
        if k > 0:
            cartesian_step(dt, state, params, basis, meas)
        for i in range(3):
            pos[k, i] = state[CS_P + i]
            vel[k, i] = state[CS_V + i]
            acc[k, i] = state[CS_A + i]
            omega[k, i] = state[CS_W + i]
            omegad[k, i] = state[CS_WD + i]
        for i in range(4):
            quat[k, i] = state[CS_Q + i]


def new_cartesian_buffers():
    """Zeroed (params, state, meas) arrays for one Cartesian DMP."""
    return (np.zeros(CP_SIZE), np.zeros(CS_SIZE), np.zeros(CM_SIZE))
