"""The scene of the experiments: a table, the task's objects, and one arm.

World frame: the robot's base frame; x points away from the robot over the table, z up.
The table top is the plane z = 0; the robot stands on it at the origin.

Object frames: the centre of the object's base (its bottom face), z along the object's axis; a
box's x along its long side. An object standing on the table has its frame at (x, y, 0).

Objects: :class:`ObjectSpec` is a cylinder (a can) or a cup (a hollow cylinder), symmetric about
its axis; :class:`BoxSpec` is a solid block or, with walls, an open box or a tray, which looks the
same turned half a turn about its axis, but not turned by less.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "ObjectSpec",
    "BoxSpec",
    "SceneConfig",
    "CAN",
    "CUP",
    "THESIS_OBJECTS",
    "BLOCK",
    "BASE_BLOCK",
    "BAR",
    "BOX",
    "TRAY",
    "build_scene_spec",
    "yaw_quaternion",
]


@dataclass(frozen=True, kw_only=True)
class _Body:
    """What every scene object has besides its shape.

    Attributes
    ----------
    height : float
        Height [m].
    mass : float
        Mass [kg].
    friction : float
        Sliding friction coefficient.
    rgba : tuple of float
        Colour.
    """

    height: float
    mass: float
    friction: float = 1.0
    rgba: tuple = (0.8, 0.05, 0.05, 1.0)

    #: Symmetric about its axis: its tracked orientation says nothing (a can, a cup).
    symmetric = False
    #: Looks the same turned half a turn about its axis (round objects and boxes do).
    half_turn_symmetric = True


@dataclass(frozen=True, kw_only=True)
class ObjectSpec(_Body):
    """A cylinder (``inner_radius`` 0) or a cup, symmetric about its axis: its tracked orientation
    says nothing. Besides ``height``, ``mass``, ``friction`` and ``rgba``:

    Attributes
    ----------
    radius : float
        Outer radius [m].
    inner_radius : float
        Inner radius [m] of a container (0 for a solid object).
    """

    radius: float
    inner_radius: float = 0.0

    symmetric = True

    @property
    def footprint(self) -> float:
        """Its radius [m]: the circle about its axis that holds its base."""
        return self.radius


@dataclass(frozen=True, kw_only=True)
class BoxSpec(_Body):
    """A box: a solid block (``wall`` 0), or an open box or tray; it looks the same turned half a
    turn about its axis. Besides ``height``, ``mass``, ``friction`` and ``rgba``:

    Attributes
    ----------
    length, width : float
        Outer size [m] along the object's x (the long side) and y.
    wall : float
        Thickness [m] of the walls and the bottom of an open box; 0 for a solid block.
    """

    length: float
    width: float
    wall: float = 0.0

    symmetric = False

    @property
    def footprint(self) -> float:
        """Half the diagonal [m] of its base: the smallest circle about its axis that holds it."""
        return float(np.hypot(self.length, self.width) / 2)

    @property
    def inner_half_size(self) -> np.ndarray:
        """Half the inside length and width [m] of an open box (the outside of a block)."""
        return np.array([self.length, self.width]) / 2 - self.wall


#: Colours (rgba) of the objects; red is the default.
BLUE, GREEN = (0.15, 0.3, 0.85, 1), (0.1, 0.6, 0.2, 1)
BROWN, GREY = (0.55, 0.4, 0.25, 1), (0.3, 0.3, 0.35, 1)
#: A slim 250 ml drink can (full), graspable by the 2F-140 and by the Panda hand (opens to 8 cm).
CAN = ObjectSpec(radius=0.03, height=0.12, mass=0.27, friction=0.5)
#: A wide mug: 10 cm inside, so a can released above it drops in.
CUP = ObjectSpec(radius=0.056, height=0.10, mass=0.35, friction=0.8, inner_radius=0.05, rgba=BLUE)
#: The objects of the thesis's two experiments.
THESIS_OBJECTS = {"can": CAN, "cup": CUP}
#: A 6 x 4 x 6 cm wooden brick, grasped across its 4 cm: the upper one of the stacking task, tall
#: enough that the 2F-140's pads (6.6 cm long) end above its base when it is grasped 2 cm below
#: its top, so they do not reach over the lower brick.
BLOCK = BoxSpec(length=0.06, width=0.04, height=0.06, mass=0.1, friction=0.9)
#: The lower brick of the stack, 6 x 4 x 4 cm, blue.
BASE_BLOCK = BoxSpec(length=0.06, width=0.04, height=0.04, mass=0.07, friction=0.9, rgba=BLUE)
#: A 15 x 4 x 4 cm bar: 4 cm across fits both grippers, 15 cm fits neither (the Panda hand opens
#: to 8 cm, the 2F-140 to 14 cm), so it is grasped across its narrow side only.
BAR = BoxSpec(length=0.15, width=0.04, height=0.04, mass=0.12, friction=0.9, rgba=GREEN)
#: An open box, 18.4 x 11.4 cm inside and 8 cm high: a can fits anywhere inside.
BOX = BoxSpec(length=0.2, width=0.13, height=0.08, mass=0.3, friction=0.8, wall=0.008, rgba=BROWN)
#: A tray, 19 x 13 cm inside with a 2 cm rim: the bar fits inside along its length only.
TRAY = BoxSpec(length=0.2, width=0.14, height=0.02, mass=0.25, friction=0.8, wall=0.005, rgba=GREY)


def yaw_quaternion(yaw: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation by ``yaw`` [rad] about the world z axis."""
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


@dataclass
class SceneConfig:
    """Which objects stand where at the start (a scene description).

    Attributes
    ----------
    objects : dict
        name -> :class:`ObjectSpec` or :class:`BoxSpec`; default: the can and the cup.
    placements : dict
        name -> (x, y) or (x, y, yaw): the base centre [m] on the table and the rotation [rad]
        about the vertical axis; every object needs one.
    timestep : float
        Physics timestep [s].
    """

    objects: dict = field(default_factory=lambda: dict(THESIS_OBJECTS))
    placements: dict = field(
        default_factory=lambda: {"can": (0.45, -0.15, 0.0), "cup": (0.40, 0.15, 0.0)}
    )
    timestep: float = 0.001

    def initial_poses(self) -> dict:
        """Initial object poses: name -> (position (3,) [m], quaternion wxyz (4,)).

        Raises
        ------
        ValueError
            An object without a placement, or a placement without 2 or 3 numbers.
        """
        out = {}
        for name in self.objects:
            if name not in self.placements:
                raise ValueError(
                    f"object {name!r} has no placement; placed: {list(self.placements)}"
                )
            value = np.asarray(self.placements[name], dtype=float).reshape(-1)
            if value.shape not in ((2,), (3,)) or not np.isfinite(value).all():
                raise ValueError(f"the placement of {name!r} must be (x, y[, yaw]), got {value}")
            yaw = value[2] if value.size == 3 else 0.0
            out[name] = (np.r_[value[:2], 0.0], yaw_quaternion(yaw))
        return out


def _surface(spec) -> dict:
    """Geom attributes of an object's surface: its friction (sliding; torsional and rolling
    small), its colour, and contacts with the table, the robot and the other objects."""
    return dict(
        friction=[spec.friction, 0.01, 0.0001], rgba=list(spec.rgba), contype=1, conaffinity=3
    )


def _add_cylinder(world, spec: ObjectSpec, name: str):
    body = world.add_body(name=name)
    body.add_freejoint(name=f"{name}_joint")
    body.add_geom(
        name=f"{name}_geom",
        type=5,  # mjGEOM_CYLINDER
        size=[spec.radius, spec.height / 2, 0],
        pos=[0, 0, spec.height / 2],
        mass=spec.mass,
        condim=4,
        **_surface(spec),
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
    common = dict(density=density, **_surface(spec))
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


def _add_box(world, spec: BoxSpec, name: str):
    """A block, or an open box (bottom and four walls of thickness ``wall``) of uniform density."""
    body = world.add_body(name=name)
    body.add_freejoint(name=f"{name}_joint")
    half = np.array([spec.length, spec.width, spec.height]) / 2
    if spec.wall <= 0.0:
        parts = [(half, np.array([0.0, 0.0, half[2]]))]
    else:
        w = spec.wall / 2
        wall_half_height = half[2] - w
        wall_z = spec.wall + wall_half_height
        parts = [
            (np.array([half[0], half[1], w]), np.array([0.0, 0.0, w])),
            (np.array([w, half[1], wall_half_height]), np.array([half[0] - w, 0.0, wall_z])),
            (np.array([w, half[1], wall_half_height]), np.array([w - half[0], 0.0, wall_z])),
            (
                np.array([half[0] - 2 * w, w, wall_half_height]),
                np.array([0.0, half[1] - w, wall_z]),
            ),
            (
                np.array([half[0] - 2 * w, w, wall_half_height]),
                np.array([0.0, w - half[1], wall_z]),
            ),
        ]
    volume = sum(8 * np.prod(size) for size, _ in parts)
    for i, (size, pos) in enumerate(parts):
        body.add_geom(
            name=f"{name}_geom{i}",
            type=6,  # mjGEOM_BOX
            size=list(size),
            pos=list(pos),
            density=spec.mass / volume,
            condim=4,
            **_surface(spec),
        )
    return body


def _add_object(world, spec, name: str):
    if isinstance(spec, BoxSpec):
        return _add_box(world, spec, name)
    if spec.inner_radius > 0.0:
        return _add_cup(world, spec, name)
    return _add_cylinder(world, spec, name)


def build_scene_spec(robot: str, scene: SceneConfig | None = None):
    """Compose the world: floor, table, lights, cameras, the robot at the origin, the objects.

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

    for name, object_spec in scene.objects.items():
        _add_object(world, object_spec, name)
    return spec
