"""Canonical system (thesis eq. 2.2) with optional phase stopping.

The phase ``s`` obeys ``tau * ds/dt = -alpha_s * s`` with ``s(0) = 1``
[Ijspeert et al. 2013]. With phase stopping the rate is divided by
``1 + alpha_e * ||y_measured - y_desired||^2`` so that the phase slows down
while the robot lags behind the DMP (Ijspeert et al. 2013, Sec. 3.3).
"""

import math

import numpy as np

from ._validation import check_scalar


def canonical_system_alpha(s_end: float = 1e-3) -> float:
    """Phase decay constant so that ``s(tau) = s_end``.

    Parameters
    ----------
    s_end : float, optional (default: 1e-3)
        Phase value at the end of the movement (thesis Sec. 2.2.1, footnote 2:
        ``s_min = 0.001``).

    Returns
    -------
    alpha_s : float
        ``-ln(s_end)``, for the phase in normalised time ``t / tau``.
    """
    s_end = check_scalar(s_end, "s_end", positive=True)
    if s_end >= 1.0:
        raise ValueError(f"s_end must be < 1, got {s_end}")
    return -math.log(s_end)


def phase(t, alpha_s: float, tau: float):
    """Closed-form phase ``s(t) = exp(-alpha_s * t / tau)`` (thesis eq. 2.2).

    Parameters
    ----------
    t : float or array, shape (n,)
        Time since the start of the movement [s].
    alpha_s : float
        Decay constant (normalised time).
    tau : float
        Temporal scaling factor = movement duration [s].

    Returns
    -------
    s : float or array, shape (n,)
        Phase values in (0, 1].
    """
    return np.exp(-alpha_s * np.asarray(t, dtype=float) / tau)


def phase_step(
    s: float, dt: float, tau: float, alpha_s: float, error_sq: float = 0.0, alpha_e: float = 0.0
) -> float:
    """Advance the phase by ``dt`` exactly, holding the tracking error.

    ``tau * ds/dt = -alpha_s * s / (1 + alpha_e * error_sq)``
    (thesis eq. 2.2 with the phase-stopping coupling of Ijspeert et al. 2013).

    Parameters
    ----------
    s : float
        Current phase.
    dt : float
        Time step [s].
    tau : float
        Temporal scaling factor [s].
    alpha_s : float
        Decay constant.
    error_sq : float, optional (default: 0)
        Squared distance between measured and desired state
        [m^2 + rad^2].
    alpha_e : float, optional (default: 0)
        Phase-stopping gain [1 / (m^2 + rad^2)]; 0 disables phase stopping.

    Returns
    -------
    s_next : float
        Phase after ``dt``.
    """
    return s * math.exp(-alpha_s * dt / (tau * (1.0 + alpha_e * error_sq)))
