"""MuJoCo simulation of a scene with one arm: joint position control, gripper, object moves.

Quaternions in this module are MuJoCo's order, w x y z (scalar first).
"""

from __future__ import annotations

import numpy as np

from dmp_lfd.kinematics.robots import ROBOTS, RobotInfo

from .scene import SceneConfig, build_scene_spec

__all__ = ["Simulation", "ROBOT_PREFIX"]

#: Prefix of the robot's element names inside the scene model.
ROBOT_PREFIX = "robot/"


def _slerp(q0: np.ndarray, q1: np.ndarray, s: float) -> np.ndarray:
    """Spherical interpolation of unit quaternions (wxyz), s in [0, 1]."""
    dot = float(np.dot(q0, q1))
    if dot < 0.0:
        q1, dot = -q1, -dot
    if dot > 0.9995:
        q = q0 + s * (q1 - q0)
        return q / np.linalg.norm(q)
    theta = np.arccos(dot)
    return (np.sin((1 - s) * theta) * q0 + np.sin(s * theta) * q1) / np.sin(theta)


def _index(addresses: np.ndarray):
    """``addresses`` as a slice when they are consecutive (indexing with it is cheaper)."""
    addresses = np.asarray(addresses)
    if addresses.size and np.array_equal(
        addresses, np.arange(addresses[0], addresses[0] + addresses.size)
    ):
        return slice(int(addresses[0]), int(addresses[0]) + addresses.size)
    return addresses


def _gather(source: np.ndarray, index, out: np.ndarray | None = None) -> np.ndarray:
    """``source[index]`` as a new array, or written into ``out`` (returned)."""
    if out is None:
        return np.array(source[index])
    out[:] = source[index]
    return out


class _Move:
    """A straight-line push of a free body from one pose to another over a duration."""

    def __init__(self, start_time, duration, p0, q0, p1, q1):
        self.start_time = start_time
        self.duration = duration
        self.p0, self.q0, self.p1, self.q1 = p0, q0, p1, q1

    def pose(self, t: float):
        s = (
            1.0
            if self.duration <= 0
            else min(max((t - self.start_time) / self.duration, 0.0), 1.0)
        )
        return self.p0 + s * (self.p1 - self.p0), _slerp(self.q0, self.q1, s), s >= 1.0


class Simulation:
    """The table, the scene's objects and one arm with its gripper, simulated by MuJoCo.

    Parameters
    ----------
    robot : str
        ``"ur5e"`` (UR5e + Robotiq 2F-140) or ``"panda"`` (Franka Panda + hand).
    scene : SceneConfig, optional
        The objects, their initial placement and the timestep. Defaults to ``SceneConfig()``
        (the can and the cup).
    seed : int
        Seed of :attr:`rng`; the physics itself is deterministic.
    position_jitter : float
        Standard deviation [m] of a random (x, y) offset of each object at every :meth:`reset`
        (drawn from :attr:`rng`); 0 places objects exactly as configured.

    Notes
    -----
    The arm is held by joint position servos with gravity compensation; :meth:`set_arm_command`
    sets their targets. The gripper is a position servo with a force limit, so closing on an
    object squeezes it with a bounded force; grasps hold by friction only.
    """

    def __init__(
        self,
        robot: str = "panda",
        scene: SceneConfig | None = None,
        seed: int = 0,
        position_jitter: float = 0.0,
    ):
        import mujoco

        if robot not in ROBOTS:
            raise ValueError(f"robot must be one of {sorted(ROBOTS)}, got {robot!r}")
        self._mj = mujoco
        self.robot = robot
        self.info: RobotInfo = ROBOTS[robot]
        self.scene = scene or SceneConfig()
        self.seed = int(seed)
        self.position_jitter = float(position_jitter)
        self.rng = np.random.default_rng(self.seed)
        self.spec = build_scene_spec(robot, self.scene)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        p = ROBOT_PREFIX
        info = self.info

        def jid(name):
            return m.joint(p + name).id

        self._arm_qadr = np.array([m.jnt_qposadr[jid(n)] for n in info.arm_joint_names])
        self._arm_vadr = np.array([m.jnt_dofadr[jid(n)] for n in info.arm_joint_names])
        self._grip_qadr = np.array([m.jnt_qposadr[jid(n)] for n in info.gripper_joint_names])
        self._grip_vadr = np.array([m.jnt_dofadr[jid(n)] for n in info.gripper_joint_names])
        # Where the arm and gripper joint states sit (read at every published sample).
        self._joint_q = _index(np.concatenate([self._arm_qadr, self._grip_qadr]))
        self._joint_v = _index(np.concatenate([self._arm_vadr, self._grip_vadr]))
        self._arm_act = np.array(
            [m.actuator(p + f"{n}_position").id for n in info.arm_joint_names]
        )
        self._grip_act = np.array(
            [m.actuator(p + f"{n}_position").id for n in info.gripper_actuated_joints]
        )
        self._n_arm = len(self._arm_act)
        self._arm_actuators = _index(self._arm_act)  # ctrl and actuator_force of the arm
        self._tcp = m.body(p + info.end_effector_frame).id
        self._pads = [m.geom(p + g).id for g in info.finger_pads]
        self.object_names = list(self.scene.objects)
        self._obj_body = {n: m.body(n).id for n in self.object_names}
        self._obj_qadr = {n: m.jnt_qposadr[m.joint(f"{n}_joint").id] for n in self.object_names}
        self._obj_vadr = {n: m.jnt_dofadr[m.joint(f"{n}_joint").id] for n in self.object_names}
        self._moves: dict[str, _Move] = {}
        self._renderer = None
        self._data_width_inputs = self._width_inputs(self.data)  # views: follow every step
        self._calibrate_gripper()
        self._initial_poses = self.scene.initial_poses()
        self._initial_arm = np.array(info.home_configuration, dtype=float)
        self.reset()

    # ------------------------------------------------------------------ setup
    def _coupled_gripper_qpos(self, c: float) -> np.ndarray:
        """Gripper joint positions for gripper coordinate ``c`` (the tendon couplings)."""
        if self.robot == "ur5e":
            # finger_joint = c, right_outer = -c; inner fingers and knuckles follow the tendons.
            return np.array([c, -c / 1.5, c / 5.25, -c, -c / 1.5, c / 5.25])
        return np.array([c, -c])

    def _calibrate_gripper(self):
        """Tabulate pad opening [m] against the gripper coordinate (kinematics only)."""
        mj, m = self._mj, self.model
        d = mj.MjData(m)
        lo, hi = self.info.gripper_coordinate_range
        coords = np.linspace(lo, hi, 60)
        widths = []
        for c in coords:
            d.qpos[self._grip_qadr] = self._coupled_gripper_qpos(c)
            mj.mj_kinematics(m, d)
            widths.append(self._width_from(d))
        widths = np.array(widths)
        order = np.argsort(widths)
        self._cal_width = widths[order]
        self._cal_coord = coords[order]
        self.gripper_open_width = float(widths.max())
        self.gripper_closed_width = float(max(widths.min(), 0.0))

    def _width_inputs(self, d):
        """Views into ``d`` of both pad positions and the tool's y axis (closing direction)."""
        pad_a, pad_b = self._pads
        return (
            d.geom_xpos[pad_a],
            d.geom_xpos[pad_b],
            d.xmat[self._tcp, 1::3],
        )  # column 1 of the rotation

    def _width_from(self, d) -> float:
        return self._pad_opening(*self._width_inputs(d))

    def _pad_opening(self, pad_a, pad_b, axis) -> float:
        return float(abs(np.dot(pad_a - pad_b, axis)) - 2 * self.info.pad_half_thickness)

    # ------------------------------------------------------------------ state
    @property
    def time(self) -> float:
        """Simulated time [s] since the last reset."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """Physics timestep [s]."""
        return float(self.model.opt.timestep)

    @property
    def joint_names(self) -> list:
        """Arm then gripper joint names (the names of the robot file and of ``/joint_states``)."""
        return self.info.joint_names

    def arm_joint_positions(self) -> np.ndarray:
        """Arm joint positions [rad], shape (n_arm,), in ``ROBOTS[robot].arm_joint_names``
        order."""
        return self.data.qpos[self._arm_qadr].copy()

    def arm_joint_velocities(self) -> np.ndarray:
        """Arm joint velocities [rad/s], shape (n_arm,)."""
        return self.data.qvel[self._arm_vadr].copy()

    def joint_positions(self, out: np.ndarray | None = None) -> np.ndarray:
        """Arm and gripper joint positions, in :attr:`joint_names` order.

        ``out``, if given, is a float64 array of that length filled in place and returned.
        """
        return _gather(self.data.qpos, self._joint_q, out)

    def joint_velocities(self, out: np.ndarray | None = None) -> np.ndarray:
        """Arm and gripper joint velocities, in :attr:`joint_names` order (``out`` as above)."""
        return _gather(self.data.qvel, self._joint_v, out)

    def joint_efforts(self, out: np.ndarray | None = None) -> np.ndarray:
        """Actuator torques [N m] of the arm joints (gripper joints report 0; ``out`` as above)."""
        if out is None:
            out = np.zeros(len(self.joint_names))
        else:
            out[self._n_arm :] = 0.0
        out[: self._n_arm] = self.data.actuator_force[self._arm_actuators]
        return out

    def gripper_width(self) -> float:
        """Current opening between the finger pads [m]."""
        return max(self._pad_opening(*self._data_width_inputs), 0.0)

    def end_effector_pose(self):
        """Pose of the end-effector frame in the world.

        Returns
        -------
        position : numpy.ndarray
            (3,) [m].
        quaternion_wxyz : numpy.ndarray
            (4,) unit quaternion, scalar first.
        """
        return self.data.xpos[self._tcp].copy(), self.data.xquat[self._tcp].copy()

    def object_poses(self) -> dict:
        """Ground-truth object poses: name -> (position (3,) [m], quaternion wxyz (4,))."""
        out = {}
        for name in self.object_names:
            adr = self._obj_qadr[name]
            q = self.data.qpos[adr : adr + 7]
            out[name] = (q[:3].copy(), q[3:7].copy())
        return out

    def set_arm_command(self, q) -> None:
        """Set the arm's joint position targets [rad], shape (n_arm,).

        Raises
        ------
        ValueError
            If ``q`` has the wrong shape or non-finite values.
        """
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != (self._n_arm,):
            raise ValueError(f"q must have shape ({self._n_arm},), got {q.shape}")
        if not np.isfinite(q).all():
            raise ValueError("q must be finite")
        self.data.ctrl[self._arm_actuators] = q

    def arm_command(self) -> np.ndarray:
        """Current arm position targets [rad]."""
        return self.data.ctrl[self._arm_act].copy()

    def set_gripper_command(self, width: float) -> None:
        """Set the target opening [m]; clipped to [closed, open] width.

        A target narrower than a held object makes the fingers squeeze it with the gripper's
        force limit.
        """
        width = float(width)
        if not np.isfinite(width):
            raise ValueError("width must be finite")
        self._gripper_target = float(
            np.clip(width, self.gripper_closed_width, self.gripper_open_width)
        )
        c = float(np.interp(self._gripper_target, self._cal_width, self._cal_coord))
        self.data.ctrl[self._grip_act] = np.array(self.info.gripper_actuator_sign) * c

    def gripper_command(self) -> float:
        """Current target opening [m]."""
        return self._gripper_target

    def move_object(
        self, name: str, position, quaternion_wxyz=None, duration: float = 0.0
    ) -> None:
        """Teleport an object, or push it along a straight line over ``duration`` [s].

        While pushed, the object follows the line kinematically (whatever it hits is pushed);
        afterwards it is released at rest at the target pose.

        Parameters
        ----------
        name : str
            One of :attr:`object_names`.
        position : array_like
            (3,) target position [m] of the object frame in the world.
        quaternion_wxyz : array_like, optional
            (4,) target orientation, scalar first; default: keep the current one.
        duration : float
            Duration [s] of simulated time; 0 teleports now.

        Raises
        ------
        ValueError
            On an unknown name, bad shapes, or a negative duration.
        """
        if name not in self._obj_qadr:
            raise ValueError(f"name must be one of {self.object_names}, got {name!r}")
        p1 = np.asarray(position, dtype=float).reshape(-1)
        if p1.shape != (3,) or not np.all(np.isfinite(p1)):
            raise ValueError(f"position must be 3 finite numbers, got {p1}")
        p0, q0 = self.object_poses()[name]
        if quaternion_wxyz is None:
            q1 = q0.copy()
        else:
            q1 = np.asarray(quaternion_wxyz, dtype=float).reshape(-1)
            if q1.shape != (4,) or not np.isfinite(q1).all() or np.linalg.norm(q1) < 1e-9:
                raise ValueError(f"quaternion_wxyz must be 4 finite numbers, not all 0, got {q1}")
            q1 = q1 / np.linalg.norm(q1)
        duration = float(duration)
        if not np.isfinite(duration) or duration < 0:
            raise ValueError(f"duration must be >= 0, got {duration}")
        if duration == 0.0:
            self._moves.pop(name, None)
            self._set_object(name, p1, q1, np.zeros(6))
            self._mj.mj_forward(self.model, self.data)
        else:
            self._moves[name] = _Move(self.time, duration, p0, q0, p1, q1)

    def moving_objects(self) -> list:
        """Names of objects being pushed right now."""
        return list(self._moves)

    def show_state(self, joint_positions, object_poses: dict) -> None:
        """Pose the scene without simulating (kinematic replay of a recorded run, for rendering).

        ``joint_positions`` in :attr:`joint_names` order (arm then gripper); ``object_poses``:
        name -> (position (3,) [m], quaternion wxyz (4,)). Velocities become zero.
        """
        q = np.asarray(joint_positions, dtype=float)
        if q.shape != (len(self.joint_names),):
            raise ValueError(
                f"joint_positions needs {len(self.joint_names)} values, got {q.shape}"
            )
        self.data.qpos[self._arm_qadr] = q[: self._n_arm]
        self.data.qpos[self._grip_qadr] = q[self._n_arm :]
        self.data.qvel[:] = 0.0
        for name, (p, quat) in object_poses.items():
            self._set_object(name, p, quat, np.zeros(6))
        self._mj.mj_forward(self.model, self.data)

    def _set_object(self, name, p, q, v):
        adr, vadr = self._obj_qadr[name], self._obj_vadr[name]
        self.data.qpos[adr : adr + 3] = p
        self.data.qpos[adr + 3 : adr + 7] = q
        self.data.qvel[vadr : vadr + 6] = v

    # ------------------------------------------------------------------ run
    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` timesteps."""
        n = int(n)
        if n <= 0:
            return
        mj, m, d = self._mj, self.model, self.data
        if not self._moves:
            mj.mj_step(m, d, nstep=n)
            return
        dt = self.timestep
        for _ in range(n):
            done = []
            for name, move in self._moves.items():
                p, q, finished = move.pose(d.time + dt)
                if finished:
                    self._set_object(name, move.p1, move.q1, np.zeros(6))
                    done.append(name)
                else:
                    v = np.zeros(6)
                    v[:3] = (move.p1 - move.p0) / move.duration
                    self._set_object(name, p, q, v)
            for name in done:
                del self._moves[name]
            mj.mj_step(m, d)

    def run_until(self, t: float) -> None:
        """Step until the simulated time reaches ``t`` [s]."""
        n = int(round((t - self.time) / self.timestep))
        self.step(n)

    def reset(self, object_poses: dict | None = None, arm_configuration=None, seed=None) -> None:
        """Put the scene back to its initial state.

        Parameters
        ----------
        object_poses : dict, optional
            name -> (position (3,), quaternion wxyz (4,)) replacing the initial pose of those
            objects (kept for later resets).
        arm_configuration : array_like, optional
            (n_arm,) arm start configuration [rad] (kept for later resets); default: home.
        seed : int, optional
            Reseed :attr:`rng` (used for the placement jitter).
        """
        mj, m, d = self._mj, self.model, self.data
        if seed is not None:
            self.seed = int(seed)
            self.rng = np.random.default_rng(self.seed)
        if object_poses:
            unknown = sorted(set(object_poses) - set(self._obj_qadr))
            if unknown:
                raise ValueError(f"unknown object(s) {unknown}; known: {self.object_names}")
            for name, (p, q) in object_poses.items():
                p = np.asarray(p, dtype=float).reshape(3)
                q = np.asarray(q, dtype=float).reshape(4)
                self._initial_poses[name] = (p, q / np.linalg.norm(q))
        if arm_configuration is not None:
            q = np.asarray(arm_configuration, dtype=float).reshape(-1)
            if q.shape != self._initial_arm.shape:
                raise ValueError(
                    f"arm_configuration must have shape {self._initial_arm.shape}, got {q.shape}"
                )
            self._initial_arm = q
        mj.mj_resetData(m, d)
        self._moves.clear()
        d.qpos[self._arm_qadr] = self._initial_arm
        d.ctrl[self._arm_act] = self._initial_arm
        open_c = self.info.gripper_coordinate_range[0]
        d.qpos[self._grip_qadr] = self._coupled_gripper_qpos(open_c)
        self.set_gripper_command(self.gripper_open_width)
        for name, (p, q) in self._initial_poses.items():
            p = p.copy()
            if self.position_jitter > 0:
                p[:2] += self.rng.normal(0.0, self.position_jitter, 2)
            self._set_object(name, p, q, np.zeros(6))
        mj.mj_forward(m, d)

    # --------------------------------------------------------------- pictures
    def render(self, width: int = 640, height: int = 480, camera: str = "overview") -> np.ndarray:
        """Render the current state offscreen (set ``MUJOCO_GL=egl`` or ``osmesa`` headless).

        Returns
        -------
        numpy.ndarray
            (height, width, 3) uint8 RGB image.
        """
        mj = self._mj
        if self._renderer is None or (self._renderer.width, self._renderer.height) != (
            width,
            height,
        ):
            if self._renderer is not None:
                self._renderer.close()
            self._renderer = mj.Renderer(self.model, height=height, width=width)
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render().copy()

    def close(self) -> None:
        """Free the renderer, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
