"""Cartesian DMP: 3 position systems + 1 unit-quaternion system on one phase.

The orientation system follows Ude et al. 2014 (and Pastor et al. 2011), in
the formulation chosen for the positions:

* modified: ``tau etadot = K 2log(g * conj(q)) - D eta - K 2log(g * conj(q0)) s
  + K f(s)``
* original: ``tau etadot = K 2log(g * conj(q)) - D eta
  + diag(2log(g * conj(q0))) f(s)``
* ``tau qdot = 1/2 eta * q`` with ``eta = tau omega`` (world frame).

Quaternions are **wxyz (scalar first)** in every argument and result.
"""

import numpy as np

from . import _fit_kernels as fk
from . import _kernels as kn
from ._base import DMPBase, sample_arrays
from ._serialization import check_kind, dict_array, fitted_dict
from ._validation import (
    check_array,
    check_measurement,
    check_quaternion_array,
    check_scalar,
    check_times,
)

#: The keys that mark a dict of :meth:`CartesianDMP.to_dict`.
_KIND = {"type": "CartesianDMP", "quaternion_order": "wxyz"}


def _fill_derivatives(
    t, p, q, yd, ydd, velocities, angular_velocities, accelerations, angular_accelerations
):
    """Fill the demonstration's velocities and accelerations in place.

    Given values are checked and copied; missing ones are estimated by
    differences (on the rotation group for the angular velocity).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Checked time stamps [s].
    p : ndarray, shape (n, 3)
        Checked positions [m].
    q : ndarray, shape (n, 4)
        Normalised, sign-continuous quaternions, wxyz.
    yd, ydd : ndarray, shape (n, 6)
        Output: linear then angular velocities and accelerations.
    velocities, angular_velocities, accelerations, angular_accelerations : array or None
        As in :meth:`CartesianDMP.fit`.

    Raises
    ------
    ValueError
        On a given array of wrong shape or with NaN/inf.
    """
    n = t.shape[0]
    if velocities is None:
        fk.gradient(t, p, yd, 0)
    else:
        yd[:, :3] = check_array(velocities, "velocities", (n, 3))
    if angular_velocities is None:
        fk.angular_velocity(t, q, yd, 3)
    else:
        yd[:, 3:] = check_array(angular_velocities, "angular_velocities", (n, 3))
    if accelerations is not None:
        ydd[:, :3] = check_array(accelerations, "accelerations", (n, 3))
    if angular_accelerations is not None:
        ydd[:, 3:] = check_array(angular_accelerations, "angular_accelerations", (n, 3))
    if accelerations is None and angular_accelerations is None:
        fk.gradient(t, yd, ydd, 0)  # all six columns in one pass
    elif accelerations is None:
        fk.gradient(t, yd[:, :3], ydd, 0)
    elif angular_accelerations is None:
        fk.gradient(t, yd[:, 3:], ydd, 3)


class CartesianDMP(DMPBase):
    """Pose DMP: position [m] and orientation (unit quaternion, wxyz).

    Parameters
    ----------
    n_basis : int, optional (default: 30)
        Basis functions per dimension (6 dimensions: x, y, z and the three
        rotation-vector components).
    formulation, k, d, alpha_s, width_heuristic, basis_overlap, regression, \
regularization, goal_filter_gain :
        As in :class:`DMP`; the goal filter acts on position and orientation
        (the filtered orientation moves along the geodesic).
    phase_stop_gain : float, optional (default: 0)
        ``alpha_e``; the tracking error is
        ``||p_measured - p||^2 + ||2log(q_measured * conj(q))||^2``
        [m^2 + rad^2].

    Attributes
    ----------
    weights_ : array, shape (6, n_basis)
        Rows x, y, z, then the three rotation-vector components.
    centers_, widths_ : array, shape (n_basis,)
    start_position_, goal_position_ : array, shape (3,)
        Learned start and goal position [m].
    start_quaternion_, goal_quaternion_ : array, shape (4,)
        Learned start and goal orientation, wxyz.
    start_velocity_, start_angular_velocity_ : array, shape (3,)
        Velocity [m/s] and angular velocity [rad/s] (world frame) at the
        first demonstration sample.
    duration_ : float
        Duration of the demonstration [s]; default ``tau``.
    """

    _s_index = kn.CS_S  # phase slot of the flat state

    # ------------------------------------------------------------------
    def fit(
        self,
        t,
        positions,
        quaternions,
        velocities=None,
        angular_velocities=None,
        accelerations=None,
        angular_accelerations=None,
    ):
        """Learn from one demonstration (thesis Sec. 2.2.1, Ude et al. 2014).

        Parameters
        ----------
        t : array, shape (n,)
            Strictly increasing time stamps [s] (non-uniform is fine), n >= 3.
        positions : array, shape (n, 3)
            Positions [m].
        quaternions : array, shape (n, 4)
            Orientations, **wxyz**; normalised here, and sign flips between
            samples (``q`` vs ``-q``) are removed.
        velocities : array, shape (n, 3), optional
            Known velocities [m/s]; otherwise second-order differences.
        angular_velocities : array, shape (n, 3), optional
            Known world-frame angular velocities [rad/s]; otherwise
            second-order differences on the rotation group.
        accelerations, angular_accelerations : array, shape (n, 3), optional
            Known (angular) accelerations; otherwise differences of the
            (angular) velocities.

        Returns
        -------
        self : CartesianDMP

        Raises
        ------
        ValueError
            On wrong shapes, NaN/inf, zero-norm quaternions, or non-increasing
            ``t``.
        """
        t = check_times(t)
        n = t.shape[0]
        p = check_array(positions, "positions", (n, 3))
        q, yd, ydd, g_err = sample_arrays(n, (4, 6, 6, 6))
        q_in = check_array(quaternions, "quaternions", (n, 4))
        if not fk.unit_quaternions(np.ascontiguousarray(q_in), q):
            raise ValueError("quaternions contains a quaternion with zero norm")
        _fill_derivatives(
            t, p, q, yd, ydd, velocities, angular_velocities, accelerations, angular_accelerations
        )
        tau = float(t[-1] - t[0])
        sigma = (t - t[0]) / tau
        np.subtract(p[-1], p, out=g_err[:, :3])
        fk.goal_errors(q, q[-1].copy(), g_err, 3)
        amp = g_err[0].copy()
        weights = self._learn_weights(sigma, g_err, yd, ydd, amp, tau)
        pd = yd[:, :3]
        w = yd[:, 3:]
        self._configure(
            p[0].copy(),
            q[0].copy(),
            p[-1].copy(),
            q[-1].copy(),
            tau,
            weights,
            pd[0].copy(),
            w[0].copy(),
        )
        return self

    def initialize(
        self,
        start_position,
        start_quaternion,
        goal_position,
        goal_quaternion,
        duration,
        weights=None,
    ):
        """Configure without a demonstration (``weights=None``: zeros).

        Quaternions are wxyz; ``weights`` has shape (6, n_basis).
        """
        weights = (
            np.zeros((6, self.n_basis))
            if weights is None
            else check_array(weights, "weights", (6, self.n_basis)).copy()
        )
        self._configure(
            check_array(start_position, "start_position", (3,)).copy(),
            check_quaternion_array(start_quaternion, "start_quaternion", (4,)),
            check_array(goal_position, "goal_position", (3,)).copy(),
            check_quaternion_array(goal_quaternion, "goal_quaternion", (4,)),
            check_scalar(duration, "duration", positive=True),
            weights,
            np.zeros(3),
            np.zeros(3),
        )
        return self

    def _configure(self, p0, q0, g, gq, tau, weights, v0, w0):
        self.start_position_ = p0
        self.start_quaternion_ = q0
        self.goal_position_ = g
        self.goal_quaternion_ = gq
        self.duration_ = float(tau)
        self.weights_ = weights
        self.start_velocity_ = v0
        self.start_angular_velocity_ = w0
        self._params, self._state, self._meas = kn.new_cartesian_buffers()
        self._head(self._params, tau)
        self._params[kn.CP_X0 : kn.CP_X0 + 3] = p0
        self._params[kn.CP_Q0 : kn.CP_Q0 + 4] = q0
        self._params[kn.CP_GT : kn.CP_GT + 3] = g
        self._params[kn.CP_QT : kn.CP_QT + 4] = gq
        self._basis = self._make_basis(weights)
        st = self._state
        views = []
        for a, b in ((kn.CS_P, 3), (kn.CS_V, 3), (kn.CS_A, 3), (kn.CS_Q, 4), (kn.CS_W, 3)):
            v = st[a : a + b].view()
            v.flags.writeable = False
            views.append(v)
        self._views = tuple(views)
        wd = st[kn.CS_WD : kn.CS_WD + 3].view()
        wd.flags.writeable = False
        self._wd_view = wd
        self.reset()

    # ------------------------------------------------------------------
    def reset(self, position=None, quaternion=None, velocity=None, angular_velocity=None):
        """Start a new movement from any state.

        The given pose also becomes the start (``x0``, ``q0``) of the
        transformation systems. Each argument left at ``None`` takes the
        learned value: ``start_position_``, ``start_quaternion_``, and the
        demonstration's own start velocities ``start_velocity_`` /
        ``start_angular_velocity_`` times ``duration_ / tau`` (zero for a demo
        from rest), so that a demo cut out of a longer motion is reproduced
        from its first sample at any ``tau``. Pass
        zeros explicitly to start at rest. Phase is set to 1, time to 0, and
        the filtered goal to the goal.

        Parameters
        ----------
        position : array, shape (3,), optional
            Start position [m].
        quaternion : array, shape (4,), optional
            Start orientation, wxyz.
        velocity : array, shape (3,), optional
            Start velocity [m/s].
        angular_velocity : array, shape (3,), optional
            Start angular velocity, world frame [rad/s].
        """
        self._check_fitted()
        p = self.start_position_ if position is None else check_array(position, "position", (3,))
        q = (
            self.start_quaternion_
            if quaternion is None
            else check_quaternion_array(quaternion, "quaternion", (4,))
        )
        sc = self.duration_ / self.tau
        self._default_v = (velocity is None, angular_velocity is None)
        v = (
            self.start_velocity_ * sc
            if velocity is None
            else check_array(velocity, "velocity", (3,))
        )
        w = (
            self.start_angular_velocity_ * sc
            if angular_velocity is None
            else check_array(angular_velocity, "angular_velocity", (3,))
        )
        self._params[kn.CP_X0 : kn.CP_X0 + 3] = p
        self._params[kn.CP_Q0 : kn.CP_Q0 + 4] = q
        self._reset_state = (
            np.array(p, dtype=float),
            np.array(v, dtype=float),
            np.array(q, dtype=float),
            np.array(w, dtype=float),
        )
        kn.cartesian_init_state(self._state, self._params, self._basis, *self._reset_state)

    def set_goal(self, position=None, quaternion=None):
        """Change the goal pose at any step (``None`` keeps that part).

        Before the first step after :meth:`reset` the goal is set directly;
        later it passes through the goal filter when ``goal_filter_gain > 0``.

        Parameters
        ----------
        position : array, shape (3,), optional
            Goal position [m].
        quaternion : array, shape (4,), optional
            Goal orientation, wxyz (``q`` and ``-q`` are equivalent).
        """
        self._check_fitted()
        pr = self._params
        if position is not None:
            if (
                type(position) is np.ndarray
                and position.shape == (3,)
                and np.isfinite(position).all()
            ):
                pr[kn.CP_GT : kn.CP_GT + 3] = position
            else:
                pr[kn.CP_GT : kn.CP_GT + 3] = check_array(position, "position", (3,))
        if quaternion is not None:
            pr[kn.CP_QT : kn.CP_QT + 4] = check_quaternion_array(quaternion, "quaternion", (4,))
        st = self._state
        if st[kn.CS_T] == 0.0:
            kn.cartesian_init_state(
                st,
                pr,
                self._basis,
                st[kn.CS_P : kn.CS_P + 3].copy(),
                st[kn.CS_V : kn.CS_V + 3].copy(),
                st[kn.CS_Q : kn.CS_Q + 4].copy(),
                st[kn.CS_W : kn.CS_W + 3].copy(),
            )

    def set_start(self, position=None, quaternion=None):
        """Change the start pose ``x0``/``q0`` (wxyz) without a reset."""
        self._check_fitted()
        if position is not None:
            self._params[kn.CP_X0 : kn.CP_X0 + 3] = check_array(position, "position", (3,))
        if quaternion is not None:
            self._params[kn.CP_Q0 : kn.CP_Q0 + 4] = check_quaternion_array(
                quaternion, "quaternion", (4,)
            )

    @property
    def goal_position(self):
        """Current goal position target [m], shape (3,) (copy)."""
        self._check_fitted()
        return self._params[kn.CP_GT : kn.CP_GT + 3].copy()

    @property
    def goal_quaternion(self):
        """Current goal orientation target, wxyz, shape (4,) (copy)."""
        self._check_fitted()
        return self._params[kn.CP_QT : kn.CP_QT + 4].copy()

    @property
    def angular_acceleration(self):
        """Desired angular acceleration after the last step [rad/s^2] (view)."""
        self._check_fitted()
        return self._wd_view

    # ------------------------------------------------------------------
    def step(self, dt: float, current_position=None, current_quaternion=None):
        """Integrate one control period (closed loop).

        Parameters
        ----------
        dt : float
            Time step [s], > 0 (may vary between calls).
        current_position : array, shape (3,), optional
            Measured position [m].
        current_quaternion : array, shape (4,), optional
            Measured orientation, wxyz.
            Either measurement drives phase stopping when
            ``phase_stop_gain > 0`` (a missing one counts as on track).

        Returns
        -------
        position : array, shape (3,)
            Desired position [m].
        velocity : array, shape (3,)
            Desired velocity [m/s].
        acceleration : array, shape (3,)
            Desired acceleration [m/s^2].
        quaternion : array, shape (4,)
            Desired orientation, wxyz, unit norm.
        angular_velocity : array, shape (3,)
            Desired angular velocity, world frame [rad/s].
            All five are read-only views of the internal state, overwritten
            by the next step (no allocation per step): copy to keep them.

        Raises
        ------
        ValueError
            If ``dt`` is not a positive finite number, or a measurement has a
            wrong shape or holds NaN/inf.
        """
        dt = float(dt)
        if not 0.0 < dt < float("inf"):
            raise ValueError(f"dt must be a finite number > 0, got {dt}")
        m = self._meas
        if current_position is None and current_quaternion is None:
            m[0] = 0.0
        else:
            st = self._state
            m[1:4] = (
                st[kn.CS_P : kn.CS_P + 3]
                if current_position is None
                else check_measurement(current_position, "current_position", 3)
            )
            m[4:8] = (
                st[kn.CS_Q : kn.CS_Q + 4]
                if current_quaternion is None
                else check_measurement(current_quaternion, "current_quaternion", 4)
            )
            m[0] = 1.0
        if kn.cartesian_step(dt, self._state, self._params, self._basis, m):
            raise ValueError(
                "current_position or current_quaternion contains NaN or infinite values"
            )
        return self._views

    def rollout(self, dt: float, t_end: float = None):
        """Open-loop trajectory from the last :meth:`reset` configuration.

        Uses the current goal and ``tau``; does not change the stepping state.
        Identical to calling :meth:`step` repeatedly after :meth:`reset`.

        Parameters
        ----------
        dt, t_end : float
            As in :meth:`DMP.rollout`: time step [s] and duration of the
            rollout [s] (default: ``tau``).

        Returns
        -------
        t : array, shape (n_steps + 1,)
            Time [s].
        positions, velocities, accelerations : array, shape (n_steps + 1, 3)
            [m], [m/s], [m/s^2].
        quaternions : array, shape (n_steps + 1, 4)
            wxyz, unit norm.
        angular_velocities : array, shape (n_steps + 1, 3)
            World frame [rad/s].
        """
        dt, n_steps = self._rollout_steps(dt, t_end)
        params = self._params.copy()
        p, v, q, w = self._reset_state
        sc = self.duration_ / self.tau
        if self._default_v[0]:
            v = self.start_velocity_ * sc
        if self._default_v[1]:
            w = self.start_angular_velocity_ * sc
        params[kn.CP_X0 : kn.CP_X0 + 3] = p
        params[kn.CP_Q0 : kn.CP_Q0 + 4] = q
        state = np.zeros(kn.CS_SIZE)
        kn.cartesian_init_state(state, params, self._basis, p, v, q, w)
        n1 = n_steps + 1
        pos = np.empty((n1, 3))
        vel = np.empty((n1, 3))
        acc = np.empty((n1, 3))
        quat = np.empty((n1, 4))
        omega = np.empty((n1, 3))
        omegad = np.empty((n1, 3))
        kn.cartesian_rollout(
            dt,
            n_steps,
            state,
            params,
            self._basis,
            np.zeros(kn.CM_SIZE),
            pos,
            vel,
            acc,
            quat,
            omega,
            omegad,
        )
        self.rollout_angular_accelerations_ = omegad
        return np.arange(n1) * dt, pos, vel, acc, quat, omega

    # ------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain JSON-able dict (floats, ints, strings, lists).

        Keys follow the ROS message fields: formulation, k, d, alpha_s,
        centers, widths, weights (6 x n_basis: x, y, z, then the rotation
        vector), start/goal pose (quaternions wxyz), start velocity and
        angular velocity, duration, goal_filter_gain, phase_stop_gain.
        """
        self._check_fitted()
        return fitted_dict(
            self,
            _KIND,
            weights=self.weights_,
            start_position=self.start_position_,
            start_quaternion=self.start_quaternion_,
            goal_position=self.goal_position_,
            goal_quaternion=self.goal_quaternion_,
            start_velocity=self.start_velocity_,
            start_angular_velocity=self.start_angular_velocity_,
            duration=self.duration_,
        )

    @classmethod
    def from_dict(cls, d: dict) -> "CartesianDMP":
        """Inverse of :meth:`to_dict`; the rollout is reproduced bit for bit."""
        check_kind(d, _KIND)
        obj = cls._from_config(d)
        obj._configure(
            dict_array(d, "start_position", (3,)),
            dict_array(d, "start_quaternion", (4,)),
            dict_array(d, "goal_position", (3,)),
            dict_array(d, "goal_quaternion", (4,)),
            check_scalar(d["duration"], "d['duration']", positive=True),
            dict_array(d, "weights", (6, obj.n_basis)),
            dict_array(d, "start_velocity", (3,)),
            dict_array(d, "start_angular_velocity", (3,)),
        )
        return obj
