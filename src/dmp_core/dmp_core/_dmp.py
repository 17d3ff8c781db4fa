"""N-dimensional positional DMP (thesis chapter 2)."""

import numpy as np

from . import _kernels as kn
from ._base import DMPBase
from ._serialization import check_kind, dict_array, fitted_dict
from ._transformation import derivatives_from_positions
from ._validation import check_array, check_measurement, check_scalar, check_times

#: The keys that mark a dict of :meth:`DMP.to_dict`.
_KIND = {"type": "DMP"}


class DMP(DMPBase):
    """Positional DMP with ``n_dims`` transformation systems on one phase.

    Parameters
    ----------
    n_basis : int, optional (default: 30)
        Number of Gaussian basis functions per dimension (thesis eq. 2.3).
    formulation : {"modified", "original"}, optional (default: "modified")
        Transformation system: eq. 2.5 (Hoffmann/Pastor et al. 2009) or
        eq. 2.1 (Ijspeert et al. 2003, forcing term scaled by ``g - x0``).
    k : float, optional (default: 156.25)
        Spring constant ``K`` (normalised time ``t / tau``).
    d : float, optional (default: ``2 sqrt(k)``, critically damped)
        Damping ``D``.
    alpha_s : float, optional (default: ``ln(1000)``)
        Canonical-system constant; ``s(tau) = exp(-alpha_s) = 0.001``
        (thesis Sec. 2.2.1).
    width_heuristic : {"overlap", "ijspeert"}, optional (default: "overlap")
        See :func:`dmp_core.basis_widths`.
    basis_overlap : float, optional (default: 0.5)
        Height at which neighbouring basis functions cross ("overlap").
    regression : {"ridge", "lwr"}, optional (default: "ridge")
        Regularised least squares, or locally weighted regression exactly as
        thesis appendix A (less accurate, see :mod:`dmp_core._lwr`).
    regularization : float, optional (default: 1e-10)
        Relative ridge factor of the "ridge" regression.
    goal_filter_gain : float, optional (default: 0)
        ``alpha_g`` of the goal filter ``tau gdot = alpha_g (g_target - g)``
        (normalised time); 0 disables it. 25 keeps the peak acceleration of an
        8.7 cm goal jump at mid-movement within 1.02x of the unperturbed peak
        and ends within 0.9 mm of the new goal 0.5 s after the end of a 5 s
        movement (``bench/bench_dmp_core.py``).
    phase_stop_gain : float, optional (default: 0)
        ``alpha_e`` of phase stopping [1/m^2]; 0 disables it.

    Attributes
    ----------
    n_dims_ : int
    weights_ : array, shape (n_dims, n_basis)
    centers_, widths_ : array, shape (n_basis,)
    start_, goal_ : array, shape (n_dims,)
        Learned start and goal [m].
    start_velocity_ : array, shape (n_dims,)
        Velocity at the first demonstration sample [m/s].
    duration_ : float
        Duration of the demonstration [s]; default ``tau``.
    """

    # ------------------------------------------------------------------
    def fit(self, t, positions, velocities=None, accelerations=None):
        """Learn from one demonstration (thesis Sec. 2.2.1).

        Parameters
        ----------
        t : array, shape (n,)
            Strictly increasing time stamps [s] (non-uniform is fine), n >= 3.
        positions : array, shape (n,) or (n, n_dims)
            Demonstrated positions [m].
        velocities : array, shape like positions, optional
            Known velocities [m/s]; otherwise second-order finite differences.
        accelerations : array, shape like positions, optional
            Known accelerations [m/s^2]; otherwise differences of velocities.

        Returns
        -------
        self : DMP

        Raises
        ------
        ValueError
            On wrong shapes, NaN/inf, or non-increasing ``t``.
        """
        t = check_times(t)
        n = t.shape[0]
        y = np.asarray(positions, dtype=float)
        one_d = y.ndim == 1
        y = check_array(y[:, None] if one_d else y, "positions", (n, None))
        nd = y.shape[1]
        if nd < 1:
            raise ValueError("positions must have at least one dimension")

        def as2d(a, name):
            a = np.asarray(a, dtype=float)
            return check_array(a[:, None] if one_d and a.ndim == 1 else a, name, (n, nd))

        yd = None if velocities is None else as2d(velocities, "velocities")
        yd2 = None if accelerations is None else as2d(accelerations, "accelerations")
        if yd is None:
            yd, ydd_fd = derivatives_from_positions(t, y)
            if yd2 is None:
                yd2 = ydd_fd
        elif yd2 is None:
            yd2 = np.gradient(yd, t, axis=0, edge_order=2)
        tau = float(t[-1] - t[0])
        sigma = (t - t[0]) / tau
        start = y[0].copy()
        goal = y[-1].copy()
        w = self._learn_weights(sigma, goal - y, yd, yd2, goal - start, tau)
        self._configure(start, goal, tau, w, yd[0].copy())
        return self

    def initialize(self, start, goal, duration, weights=None, start_velocity=None):
        """Configure without a demonstration (e.g. ``weights=0``: plain spring).

        Parameters
        ----------
        start, goal : array, shape (n_dims,)
            Start and goal position [m].
        duration : float
            ``tau`` [s].
        weights : array, shape (n_dims, n_basis), optional (default: zeros)
        start_velocity : array, shape (n_dims,), optional (default: zeros)

        Returns
        -------
        self : DMP
        """
        start = np.atleast_1d(check_array(start, "start", (None,)))
        nd = start.shape[0]
        goal = check_array(goal, "goal", (nd,))
        duration = check_scalar(duration, "duration", positive=True)
        weights = (
            np.zeros((nd, self.n_basis))
            if weights is None
            else check_array(weights, "weights", (nd, self.n_basis))
        )
        v0 = (
            np.zeros(nd)
            if start_velocity is None
            else check_array(start_velocity, "start_velocity", (nd,))
        )
        self._configure(start.copy(), goal.copy(), duration, weights.copy(), v0.copy())
        return self

    def _configure(self, start, goal, tau, weights, v0):
        nd = start.shape[0]
        self.n_dims_ = nd
        self.start_ = start
        self.goal_ = goal
        self.duration_ = float(tau)
        self.weights_ = weights
        self.start_velocity_ = v0
        self._s_index = 5 * nd
        self._params = np.zeros(kn.P_HEAD + 2 * nd)
        self._head(self._params, tau)
        self._params[kn.P_HEAD : kn.P_HEAD + nd] = start
        self._params[kn.P_HEAD + nd :] = goal
        self._basis = self._make_basis(weights)
        self._state = np.zeros(5 * nd + 8)
        self._meas = np.zeros(1 + nd)
        st = self._state
        self._views = tuple(v.view() for v in (st[0:nd], st[nd : 2 * nd], st[2 * nd : 3 * nd]))
        for v in self._views:
            v.flags.writeable = False
        self.reset()

    # ------------------------------------------------------------------
    def reset(self, position=None, velocity=None):
        """Start a new movement from ``position`` with ``velocity``.

        The position also becomes the start ``x0`` of the transformation
        system. Defaults: the learned start ``start_`` and the demonstration's
        own start velocity ``start_velocity_ * duration_ / tau`` (zero for a
        demo from rest), so a demo cut out of a longer motion is reproduced
        from its first sample at any ``tau``. Phase is set to 1, time to 0, the filtered goal to
        the goal.

        Parameters
        ----------
        position : array, shape (n_dims,), optional
            Start position [m].
        velocity : array, shape (n_dims,), optional
            Start velocity [m/s].
        """
        self._check_fitted()
        nd = self.n_dims_
        x = self.start_ if position is None else check_array(position, "position", (nd,))
        self._default_v = velocity is None
        v = (
            self._learned_velocity()
            if velocity is None
            else check_array(velocity, "velocity", (nd,))
        )
        self._params[kn.P_HEAD : kn.P_HEAD + nd] = x
        self._reset_x = np.array(x, dtype=float)
        self._reset_v = np.array(v, dtype=float)
        kn.dmp_init_state(self._state, self._params, self._basis, self._reset_x, self._reset_v)

    def _learned_velocity(self):
        # the demo's start velocity in normalised time, replayed at speed tau
        return self.start_velocity_ * (self.duration_ / self.tau)

    def set_goal(self, position):
        """Change the goal [m], shape (n_dims,); usable at any step.

        Before the first step after :meth:`reset` the goal is set directly;
        later it passes through the goal filter when ``goal_filter_gain > 0``.
        """
        self._check_fitted()
        nd = self.n_dims_
        g = check_array(position, "position", (nd,))
        self._params[kn.P_HEAD + nd :] = g
        if self._state[self._s_index + 1] == 0.0:
            kn.dmp_init_state(
                self._state,
                self._params,
                self._basis,
                self._state[:nd].copy(),
                self._state[nd : 2 * nd].copy(),
            )

    def set_start(self, position):
        """Change the start ``x0`` [m] of the transformation system (no reset)."""
        self._check_fitted()
        nd = self.n_dims_
        self._params[kn.P_HEAD : kn.P_HEAD + nd] = check_array(position, "position", (nd,))

    @property
    def goal(self):
        """Current goal target [m], shape (n_dims,) (copy)."""
        self._check_fitted()
        return self._params[kn.P_HEAD + self.n_dims_ :].copy()

    # ------------------------------------------------------------------
    def step(self, dt: float, current_position=None):
        """Integrate one control period (closed loop).

        Parameters
        ----------
        dt : float
            Time step [s], > 0.
        current_position : array, shape (n_dims,), optional
            Measured position [m]; drives phase stopping when
            ``phase_stop_gain > 0``.

        Returns
        -------
        position, velocity, acceleration : array, shape (n_dims,)
            New desired state [m, m/s, m/s^2]. These are read-only views of
            the internal state, overwritten by the next step: copy to keep.
        """
        dt = float(dt)
        if not 0.0 < dt < float("inf"):
            raise ValueError(f"dt must be a finite number > 0, got {dt}")
        m = self._meas
        if current_position is None:
            m[0] = 0.0
        else:
            m[1:] = check_measurement(current_position, "current_position", self.n_dims_)
            m[0] = 1.0
        if kn.dmp_step(dt, self._state, self._params, self._basis, m):
            raise ValueError("current_position contains NaN or infinite values")
        return self._views

    def rollout(self, dt: float, t_end: float = None):
        """Open-loop trajectory from the last :meth:`reset` configuration.

        Uses the current goal, start and ``tau``; does not change the stepping
        state. Identical to calling :meth:`step` repeatedly after ``reset``.

        Parameters
        ----------
        dt : float
            Time step [s].
        t_end : float, optional (default: ``tau``)
            Duration of the rollout [s].

        Returns
        -------
        t : array, shape (n_steps + 1,)
        positions, velocities, accelerations : array, shape (n_steps + 1, n_dims)
        """
        dt, n_steps = self._rollout_steps(dt, t_end)
        nd = self.n_dims_
        state = np.zeros_like(self._state)
        params = self._params.copy()
        params[kn.P_HEAD : kn.P_HEAD + nd] = self._reset_x
        v0 = self._learned_velocity() if self._default_v else self._reset_v
        kn.dmp_init_state(state, params, self._basis, self._reset_x, v0)
        pos = np.empty((n_steps + 1, nd))
        vel = np.empty_like(pos)
        acc = np.empty_like(pos)
        kn.dmp_rollout(dt, n_steps, state, params, self._basis, np.zeros(1 + nd), pos, vel, acc)
        return np.arange(n_steps + 1) * dt, pos, vel, acc

    # ------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain JSON-able dict (floats, ints, strings, lists)."""
        self._check_fitted()
        return fitted_dict(
            self,
            _KIND,
            n_dims=self.n_dims_,
            weights=self.weights_,
            start=self.start_,
            goal=self.goal_,
            start_velocity=self.start_velocity_,
            duration=self.duration_,
        )

    @classmethod
    def from_dict(cls, d: dict) -> "DMP":
        """Inverse of :meth:`to_dict`; the rollout is reproduced bit for bit."""
        check_kind(d, _KIND)
        obj = cls._from_config(d)
        nd = int(d["n_dims"])
        obj._configure(
            dict_array(d, "start", (nd,)),
            dict_array(d, "goal", (nd,)),
            check_scalar(d["duration"], "d['duration']", positive=True),
            dict_array(d, "weights", (nd, obj.n_basis)),
            dict_array(d, "start_velocity", (nd,)),
        )
        return obj
