"""Configuration and learning shared by :class:`DMP` and :class:`CartesianDMP`."""

import math

import numpy as np

from . import _fit_kernels as fk
from . import _kernels as kn
from ._basis import WIDTH_HEURISTICS, basis_centers, basis_widths
from ._canonical_system import canonical_system_alpha
from ._transformation import FORMULATIONS, critical_damping
from ._validation import check_scalar

REGRESSIONS = ("ridge", "lwr")
DEFAULT_K = 156.25  # = 25^2 / 4, critically damped with D = 25
DEFAULT_ALPHA_S = canonical_system_alpha(1e-3)


def sample_arrays(n, widths):
    """C-contiguous (n, w) float arrays for each w in ``widths``, in one block.

    Long demonstrations need several arrays of a few MB each. Allocated
    separately, they are handed back to the operating system when freed
    (glibc's trim threshold adapts to the largest single block) and
    page-faulted in again by the next fit, which costs more than the
    arithmetic on them; one block of the total size is reused instead.
    """
    buf = np.empty(n * sum(widths))
    out = []
    start = 0
    for w in widths:
        out.append(buf[start : start + n * w].reshape(n, w))
        start += n * w
    return out


class DMPBase:
    """Common configuration; see :class:`DMP` for the parameters."""

    REST_EXTENSION = 0.5  # virtual rest after the demo, in units of tau
    REST_SAMPLES = 200

    def __init__(
        self,
        n_basis: int = 30,
        formulation: str = "modified",
        k: float = DEFAULT_K,
        d: float = None,
        alpha_s: float = DEFAULT_ALPHA_S,
        width_heuristic: str = "overlap",
        basis_overlap: float = 0.5,
        regression: str = "ridge",
        regularization: float = 1e-10,
        goal_filter_gain: float = 0.0,
        phase_stop_gain: float = 0.0,
    ):
        if isinstance(n_basis, bool) or int(n_basis) != n_basis or n_basis < 1:
            raise ValueError(f"n_basis must be a positive integer, got {n_basis!r}")
        if formulation not in FORMULATIONS:
            raise ValueError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
        if regression not in REGRESSIONS:
            raise ValueError(f"regression must be one of {REGRESSIONS}, got {regression!r}")
        if width_heuristic not in WIDTH_HEURISTICS:
            raise ValueError(
                f"width_heuristic must be one of {WIDTH_HEURISTICS}, got {width_heuristic!r}"
            )
        self.n_basis = int(n_basis)
        self.formulation = formulation
        self.k = check_scalar(k, "k", positive=True)
        self.d = critical_damping(self.k) if d is None else check_scalar(d, "d", nonnegative=True)
        self.alpha_s = check_scalar(alpha_s, "alpha_s", positive=True)
        self.width_heuristic = width_heuristic
        self.basis_overlap = check_scalar(basis_overlap, "basis_overlap", positive=True)
        self.regression = regression
        self.regularization = check_scalar(regularization, "regularization", nonnegative=True)
        self._goal_filter_gain = check_scalar(
            goal_filter_gain, "goal_filter_gain", nonnegative=True
        )
        self._phase_stop_gain = check_scalar(phase_stop_gain, "phase_stop_gain", nonnegative=True)
        self.centers_ = basis_centers(self.n_basis, self.alpha_s)
        self.widths_ = basis_widths(
            self.centers_, self.width_heuristic, self.basis_overlap, self.alpha_s
        )
        self._params = None
        self._state = None

    # ------------------------------------------------------------------
    def _head(self, params, tau):
        params[kn.P_K] = self.k
        params[kn.P_D] = self.d
        params[kn.P_ALPHA] = self.alpha_s
        params[kn.P_ALPHA_G] = self._goal_filter_gain
        params[kn.P_ALPHA_E] = self._phase_stop_gain
        params[kn.P_TAU] = tau
        params[kn.P_FORM] = 1.0 if self.formulation == "modified" else 0.0

    def _make_basis(self, weights):
        basis = np.empty((2 + weights.shape[0], self.n_basis))
        basis[0] = self.centers_
        basis[1] = self.widths_
        basis[2:] = weights
        return np.ascontiguousarray(basis)

    def _learn_weights(self, sigma, goal_error, yd, ydd, amplitude, tau):
        """Weights (n_dims, n_basis) from demo quantities (eqs. 2.4/2.6).

        ``sigma`` (n,) is the normalised time ``(t - t0) / tau`` of the
        samples. Each sample is weighted by the normalised time it covers, so
        non-uniform stamps do not bias the fit towards densely sampled parts.
        ``REST_SAMPLES`` virtual samples of the goal at rest over
        ``(1, 1 + REST_EXTENSION]`` are added: they pin the last basis
        functions so that the forcing term fades out without pushing the
        system away from the goal after the end (no drift).

        ``goal_error`` (n, n_dims) may be overwritten with the target forcing
        term (both callers pass a temporary): one array fewer whose first
        touch costs page faults on long demonstrations.
        """
        m = goal_error.shape[1]
        sig_e = 1.0 + self.REST_EXTENSION * np.arange(1, self.REST_SAMPLES + 1) / self.REST_SAMPLES
        nb = self.n_basis
        gram = np.zeros((nb, nb))
        rhs = np.zeros((nb, m))
        den = np.zeros(nb)
        ridge = self.regression == "ridge"
        modified = self.formulation == "modified"
        amplitude = np.ascontiguousarray(amplitude, dtype=float)
        at_rest = np.zeros((self.REST_SAMPLES, m))
        for sig, ge, v, a in (
            (sigma, goal_error, yd, ydd),
            (sig_e, np.zeros_like(at_rest), at_rest, at_rest),
        ):
            s = np.exp(-self.alpha_s * sig)
            # C-contiguous inputs keep to the kernels compiled at build time
            f = np.ascontiguousarray(ge)
            fk.forcing_targets(
                f,
                np.ascontiguousarray(v),
                np.ascontiguousarray(a),
                s,
                amplitude,
                tau,
                self.k,
                self.d,
                modified,
                f,
            )
            sw = np.empty(sig.shape[0])
            sw[1:-1] = 0.5 * (sig[2:] - sig[:-2])
            sw[0] = 0.5 * (sig[1] - sig[0])
            sw[-1] = 0.5 * (sig[-1] - sig[-2])
            fk.regression_sums(s, f, sw, self.centers_, self.widths_, ridge, gram, rhs, den)
        return self._finish_weights(gram, rhs, den, ridge)

    def _finish_weights(self, gram, rhs, den, ridge):
        if not ridge:
            return (rhs / np.maximum(den, 1e-300)[:, None]).T
        nb = self.n_basis
        iu = np.triu_indices(nb, 1)
        gram[iu[1], iu[0]] = gram[iu]
        lam = self.regularization * max(np.trace(gram) / nb, 1e-300)
        gram[np.diag_indices_from(gram)] += lam
        try:
            return np.linalg.solve(gram, rhs).T
        except np.linalg.LinAlgError:  # pragma: no cover
            return np.linalg.lstsq(gram, rhs, rcond=None)[0].T

    def _check_fitted(self):
        if self._params is None:
            raise RuntimeError(f"{type(self).__name__} is not configured: call fit() first")

    def _rollout_steps(self, dt, t_end):
        """Checked ``dt`` [s] and the number of steps to ``t_end`` [s].

        ``t_end`` defaults to ``tau``; raises as :meth:`_check_fitted` and
        for a ``dt`` that is not > 0 or a negative ``t_end``.
        """
        self._check_fitted()
        dt = check_scalar(dt, "dt", positive=True)
        t_end = self.tau if t_end is None else check_scalar(t_end, "t_end", nonnegative=True)
        return dt, int(round(t_end / dt))

    # ------------------------------------------------------------------
    @property
    def tau(self) -> float:
        """Temporal scaling = movement duration [s]; settable at any step.

        Defaults to the demonstration's duration ``duration_``. The state keeps
        the actual (unscaled) velocity, so changing ``tau`` mid-run changes
        the speed of the remaining movement without a velocity jump.
        """
        self._check_fitted()
        return float(self._params[kn.P_TAU])

    @tau.setter
    def tau(self, value):
        self._check_fitted()
        self._params[kn.P_TAU] = check_scalar(value, "tau", positive=True)

    @property
    def goal_filter_gain(self) -> float:
        """Goal filter gain ``alpha_g`` (``tau gdot = alpha_g (g_target - g)``).

        0 disables the filter (goal changes act immediately)."""
        return self._goal_filter_gain

    @goal_filter_gain.setter
    def goal_filter_gain(self, value):
        self._set_gain("goal_filter_gain", value, kn.P_ALPHA_G)

    @property
    def phase_stop_gain(self) -> float:
        """Phase-stopping gain ``alpha_e`` [1 / (m^2 + rad^2)]; 0 disables it."""
        return self._phase_stop_gain

    @phase_stop_gain.setter
    def phase_stop_gain(self, value):
        self._set_gain("phase_stop_gain", value, kn.P_ALPHA_E)

    def _set_gain(self, name, value, index):
        """Store the gain ``name`` (checked >= 0), also in ``_params``.

        ``index`` is its slot in ``_params``, written once configured.
        """
        value = check_scalar(value, name, nonnegative=True)
        setattr(self, "_" + name, value)
        if self._params is not None:
            self._params[index] = value

    @property
    def phase(self) -> float:
        """Current phase ``s`` in (0, 1] (1 at the start)."""
        self._check_fitted()
        return float(self._state[self._s_index])

    @property
    def time(self) -> float:
        """Time integrated since the last :meth:`reset` [s]."""
        self._check_fitted()
        return float(self._state[self._s_index + 1])

    @property
    def done(self) -> bool:
        """Whether the phase has run its course (``s <= exp(-alpha_s)``).

        Without phase stopping this happens at ``time >= tau``; the system
        keeps converging to the goal (and stays there) if stepped further.
        """
        self._check_fitted()
        return bool(self._state[self._s_index] <= math.exp(-self.alpha_s) * (1.0 + 1e-9))

    def _config_dict(self):
        return {
            "formulation": self.formulation,
            "k": float(self.k),
            "d": float(self.d),
            "alpha_s": float(self.alpha_s),
            "n_basis": int(self.n_basis),
            "width_heuristic": self.width_heuristic,
            "basis_overlap": float(self.basis_overlap),
            "regression": self.regression,
            "regularization": float(self.regularization),
            "centers": [float(c) for c in self.centers_],
            "widths": [float(w) for w in self.widths_],
            "goal_filter_gain": float(self._goal_filter_gain),
            "phase_stop_gain": float(self._phase_stop_gain),
        }

    @classmethod
    def _from_config(cls, d):
        try:
            obj = cls(
                n_basis=int(d["n_basis"]),
                formulation=d["formulation"],
                k=d["k"],
                d=d["d"],
                alpha_s=d["alpha_s"],
                width_heuristic=d.get("width_heuristic", "overlap"),
                basis_overlap=d.get("basis_overlap", 0.5),
                regression=d.get("regression", "ridge"),
                regularization=d.get("regularization", 1e-10),
                goal_filter_gain=d.get("goal_filter_gain", 0.0),
                phase_stop_gain=d.get("phase_stop_gain", 0.0),
            )
        except KeyError as exc:
            raise ValueError(f"d is missing the key {exc.args[0]!r}") from None
        from ._validation import check_array

        obj.centers_ = check_array(d["centers"], "d['centers']", (obj.n_basis,))
        obj.widths_ = check_array(d["widths"], "d['widths']", (obj.n_basis,))
        return obj
