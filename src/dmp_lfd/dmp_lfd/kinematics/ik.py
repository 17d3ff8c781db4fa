"""Cartesian inverse kinematics on a Pinocchio model, one damped-least-squares step a control tick.

The solver turns a stream of end-effector pose targets (one a control tick, e.g. from a DMP at
500 Hz) into joint position commands. Each :meth:`CartesianIK.step` does one Gauss-Newton step from
the previous solution (warm start), which tracks a smoothly moving target to second order:

.. math::

    e = \\begin{bmatrix} p^* - p(q) \\\\ \\log(R^* R(q)^T) \\end{bmatrix}, \\qquad
    \\Delta q = J^T (J J^T + \\lambda I)^{-1} e + (I - J^+ J)\\, k_n\\, \\Delta t\\, (q_n - q)

with the frame Jacobian :math:`J` (6, n) expressed in the world frame (``LOCAL_WORLD_ALIGNED``), so
position and orientation errors are both world-frame vectors. The second term pulls the joints
towards a posture :math:`q_n` inside the null space of the task (it only acts on redundant arms
such as the 7-DoF Panda; on the 6-DoF UR5e the null space is empty away from singularities).

Limits: a joint that would leave its position range (minus a margin) is clamped at the margin and
the step is solved again for the remaining joints (at most ``n`` passes, usually one); then the
whole step is scaled down uniformly so that no joint exceeds its velocity limit, which keeps the
Cartesian direction of motion.

The numerical part runs in one numba kernel; Pinocchio computes the pose and Jacobian. A tick costs
about 10 us on a 7-DoF arm (see ``bench/bench_execution.py``).

Targets the arm cannot follow (out of reach, blocked by joint limits) show as a residual error
that does not vanish; :meth:`CartesianIK.step` raises
:class:`~dmp_lfd.kinematics.ik_exceptions.TargetUnreachable` once it has persisted for
``unreachable_timeout`` seconds.

Quaternions are **wxyz** (scalar first) everywhere in this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from dmp_core import jit
from dmp_lfd.kinematics.ik_exceptions import (
    FrameNotFound,
    InvalidConfiguration,
    InvalidTarget,
    JointNotFound,
    TargetUnreachable,
)
from dmp_lfd.settings import setting

__all__ = ["CartesianIK", "IKStatus", "IKSettings"]

_STATUS_OK = 0
_STATUS_BAD_QUATERNION = 1
_STATUS_NON_FINITE = 2


@jit
def _rotation_from_quaternion(w, x, y, z, out):
    out[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[0, 1] = 2.0 * (x * y - w * z)
    out[0, 2] = 2.0 * (x * z + w * y)
    out[1, 0] = 2.0 * (x * y + w * z)
    out[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[1, 2] = 2.0 * (y * z - w * x)
    out[2, 0] = 2.0 * (x * z - w * y)
    out[2, 1] = 2.0 * (y * z + w * x)
    out[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@jit
def _rotation_log(r, out):
    """Rotation vector (3,) of a rotation matrix r (3, 3) [rad], robust near 0 and pi."""
    cos_angle = 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)
    if cos_angle > 1.0:
        cos_angle = 1.0
    elif cos_angle < -1.0:
        cos_angle = -1.0
    angle = math.acos(cos_angle)
    vx = r[2, 1] - r[1, 2]
    vy = r[0, 2] - r[2, 0]
    vz = r[1, 0] - r[0, 1]
    if angle < 1e-6:
        out[0] = 0.5 * vx
        out[1] = 0.5 * vy
        out[2] = 0.5 * vz
        return
    if angle < math.pi - 1e-4:
        k = angle / (2.0 * math.sin(angle))
        out[0] = k * vx
        out[1] = k * vy
        out[2] = k * vz
        return
    # Near pi: axis from the diagonal, sign from the (small) skew part.
    ax = math.sqrt(max(0.0, (r[0, 0] + 1.0) * 0.5))
    ay = math.sqrt(max(0.0, (r[1, 1] + 1.0) * 0.5))
    az = math.sqrt(max(0.0, (r[2, 2] + 1.0) * 0.5))
    if ax >= ay and ax >= az:
        ay = math.copysign(ay, r[0, 1] + r[1, 0])
        az = math.copysign(az, r[0, 2] + r[2, 0])
        if vx < 0.0:
            ax, ay, az = -ax, -ay, -az
    elif ay >= az:
        ax = math.copysign(ax, r[0, 1] + r[1, 0])
        az = math.copysign(az, r[1, 2] + r[2, 1])
        if vy < 0.0:
            ax, ay, az = -ax, -ay, -az
    else:
        ax = math.copysign(ax, r[0, 2] + r[2, 0])
        ay = math.copysign(ay, r[1, 2] + r[2, 1])
        if vz < 0.0:
            ax, ay, az = -ax, -ay, -az
    norm = math.sqrt(ax * ax + ay * ay + az * az)
    out[0] = angle * ax / norm
    out[1] = angle * ay / norm
    out[2] = angle * az / norm


@jit
def _cholesky_solve_6(a, b, n_rhs):
    """Solve a x = b in place for symmetric positive definite a (6, 6), b (6, n_rhs)."""
    lower = np.zeros((6, 6))
    for i in range(6):
        for j in range(i + 1):
            s = a[i, j]
            for k in range(j):
                s -= lower[i, k] * lower[j, k]
            if i == j:
                lower[i, i] = math.sqrt(s if s > 1e-300 else 1e-300)
            else:
                lower[i, j] = s / lower[j, j]
    for c in range(n_rhs):
        for i in range(6):
            s = b[i, c]
            for k in range(i):
                s -= lower[i, k] * b[k, c]
            b[i, c] = s / lower[i, i]
        for i in range(5, -1, -1):
            s = b[i, c]
            for k in range(i + 1, 6):
                s -= lower[k, i] * b[k, c]
            b[i, c] = s / lower[i, i]


@jit
def _dls_step(
    jac,
    pose,
    p_tgt,
    q_tgt,
    q,
    q_posture,
    lower,
    upper,
    dq_max,
    damping,
    posture_gain_dt,
    q_out,
    info,
):
    """One clamped damped-least-squares step. Fills q_out (n,) and info (5,).

    info = [status, position error, orientation error, residual position, residual orientation]
    (errors before the step [m], [rad]; residuals = linearised error left after it).
    """
    n = q.shape[0]
    qn = q_tgt[0] * q_tgt[0] + q_tgt[1] * q_tgt[1] + q_tgt[2] * q_tgt[2] + q_tgt[3] * q_tgt[3]
    if not (abs(qn - 1.0) < 1e-3):
        info[0] = 1.0
        for i in range(n):
            q_out[i] = q[i]
        return
    for i in range(3):
        if not math.isfinite(p_tgt[i]):
            info[0] = 2.0
            for k in range(n):
                q_out[k] = q[k]
            return
    s = 1.0 / math.sqrt(qn)
    p_cur = pose[:3, 3]
    r_cur = np.ascontiguousarray(pose[:3, :3])
    r_tgt = np.empty((3, 3))
    _rotation_from_quaternion(q_tgt[0] * s, q_tgt[1] * s, q_tgt[2] * s, q_tgt[3] * s, r_tgt)
    r_err = r_tgt @ r_cur.T
    e = np.empty(6)
    e[0] = p_tgt[0] - p_cur[0]
    e[1] = p_tgt[1] - p_cur[1]
    e[2] = p_tgt[2] - p_cur[2]
    rv = np.empty(3)
    _rotation_log(r_err, rv)
    e[3] = rv[0]
    e[4] = rv[1]
    e[5] = rv[2]
    info[0] = 0.0
    info[1] = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    info[2] = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])

    clamped = np.zeros(n, dtype=np.bool_)
    dq = np.zeros(n)
    jr = jac.copy()
    rhs = np.empty((6, n + 1))
    for _pass in range(n):
        # Error left for the free joints after the clamped ones moved.
        for i in range(6):
            acc = e[i]
            for j in range(n):
                if clamped[j]:
                    acc -= jac[i, j] * dq[j]
            rhs[i, 0] = acc
            for j in range(n):
                rhs[i, j + 1] = jr[i, j]
        a = jr @ jr.T
        for i in range(6):
            a[i, i] += damping
        _cholesky_solve_6(a, rhs, n + 1)
        # rhs[:, 0] = A^-1 e_r ; rhs[:, 1:] = A^-1 Jr
        for j in range(n):
            if clamped[j]:
                continue
            acc = 0.0
            for i in range(6):
                acc += jr[i, j] * rhs[i, 0]
            dq[j] = acc
        if posture_gain_dt > 0.0:
            z = np.zeros(n)
            for j in range(n):
                if not clamped[j]:
                    z[j] = posture_gain_dt * (q_posture[j] - q[j])
            # (I - Jr^T A^-1 Jr) z
            jz = np.zeros(6)
            for i in range(6):
                acc = 0.0
                for j in range(n):
                    acc += rhs[i, j + 1] * z[j]
                jz[i] = acc
            for j in range(n):
                if clamped[j]:
                    continue
                acc = z[j]
                for i in range(6):
                    acc -= jr[i, j] * jz[i]
                dq[j] += acc
        newly = False
        for j in range(n):
            if clamped[j]:
                continue
            qj = q[j] + dq[j]
            if qj > upper[j]:
                dq[j] = min(upper[j] - q[j], 0.0) if q[j] > upper[j] else upper[j] - q[j]
                clamped[j] = True
                newly = True
            elif qj < lower[j]:
                dq[j] = max(lower[j] - q[j], 0.0) if q[j] < lower[j] else lower[j] - q[j]
                clamped[j] = True
                newly = True
        if not newly:
            break
        for i in range(6):
            for j in range(n):
                if clamped[j]:
                    jr[i, j] = 0.0
    # Uniform scaling to the velocity limits keeps the Cartesian direction.
    scale = 1.0
    for j in range(n):
        mag = abs(dq[j])
        if mag > dq_max[j] and mag > 0.0:
            scale = min(scale, dq_max[j] / mag)
    for j in range(n):
        q_out[j] = q[j] + scale * dq[j]
    # Linearised residual after the step.
    rp = 0.0
    ro = 0.0
    for i in range(6):
        acc = e[i]
        for j in range(n):
            acc -= jac[i, j] * scale * dq[j]
        if i < 3:
            rp += acc * acc
        else:
            ro += acc * acc
    info[3] = math.sqrt(rp)
    info[4] = math.sqrt(ro)


@dataclass
class IKSettings:
    """Tunable numbers of :class:`CartesianIK`, each with its spec (:mod:`dmp_lfd.settings`);
    ``cartesian_controller`` declares each as a parameter (``posture_gain`` None as -1).

    Attributes
    ----------
    damping : float
        [m^2] DLS damping ``lambda`` added to the diagonal of ``J J^T`` (rad^2 for the rotation
        rows); larger is more robust near singularities and less exact.
    posture_gain : float or None
        [1/s] Null-space posture rate at which the joints are pulled towards the posture; None
        (parameter -1, the default) = 2 on redundant arms (more than 6 joints), 0 otherwise: with
        damping the null-space projector of a 6-DoF arm is not exactly zero and would bias the
        solution.
    position_margin : float
        [rad] Distance kept from each joint's position limits.
    position_tolerance : float
        [m] Residual position error above which the target counts as not followed.
    orientation_tolerance : float
        [rad] Residual orientation error above which the target counts as not followed.
    unreachable_timeout : float
        [s] Time the target may stay not followed before :meth:`CartesianIK.step` raises
        :class:`TargetUnreachable`. Passing close to a wrist singularity under the velocity
        limits leaves a residual for more than 1 s (UR5e pouring: up to 15 deg for over a
        second, then caught up), hence the default of 2 s.
    """

    damping: float = setting(1e-4, 0.0, 1.0)
    posture_gain: float | None = setting(None, 0.0, 100.0, none=-1.0, type=float)
    position_margin: float = setting(0.02, 0.0, 0.5)
    position_tolerance: float = setting(0.005, 1e-5, 1.0)
    orientation_tolerance: float = setting(0.03, 1e-5, 3.2)
    unreachable_timeout: float = setting(2.0, 0.0, 10.0)


@dataclass
class IKStatus:
    """What the last :meth:`CartesianIK.step` did.

    Attributes
    ----------
    position_error, orientation_error : float
        Error [m], [rad] between the target and the pose of the previous solution.
    residual_position, residual_orientation : float
        Linearised error [m], [rad] left after the step (non-zero when limits clamp the step).
    not_followed_time : float
        How long [s] the residual has been above the tolerances without interruption.
    """

    position_error: float = 0.0
    orientation_error: float = 0.0
    residual_position: float = 0.0
    residual_orientation: float = 0.0
    not_followed_time: float = 0.0


class CartesianIK:
    """Differential IK of one frame of a serial arm, with joint limits and a null-space posture.

    Parameters
    ----------
    model : pinocchio.Model
        The robot model; joints not in ``joint_names`` are locked at ``locked_configuration``.
    frame : str
        Name of the controlled frame (a body, site or link of the model).
    joint_names : sequence of str, optional
        Joints the solver moves, in command order. Default: the 1-DoF joints between the root and
        ``frame`` (the arm, without gripper fingers).
    velocity_limits : sequence of float, optional
        Joint velocity limits [rad/s], one a joint. Default: the model's where finite, else
        ``default_velocity_limit``.
    default_velocity_limit : float
        [rad/s] used for joints without a finite model limit.
    posture : sequence of float, optional
        Null-space posture [rad] (default: the middle of each joint's range).
    locked_configuration : ndarray, optional
        Full model configuration used for locked joints (default: ``pinocchio.neutral``).
    settings : IKSettings, optional
        Damping, gains, tolerances.

    Raises
    ------
    FrameNotFound
        ``frame`` is not a frame of ``model`` (the error lists the frames).
    JointNotFound
        A name in ``joint_names`` is not a 1-DoF joint of ``model``.
    """

    def __init__(
        self,
        model,
        frame: str,
        joint_names: Sequence[str] | None = None,
        *,
        velocity_limits: Sequence[float] | None = None,
        default_velocity_limit: float = 2.0,
        posture: Sequence[float] | None = None,
        locked_configuration: np.ndarray | None = None,
        settings: IKSettings | None = None,
    ):
        import pinocchio as pin

        self._pin = pin
        frames = [f.name for f in model.frames]
        if not model.existFrame(frame):
            raise FrameNotFound(frame, frames)
        one_dof = {model.names[j]: j for j in range(1, model.njoints) if model.joints[j].nq == 1}
        if joint_names is None:
            chain = []
            j = model.frames[model.getFrameId(frame)].parentJoint
            while j > 0:
                if model.joints[j].nq == 1:
                    chain.append(model.names[j])
                j = model.parents[j]
            joint_names = list(reversed(chain))
        unknown = [n for n in joint_names if n not in one_dof]
        if unknown:
            raise JointNotFound(unknown, list(one_dof))
        self.joint_names = list(joint_names)
        keep = set(self.joint_names)
        lock = [j for j in range(1, model.njoints) if model.names[j] not in keep]
        full_q = (
            pin.neutral(model)
            if locked_configuration is None
            else np.asarray(locked_configuration, dtype=float)
        )
        reduced = pin.buildReducedModel(model, lock, full_q) if lock else model.copy()
        # The reduced model orders joints by the kinematic tree; map to the requested order.
        order = [reduced.joints[reduced.getJointId(n)].idx_q for n in self.joint_names]
        self._order = np.array(order, dtype=int)
        self.model = reduced
        self.data = reduced.createData()
        self.frame = frame
        self.frame_id = int(reduced.getFrameId(frame))
        n = reduced.nq
        self.nq = n
        self.settings = replace(settings) if settings is not None else IKSettings()
        if self.settings.posture_gain is None:
            self.settings.posture_gain = 2.0 if n > 6 else 0.0
        lower = reduced.lowerPositionLimit[self._order].astype(float)
        upper = reduced.upperPositionLimit[self._order].astype(float)
        lower[~np.isfinite(lower)] = -np.pi * 2
        upper[~np.isfinite(upper)] = np.pi * 2
        self.lower_limits = lower
        self.upper_limits = upper
        if velocity_limits is None:
            vel = reduced.velocityLimit[self._order].astype(float)
            vel[~np.isfinite(vel) | (vel <= 0)] = float(default_velocity_limit)
        else:
            vel = np.asarray(velocity_limits, dtype=float)
            if vel.shape != (n,):
                raise ValueError(f"velocity_limits must have shape ({n},), got {vel.shape}")
        self.velocity_limits = vel
        self.posture = (
            0.5 * (lower + upper) if posture is None else self._check_q(posture, "posture")
        )
        self.q = self.posture.copy()
        self.status = IKStatus()
        self._info = np.zeros(5)
        self._q_out = np.zeros(n)
        self._q_full = np.zeros(n)
        self._reordered = not np.array_equal(self._order, np.arange(n))
        self._dq_max_dt = -1.0
        self.update_limits()

    # -- construction ---------------------------------------------------------------------------

    @classmethod
    def from_description(
        cls, description: str, frame: str, joint_names: Sequence[str] | None = None, **kwargs
    ) -> "CartesianIK":
        """Load a URDF/MJCF file or a built-in robot name through
        :class:`dmp_lfd.kinematics.robot_model.RobotModel`.

        Raises
        ------
        dmp_lfd.errors.InvalidRobotDescription
            The description cannot be loaded.
        FrameNotFound
            ``frame`` is not in the model.
        """
        from dmp_lfd import errors
        from dmp_lfd.kinematics.robot_model import RobotModel

        try:
            robot = RobotModel.from_description(description, frame)
        except errors.FrameNotFound as exc:
            raise FrameNotFound(frame, exc.valid) from exc
        return cls(robot.model, frame, joint_names, **kwargs)

    # -- helpers --------------------------------------------------------------------------------

    def _check_q(self, q, name="q") -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != (self.nq,):
            raise InvalidConfiguration(f"{name} must have shape ({self.nq},), got {q.shape}", q)
        if not np.all(np.isfinite(q)):
            raise InvalidConfiguration(f"{name} has non-finite values", q)
        return q

    def update_limits(self) -> None:
        """Recompute the bounds used by :meth:`step` after changing limits or
        ``position_margin``."""
        m = self.settings.position_margin
        lo = self.lower_limits + m
        hi = self.upper_limits - m
        bad = lo > hi
        lo[bad] = hi[bad] = 0.5 * (self.lower_limits[bad] + self.upper_limits[bad])
        self._lo, self._hi = lo, hi
        self._dq_max_dt = -1.0

    def forward_kinematics(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Pose of the frame at ``q`` (n,) [rad]: position (3,) [m], quaternion (4,) wxyz,
        w >= 0."""
        q = self._check_q(q)
        placement = self._placement(q)
        return placement.translation.copy(), self._quaternion_wxyz(placement.rotation)

    def _quaternion_wxyz(self, rotation) -> np.ndarray:
        """Unit quaternion (4,) wxyz, w >= 0, of one rotation matrix (3, 3).

        Eigen's conversion through Pinocchio: about 15 us, against 170 us for the batched numpy
        :func:`dmp_lfd.transforms.quaternion_from_matrix` (the control tick calls this at 500 Hz).
        """
        x, y, z, w = self._pin.Quaternion(rotation).coeffs()
        norm = math.copysign(math.sqrt(w * w + x * x + y * y + z * z), w)
        return np.array((w / norm, x / norm, y / norm, z / norm))

    def _placement(self, q):
        pin = self._pin
        self._q_full[self._order] = q
        pin.framesForwardKinematics(self.model, self.data, self._q_full)
        return self.data.oMf[self.frame_id]

    def reach(self) -> tuple[np.ndarray, float]:
        """A sphere that holds every pose the frame can reach: centre (3,) [m], radius [m].

        The centre is the first joint's origin; the radius is the sum of the distances between
        consecutive joint origins and from the last one to the frame. Each distance is the same in
        every configuration (both points are fixed in one link), so by the triangle inequality no
        configuration puts the frame farther away: a bound, not the exact workspace.
        """
        pin = self._pin
        pin.framesForwardKinematics(self.model, self.data, pin.neutral(self.model))
        points = [self.data.oMi[j].translation.copy() for j in range(1, self.model.njoints)]
        points.append(self.data.oMf[self.frame_id].translation.copy())
        radius = float(sum(np.linalg.norm(b - a) for a, b in zip(points[:-1], points[1:])))
        return points[0], radius

    def reset(self, q) -> None:
        """Start the warm start from ``q`` (n,) [rad], e.g. the measured joint positions."""
        self.q = self._check_q(q).copy()
        self.status = IKStatus()

    # -- solving --------------------------------------------------------------------------------

    def _update_status(self, p, qt, dt: float) -> None:
        """Store the errors of the last step; raise once the target stayed unreachable too long."""
        info = self._info
        s = self.settings
        st = self.status
        st.position_error, st.orientation_error = float(info[1]), float(info[2])
        st.residual_position, st.residual_orientation = float(info[3]), float(info[4])
        if (
            st.residual_position > s.position_tolerance
            or st.residual_orientation > s.orientation_tolerance
        ):
            st.not_followed_time += dt
            if st.not_followed_time > s.unreachable_timeout:
                raise TargetUnreachable(
                    p,
                    qt,
                    st.residual_position,
                    st.residual_orientation,
                    self.q,
                    f"not followed for {st.not_followed_time:.2f} s",
                )
        else:
            st.not_followed_time = 0.0

    def step(self, position, quaternion, dt: float) -> np.ndarray:
        """One IK step towards a target pose; returns the new joint command.

        Parameters
        ----------
        position : array_like, shape (3,)
            Target position [m] in the model's world frame.
        quaternion : array_like, shape (4,)
            Target orientation, unit quaternion **wxyz**.
        dt : float
            Control period [s]: scales the velocity limits and the posture term.

        Returns
        -------
        q : ndarray, shape (n,)
            Joint positions [rad] in ``joint_names`` order (also stored in ``self.q``).

        Raises
        ------
        InvalidTarget
            The target is not finite or the quaternion is not of unit norm (1e-3).
        TargetUnreachable
            The residual error stayed above the tolerances for ``unreachable_timeout``.
        """
        pin = self._pin
        p = np.asarray(position, dtype=float)
        qt = np.asarray(quaternion, dtype=float)
        q_full = self._q_full
        q_full[self._order] = self.q
        jac = pin.computeFrameJacobian(
            self.model, self.data, q_full, self.frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        pose = self.data.oMf[self.frame_id].homogeneous
        if self._reordered:
            jac = jac[:, self._order]
        s = self.settings
        if dt != self._dq_max_dt:
            self._dq_max = self.velocity_limits * dt
            self._dq_max_dt = dt
        _dls_step(
            jac,
            pose,
            p,
            qt,
            self.q,
            self.posture,
            self._lo,
            self._hi,
            self._dq_max,
            s.damping,
            s.posture_gain * dt,
            self._q_out,
            self._info,
        )
        info = self._info
        if info[0] != _STATUS_OK:
            reason = (
                "quaternion is not of unit norm"
                if info[0] == _STATUS_BAD_QUATERNION
                else "position is not finite"
            )
            raise InvalidTarget(reason, p, qt)
        self.q = self._q_out.copy()
        self._update_status(p, qt, dt)
        return self.q

    def solve(
        self,
        position,
        quaternion,
        q0=None,
        max_iterations: int = 300,
        position_tolerance: float = 1e-4,
        orientation_tolerance: float = 1e-3,
        dt: float = 0.05,
        posture_gain: float | None = None,
    ) -> np.ndarray:
        """Iterate :meth:`step` on a fixed target until it converges (e.g. a start configuration).

        Parameters
        ----------
        position, quaternion
            Target [m] and orientation (wxyz) as in :meth:`step`.
        q0 : array_like, optional
            Start configuration [rad] (default: the current warm start).
        max_iterations : int
            Iteration limit; the solver reports failure instead of looping forever.
        position_tolerance, orientation_tolerance : float
            Convergence thresholds [m], [rad].
        dt : float
            Pseudo time step [s] of each iteration (bounds a step by ``velocity_limits * dt``).
        posture_gain : float, optional
            Rate [1/s] of the null-space posture term during the solve (default:
            ``settings.posture_gain``). With damping that term leaves a residual error on a
            redundant arm (of the order of 1e-5 m on the Panda at the default gain); 0 solves
            the pose itself to any tolerance, the redundancy resolved from the start by the
            least-squares steps (the scripted teacher's pose IK).

        Returns
        -------
        q : ndarray, shape (n,)

        Raises
        ------
        TargetUnreachable
            Not converged after ``max_iterations`` (the error keeps the last iterate).
        """
        if q0 is not None:
            self.reset(q0)
        s = self.settings
        saved = s.unreachable_timeout, s.posture_gain
        s.unreachable_timeout = math.inf
        if posture_gain is not None:
            s.posture_gain = float(posture_gain)
        try:
            for _ in range(max_iterations):
                self.step(position, quaternion, dt)
                if (
                    self.status.position_error < position_tolerance
                    and self.status.orientation_error < orientation_tolerance
                ):
                    self.status.not_followed_time = 0.0
                    return self.q
        finally:
            s.unreachable_timeout, s.posture_gain = saved
        raise TargetUnreachable(
            position,
            quaternion,
            self.status.position_error,
            self.status.orientation_error,
            self.q,
            f"{max_iterations} iterations",
        )
