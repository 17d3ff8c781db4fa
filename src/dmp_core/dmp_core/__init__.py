"""dmp_core: Dynamic Movement Primitives without ROS.

Notation (fixed for the whole package; Glatz 2012, chapter 2 and appendix A)
----------------------------------------------------------------------------
* ``t`` time [s]; ``tau`` temporal scaling = movement duration [s]; learning
  happens in normalised time ``t / tau`` so any ``tau`` replays the shape.
* ``s`` phase, ``tau sdot = -alpha_s s`` (eq. 2.2), ``s(0) = 1``,
  ``s(tau) = exp(-alpha_s)`` (0.001 by default). Phase stopping (Ijspeert et
  al. 2013) divides the rate by ``1 + alpha_e ||y_measured - y||^2``.
* ``x`` position [m], ``v = tau xdot`` scaled velocity, ``x0`` start,
  ``g`` goal; ``K`` spring, ``D`` damping (``2 sqrt(K)``: critically damped).
* Transformation systems, one per dimension, all on one phase:
  original (eq. 2.1) ``tau vdot = K (g - x) - D v + (g - x0) f(s)``;
  modified (eq. 2.5, Hoffmann/Pastor 2009)
  ``tau vdot = K (g - x) - D v - K (g - x0) s + K f(s)``.
* Forcing term (eq. 2.3) ``f(s) = s sum_i w_i psi_i(s) / sum_i psi_i(s)``,
  ``psi_i(s) = exp(-h_i (s - c_i)^2)``; weights by ridge regression
  (default, more accurate) or LWR (appendix A).
* Orientation: unit quaternions **wxyz (scalar first)**, rotation vector
  ``2 log(q)``, error ``2 log(g * conj(q))`` (Ude et al. 2014);
  ``q`` and ``-q`` are the same rotation. ``eta = tau omega``.
* Weights of a Cartesian DMP: 6 x n_basis, rows x, y, z, then the three
  rotation-vector components.

Usage
-----
>>> import numpy as np
>>> from dmp_core import CartesianDMP
>>> t = np.linspace(0.0, 2.0, 201)
>>> u = t / 2.0
>>> mj = 10 * u**3 - 15 * u**4 + 6 * u**5               # minimum jerk 0 -> 1
>>> p = np.outer(mj, [0.2, 0.1, -0.1]) + [0.4, 0.0, 0.3]
>>> ang = 0.5 * mj                                      # rotate about z
>>> q = np.stack([np.cos(ang / 2), 0 * ang, 0 * ang, np.sin(ang / 2)], 1)  # wxyz
>>> dmp = CartesianDMP(n_basis=30).fit(t, p, q)
>>> dmp.set_goal(position=[0.65, 0.1, 0.2])             # adapt the goal
>>> T, P, V, A, Q, W = dmp.rollout(dt=0.001)             # whole trajectory
>>> dmp.reset()                                          # or closed loop:
>>> while not dmp.done:
...     pos, vel, acc, quat, omega = dmp.step(0.001)     # views: copy to keep
>>> d = dmp.to_dict()                                    # JSON-able
>>> same = CartesianDMP.from_dict(d)

``DMP`` is the N-dimensional positional counterpart with the same methods.
``step`` also takes the measured pose (``current_position``,
``current_quaternion``) for phase stopping; ``set_goal``, ``set_start`` and
``tau`` may change at any step; ``goal_filter_gain > 0`` smooths goal jumps.
The kernels are compiled with numba when it is installed (otherwise they run
as plain Python, identical results, slower).
"""

from ._basis import basis_centers, basis_widths, forcing_term, normalized_basis
from ._canonical_system import canonical_system_alpha, phase, phase_step
from ._cartesian_dmp import CartesianDMP
from ._dmp import DMP
from ._jit import HAVE_NUMBA, jit
from ._lwr import lwr_weights, ridge_weights
from ._quaternion import (
    angular_velocities_from_quaternions,
    quaternion_conjugate,
    quaternion_continuous,
    quaternion_error,
    quaternion_exp,
    quaternion_from_rotvec,
    quaternion_log,
    quaternion_multiply,
    quaternion_wxyz_from_xyzw,
    quaternion_xyzw_from_wxyz,
    rotvec_from_quaternion,
)
from ._transformation import (
    critical_damping,
    derivatives_from_positions,
    forcing_target_modified,
    forcing_target_original,
)

__version__ = "0.1.0"

__all__ = [
    "DMP",
    "CartesianDMP",
    "canonical_system_alpha",
    "phase",
    "phase_step",
    "basis_centers",
    "basis_widths",
    "normalized_basis",
    "forcing_term",
    "lwr_weights",
    "ridge_weights",
    "critical_damping",
    "derivatives_from_positions",
    "forcing_target_modified",
    "forcing_target_original",
    "quaternion_multiply",
    "quaternion_conjugate",
    "quaternion_log",
    "quaternion_exp",
    "rotvec_from_quaternion",
    "quaternion_from_rotvec",
    "quaternion_error",
    "quaternion_continuous",
    "quaternion_xyzw_from_wxyz",
    "quaternion_wxyz_from_xyzw",
    "angular_velocities_from_quaternions",
    "HAVE_NUMBA",
    "jit",
]
