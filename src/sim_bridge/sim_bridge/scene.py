"""The scene of the thesis's experiments: a table, a can and a cup, and one arm.

World frame: the robot's base frame; x points away from the robot over the table, z up.
The table top is the plane z = 0; the robot stands on it at the origin.

Object frames: the centre of the object's base (its bottom face), z along the object's axis.
A can standing on the table has its frame at (x, y, 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["ObjectSpec", "SceneConfig", "CAN", "CUP", "build_scene_spec"]


@dataclass(frozen=True)
class ObjectSpec:
    """Geometry and mass of a scene object.

    Attributes
    ----------
    radius : float
        Outer radius [m].
    height : float
        Height [m].
    mass : float
        Mass [kg].
    friction : float
        Sliding friction coefficient.
    inner_radius : float
        Inner radius [m] of a container (0 for a solid object).
    """

    radius: float
    height: float
    mass: float
    friction: float = 1.0
    inner_radius: float = 0.0


#: A slim 250 ml drink can (full), graspable by the 2F-140 and by the Panda hand (opens to 8 cm).
CAN = ObjectSpec(radius=0.03, height=0.12, mass=0.27, friction=0.5)
#: A wide mug: 10 cm inside, so a can released above it drops in.
CUP = ObjectSpec(radius=0.056, height=0.10, mass=0.35, friction=0.8, inner_radius=0.05)


@dataclass
class SceneConfig:
    """Where things are at the start (a scene description).

    Attributes
    ----------
    can_position : tuple of float
        (x, y) [m] of the can's base centre on the table.
    cup_position : tuple of float
        (x, y) [m] of the cup's base centre on the table.
    can_yaw, cup_yaw : float
        Rotation [rad] about the vertical axis.
    timestep : float
        Physics timestep [s].
    """

    can_position: tuple = (0.45, -0.15)
    cup_position: tuple = (0.40, 0.15)
    can_yaw: float = 0.0
    cup_yaw: float = 0.0
    timestep: float = 0.001
    objects: dict = field(default_factory=lambda: {"can": CAN, "cup": CUP})

    def initial_poses(self) -> dict:
        """Initial object poses: name -> (position (3,) [m], quaternion wxyz (4,))."""
        out = {}
        for name, xy, yaw in (
            ("can", self.can_position, self.can_yaw),
            ("cup", self.cup_position, self.cup_yaw),
        ):
            xy = np.asarray(xy, dtype=float).reshape(-1)
            if xy.shape not in ((2,), (3,)):
                raise ValueError(f"{name}_position must have 2 or 3 entries, got {xy.shape}")
            pos = np.zeros(3)
            pos[: xy.size] = xy
            quat = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
            out[name] = (pos, quat)
        return out


def _add_can(world, spec: ObjectSpec, name: str):
    body = world.add_body(name=name)
    body.add_freejoint(name=f"{name}_joint")
    body.add_geom(
        name=f"{name}_geom",
        type=5,  # mjGEOM_CYLINDER
        size=[spec.radius, spec.height / 2, 0],
        pos=[0, 0, spec.height / 2],
        mass=spec.mass,
        friction=[spec.friction, 0.01, 0.0001],
        condim=4,
        rgba=[0.8, 0.05, 0.05, 1],
        contype=1,
        conaffinity=3,
    )
    return body


def _add_cup(world, spec: ObjectSpec, name: str, n_walls: int = 16):
    body = world.add_body(name=name)
    body.add_freejoint(name=f"{name}_joint")
    thickness = spec.radius - spec.inner_radius
    bottom = 0.01
    wall_volume = 2 * np.pi * (spec.radius + spec.inner_radius) / 2 * thickness * spec.height
    bottom_volume = np.pi * spec.radius**2 * bottom
    density = spec.mass / (wall_volume + bottom_volume)
    common = dict(
        friction=[spec.friction, 0.01, 0.0001],
        rgba=[0.15, 0.3, 0.85, 1],
        contype=1,
        conaffinity=3,
        density=density,
    )
    body.add_geom(
        name=f"{name}_bottom",
        type=5,
        size=[spec.radius, bottom / 2, 0],
        pos=[0, 0, bottom / 2],
        **common,
    )
    r_mid = spec.inner_radius + thickness / 2
    half_width = r_mid * np.tan(np.pi / n_walls) * 1.05
    for i in range(n_walls):
        a = 2 * np.pi * i / n_walls
        body.add_geom(
            name=f"{name}_wall{i}",
            type=6,  # mjGEOM_BOX
            size=[thickness / 2, half_width, (spec.height - bottom) / 2],
            pos=[r_mid * np.cos(a), r_mid * np.sin(a), (spec.height + bottom) / 2],
            quat=[np.cos(a / 2), 0, 0, np.sin(a / 2)],
            **common,
        )
    return body


def build_scene_spec(robot: str, scene: SceneConfig | None = None):
    """Compose the world: floor, table, lights, cameras, the robot at the origin, can and cup.

    Parameters
    ----------
    robot : str
        ``"ur5e"`` or ``"panda"``.
    scene : SceneConfig, optional
        Defaults to ``SceneConfig()``.

    Returns
    -------
    mujoco.MjSpec
    """
    import mujoco

    from .robots import model_path

    scene = scene or SceneConfig()
    spec = mujoco.MjSpec()
    spec.modelname = f"lfd_{robot}"
    spec.option.timestep = scene.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    world = spec.worldbody

    world.add_light(
        name="sun", pos=[0.5, -0.5, 2.0], dir=[-0.2, 0.3, -1.0], diffuse=[0.8, 0.8, 0.8]
    )
    world.add_light(
        name="fill", pos=[-0.5, 1.0, 1.5], dir=[0.3, -0.5, -1.0], diffuse=[0.3, 0.3, 0.3]
    )
    world.add_geom(
        name="floor", type=0, size=[3, 3, 0.1], pos=[0, 0, -0.75], rgba=[0.55, 0.55, 0.5, 1]
    )
    world.add_geom(
        name="table",
        type=6,
        size=[0.6, 0.7, 0.375],
        pos=[0.45, 0.0, -0.375],
        rgba=[0.6, 0.45, 0.3, 1],
        friction=[0.8, 0.01, 0.0001],
        contype=1,
        conaffinity=3,
    )
    world.add_camera(
        name="overview", pos=[1.45, -1.1, 0.85], xyaxes=[0.6, 0.8, 0, -0.3, 0.22, 0.93]
    )
    world.add_camera(name="front", pos=[1.4, 0.0, 0.45], xyaxes=[0, 1, 0, -0.3, 0, 1])

    # The robot comes from the very file Pinocchio loads, so both see the same numbers.
    robot_spec = mujoco.MjSpec.from_file(model_path(robot))
    spec.attach(robot_spec, prefix="robot/", frame=world.add_frame(pos=[0, 0, 0]))

    _add_can(world, scene.objects["can"], "can")
    _add_cup(world, scene.objects["cup"], "cup")
    return spec
