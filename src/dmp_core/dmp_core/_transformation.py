"""Transformation systems (thesis eqs. 2.1, 2.4, 2.5, 2.6) and demo derivatives.

Notation (normalised time ``sigma = t / tau``, scaled velocity ``v = tau xdot``):

* original [Ijspeert et al. 2003], eq. 2.1:
  ``tau vdot = K (g - x) - D v + (g - x0) f(s)``
* modified [Hoffmann/Pastor et al. 2009], eq. 2.5:
  ``tau vdot = K (g - x) - D v - K (g - x0) s + K f(s)``
* ``tau xdot = v`` in both.

The numerical integration in :mod:`dmp_core._kernels` is the exact solution of
this linear system over one step with the input (goal and forcing term)
interpolated linearly between the ends of the step (first-order hold), so the
spring part is integrated without error for any ``dt``.
"""

import numpy as np

FORMULATIONS = ("original", "modified")


def critical_damping(k: float) -> float:
    """Damping ``D = 2 sqrt(K)`` of a critically damped spring."""
    return 2.0 * float(np.sqrt(k))


def forcing_target_modified(goal_error, yd, ydd, s, amplitude, tau, k, d):
    """Target forcing term of the modified formulation (thesis eq. 2.6).

    ``f_target = (tau^2 ydd + D tau yd) / K - (g - y) + (g - x0) s``

    Parameters
    ----------
    goal_error : array, shape (n, n_dims)
        ``g - y`` for positions [m]; for orientations the rotation vector
        ``2 log(g * conj(q))`` [rad] (Ude et al. 2014).
    yd, ydd : array, shape (n, n_dims)
        Demonstrated velocities and accelerations (angular for orientations).
    s : array, shape (n,)
        Phase at each sample.
    amplitude : array, shape (n_dims,)
        ``g - x0`` (for orientations ``2 log(g * conj(q0))``).
    tau : float
        Duration of the demonstration [s].
    k, d : float
        Spring and damping constants (normalised time).

    Returns
    -------
    f_target : array, shape (n, n_dims)
    """
    return (tau * tau * ydd + d * tau * yd) / k - goal_error + amplitude * s[:, None]


def forcing_target_original(goal_error, yd, ydd, s, amplitude, tau, k, d, eps=1e-10):
    """Target forcing term of the original formulation (thesis eq. 2.4).

    ``f_target = (tau^2 ydd + D tau yd - K (g - y)) / (g - x0)``; dimensions
    with ``|g - x0| < eps`` get a zero target, because the forcing term has no
    effect there (the drawback the modified formulation removes, thesis
    Sec. 2.3). ``s`` is unused; the signature matches
    :func:`forcing_target_modified`.
    """
    ok = np.abs(amplitude) >= eps
    num = tau * tau * ydd + d * tau * yd - k * goal_error
    out = np.zeros_like(num)
    out[:, ok] = num[:, ok] / amplitude[ok]
    return out


def derivatives_from_positions(t, y):
    """Velocities and accelerations of sampled positions.

    Second-order accurate central differences for non-uniform stamps
    (``numpy.gradient`` with coordinates, second-order one-sided ends),
    applied twice.

    Parameters
    ----------
    t : array, shape (n,)
        Strictly increasing time stamps [s], n >= 3.
    y : array, shape (n, n_dims)
        Positions.

    Returns
    -------
    yd, ydd : array, shape (n, n_dims)
    """
    yd = np.gradient(y, t, axis=0, edge_order=2)
    ydd = np.gradient(yd, t, axis=0, edge_order=2)
    return yd, ydd
