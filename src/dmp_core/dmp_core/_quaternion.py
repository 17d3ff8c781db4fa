"""Unit quaternions, **wxyz (scalar first)** everywhere in this module.

Log and exp maps follow Ude et al. 2014: for ``q = (cos(theta/2),
sin(theta/2) n)`` the rotation vector is ``theta * n = 2 log(q)``. ``q`` and
``-q`` are the same rotation; every log map picks the representative with
``w >= 0`` so that rotation vectors have a norm of at most ``pi``.
"""

import numpy as np

from ._validation import check_array, check_quaternion_array


def quaternion_multiply(q1, q2):
    """Hamilton product ``q1 * q2``; inputs wxyz, shape (..., 4)."""
    q1 = np.asarray(q1, dtype=float)
    q2 = np.asarray(q2, dtype=float)
    w1, x1, y1, z1 = np.moveaxis(q1, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(q2, -1, 0)
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=-1,
    )


def quaternion_conjugate(q):
    """Conjugate (= inverse of a unit quaternion); wxyz, shape (..., 4)."""
    q = np.array(q, dtype=float)
    q[..., 1:] *= -1.0
    return q


def rotvec_from_quaternion(q):
    """Rotation vector ``2 log(q)`` of wxyz unit quaternions.

    Parameters
    ----------
    q : array, shape (..., 4)
        Unit quaternions, wxyz. ``q`` and ``-q`` give the same result.

    Returns
    -------
    r : array, shape (..., 3)
        Rotation vectors (axis * angle) [rad], ``||r|| <= pi``.
    """
    q = np.asarray(q, dtype=float)
    sign = np.where(q[..., :1] < 0.0, -1.0, 1.0)
    w = q[..., :1] * sign
    v = q[..., 1:] * sign
    vn = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(vn, w)
    small = vn < 1e-12
    scale = np.where(small, 2.0 / np.where(w == 0.0, 1.0, w), angle / np.where(small, 1.0, vn))
    return v * scale


def quaternion_from_rotvec(r):
    """Unit quaternion ``exp(r / 2)``, wxyz, from rotation vectors (..., 3)."""
    r = np.asarray(r, dtype=float)
    theta = np.linalg.norm(r, axis=-1, keepdims=True)
    small = theta < 1e-8
    half = 0.5 * theta
    s = np.where(small, 0.5 - theta**2 / 48.0, np.sin(half) / np.where(small, 1.0, theta))
    return np.concatenate([np.cos(half), r * s], axis=-1)


def quaternion_log(q):
    """Quaternion logarithm (Ude et al. 2014): ``log(q) = rotvec(q) / 2``."""
    return 0.5 * rotvec_from_quaternion(q)


def quaternion_exp(v):
    """Quaternion exponential (Ude et al. 2014): ``exp(v)``, wxyz."""
    return quaternion_from_rotvec(2.0 * np.asarray(v, dtype=float))


def quaternion_error(q_target, q):
    """Rotation vector ``2 log(q_target * conj(q))`` (world frame) [rad].

    Both arguments are wxyz, shape (..., 4); sign flips of either are ignored.
    """
    return rotvec_from_quaternion(quaternion_multiply(q_target, quaternion_conjugate(q)))


def quaternion_continuous(q):
    """Flip signs so that consecutive wxyz quaternions lie in one hemisphere.

    Parameters
    ----------
    q : array, shape (n, 4)
        wxyz quaternions.

    Returns
    -------
    q : array, shape (n, 4)
        Copy where ``dot(q[i], q[i-1]) >= 0`` for all ``i``.
    """
    q = np.array(q, dtype=float)
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    flips = np.concatenate([[1.0], np.cumprod(np.where(dots < 0.0, -1.0, 1.0))])
    return q * flips[:, None]


def quaternion_xyzw_from_wxyz(q):
    """Reorder wxyz (dmp_core, MuJoCo) to xyzw (geometry_msgs, Eigen coeffs)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def quaternion_wxyz_from_xyzw(q):
    """Reorder xyzw (geometry_msgs, Eigen coeffs) to wxyz (dmp_core, MuJoCo)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def angular_velocities_from_quaternions(t, q):
    """World-frame angular velocities of a wxyz quaternion trajectory.

    Second-order finite differences on the rotation group for non-uniform
    time stamps: at an inner sample ``k`` the two one-sided rates
    ``2 log(q[k+1] conj(q[k])) / h_k`` and ``2 log(q[k] conj(q[k-1])) / h_{k-1}``
    are blended as ``numpy.gradient`` blends one-sided differences; the ends
    use second-order one-sided extrapolation.

    Parameters
    ----------
    t : array, shape (n,)
        Strictly increasing time stamps [s], n >= 3.
    q : array, shape (n, 4)
        Unit quaternions, wxyz (signs may flip between samples).

    Returns
    -------
    omega : array, shape (n, 3)
        Angular velocities [rad/s].
    """
    t = check_array(t, "t", (None,))
    q = check_quaternion_array(q, "quaternions", (t.shape[0], 4))
    h = np.diff(t)
    rates = quaternion_error(q[1:], q[:-1]) / h[:, None]  # (n-1, 3) at midpoints
    omega = np.empty((t.shape[0], 3))
    h0 = h[:-1, None]
    h1 = h[1:, None]
    omega[1:-1] = (h1 * rates[:-1] + h0 * rates[1:]) / (h0 + h1)
    # one-sided ends: linear extrapolation of the midpoint rates
    omega[0] = rates[0] - (rates[1] - rates[0]) * h[0] / (h[0] + h[1])
    omega[-1] = rates[-1] + (rates[-1] - rates[-2]) * h[-1] / (h[-1] + h[-2])
    return omega
