"""Vectorised rotation and pose helpers. Quaternions are unit, scalar first: **wxyz**.

Poses are pairs ``(position (..., 3) [m], quaternion (..., 4) wxyz)``. ``a2b`` names the transform
that maps coordinates in frame ``a`` to frame ``b`` (e.g. ``ee2world``). Message types store xyzw;
the conversion happens in :mod:`dmp_lfd.io.conversions` only. The Hamilton product, conjugate and
sign continuity are dmp_core's, re-exported here beside the pose helpers built on them.
"""

from __future__ import annotations

import numpy as np

from dmp_core import quaternion_conjugate, quaternion_continuous, quaternion_multiply

__all__ = [
    "quaternion_multiply",
    "quaternion_conjugate",
    "quaternion_from_matrix",
    "rotate_vector",
    "make_quaternions_continuous",
    "pose_compose",
    "pose_inverse",
    "body_angular_velocity",
]

#: Flip signs along a trajectory (n, 4) so that consecutive quaternions have a positive dot (a DMP
#: on the quaternion needs the continuous branch); the first one is kept as given.
make_quaternions_continuous = quaternion_continuous


def rotate_vector(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (..., 3) by unit quaternions ``q`` (..., 4) wxyz."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    u = q[..., 1:]
    w = q[..., :1]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quaternion_from_matrix(r: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) wxyz with w >= 0 from rotation matrices (..., 3, 3).

    Shepperd's method: the largest of the four squared components is computed from the trace or
    a diagonal element, the others from off-diagonal sums, which keeps full precision everywhere.
    """
    r = np.asarray(r, dtype=float)
    shape = r.shape[:-2]
    m = r.reshape(-1, 3, 3)
    m00, m11, m22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    # 4 * squares of |w|, |x|, |y|, |z|
    sq = np.stack(
        (1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22), -1
    )
    k = np.argmax(sq, axis=-1)
    q = np.empty((m.shape[0], 4))
    s = np.sqrt(np.maximum(sq[np.arange(m.shape[0]), k], 1e-300))  # twice the largest |component|
    d21, d02, d10 = m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]
    s01, s02, s12 = m[:, 0, 1] + m[:, 1, 0], m[:, 0, 2] + m[:, 2, 0], m[:, 1, 2] + m[:, 2, 1]
    for case, cols in (
        (0, (s, d21 / s, d02 / s, d10 / s)),
        (1, (d21 / s, s, s01 / s, s02 / s)),
        (2, (d02 / s, s01 / s, s, s12 / s)),
        (3, (d10 / s, s02 / s, s12 / s, s)),
    ):
        sel = k == case
        if np.any(sel):
            q[sel] = np.stack([c[sel] for c in cols], -1) * 0.5
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q[q[:, 0] < 0] *= -1.0
    return q.reshape(shape + (4,))


def pose_compose(
    p1: np.ndarray, q1: np.ndarray, p2: np.ndarray, q2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``T1 * T2`` for poses given as position (..., 3) and quaternion (..., 4) wxyz."""
    return np.asarray(p1) + rotate_vector(q1, p2), quaternion_multiply(q1, q2)


def pose_inverse(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of a pose: ``(-R^T p, q*)``."""
    qc = quaternion_conjugate(q)
    return -rotate_vector(qc, p), qc


def body_angular_velocity(t: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Angular velocity in the moving (body) frame along a quaternion trajectory.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Strictly increasing times [s], n >= 2.
    q : ndarray, shape (n, 4)
        Unit quaternions wxyz (body to world).

    Returns
    -------
    omega : ndarray, shape (n, 3)
        Body-frame angular velocity [rad/s]: the rotation vector of ``q_i^* q_{i+1}`` over
        ``t_{i+1} - t_i`` between samples, averaged onto the samples like ``numpy.gradient``
        (one-sided at both ends).
    """
    q = np.asarray(q, dtype=float)
    a0, a1, a2, a3 = q[:-1, 0], q[:-1, 1], q[:-1, 2], q[:-1, 3]
    b0, b1, b2, b3 = q[1:, 0], q[1:, 1], q[1:, 2], q[1:, 3]
    # rel = conj(q_i) * q_{i+1}, the rotation from sample i to i + 1 in the body frame
    w = a0 * b0 + a1 * b1 + a2 * b2 + a3 * b3
    vec = np.stack(
        (
            a0 * b1 - a1 * b0 - a2 * b3 + a3 * b2,
            a0 * b2 + a1 * b3 - a2 * b0 - a3 * b1,
            a0 * b3 - a1 * b2 + a2 * b1 - a3 * b0,
        ),
        axis=1,
    )
    flip = w < 0.0  # the shorter way: also removes sign flips between samples
    w = np.where(flip, -w, w)
    vec[flip] *= -1.0
    s = np.sqrt(np.einsum("ij,ij->i", vec, vec))
    angle = 2.0 * np.arctan2(s, w)
    scale = np.where(s > 1e-12, angle / np.maximum(s, 1e-300), 2.0)
    mid = vec * (scale / np.diff(t))[:, None]
    omega = np.empty((q.shape[0], 3))
    omega[0] = mid[0]
    omega[-1] = mid[-1]
    omega[1:-1] = 0.5 * (mid[:-1] + mid[1:])
    return omega
