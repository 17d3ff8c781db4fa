"""Kinematic model of the demonstration robot on Pinocchio (thesis section 3.2.2, first step).

:class:`RobotModel` loads a URDF or MJCF file, URDF/MJCF text, or a built-in robot name (through
the registered model provider, :mod:`dmp_lfd.kinematics.robots`) and computes the end-effector pose
of many joint samples at once. The Pinocchio ``model``/``data`` and the end-effector ``frame_id``
stay public so inverse kinematics can reuse the same model.

A description from an untrusted caller (the learning service) is loaded with limits: files only
from allowed directories (links and ``..`` resolved, one message for every path outside them,
existing or not), a size checked before reading, and a joint count and XML depth checked by a
streaming parse before Pinocchio sees the text (its parsers recurse per level and crash on deep
trees; its MJCF parser's memory grows with the cube of the joint count).

Forward kinematics of a serial chain of 1-DoF joints (revolute or prismatic, any axis) is evaluated
for all samples together with numpy: per joint one batched rotation and translation, identical to
``pinocchio.forwardKinematics`` + ``updateFramePlacement`` (a test checks it to 1e-12). Other joint
types fall back to one Pinocchio call per sample.
"""

from __future__ import annotations

import importlib.util
import os
import re
import tempfile
import xml.parsers.expat
from typing import Sequence

import numpy as np

from dmp_core import HAVE_NUMBA, jit
from dmp_lfd.errors import (
    DescriptionNotAllowed,
    DescriptionTooLarge,
    FrameNotFound,
    InvalidRobotDescription,
    UnknownJoint,
)
from dmp_lfd.transforms import quaternion_from_matrix

__all__ = ["RobotModel", "resolve_description", "description_format", "MAX_XML_DEPTH"]

_URDF_SUFFIXES = (".urdf",)
_MJCF_SUFFIXES = (".xml", ".mjcf")

#: XML nesting deeper than this is refused before parsing (the real robots' MJCF files nest about
#: 15 levels; Pinocchio's parsers recurse per level and overflow the stack at a few thousand).
MAX_XML_DEPTH = 256

_ELEMENT_NAME = re.compile(r"[A-Za-z_][\w.:-]*")
_SPACE = re.compile(r"\s*")


def _root_element(text: str) -> str:
    """Name of the first element after an XML declaration and comments, "" if none (linear)."""
    pos = _SPACE.match(text).end()
    while True:
        for opening, closing in (("<?", "?>"), ("<!--", "-->")):
            if text.startswith(opening, pos):
                end = text.find(closing, pos + len(opening))
                if end < 0:
                    return ""
                pos = _SPACE.match(text, end + len(closing)).end()
                break
        else:
            break
    match = _ELEMENT_NAME.match(text, pos + 1) if text.startswith("<", pos) else None
    return match.group(0) if match else ""


def description_format(description: str) -> str | None:
    """``"urdf"`` or ``"mjcf"`` when ``description`` is URDF/MJCF text, None for a name or a path.

    Text is recognised by its markup: it starts with ``<`` and its root element is ``<robot>``
    (URDF) or ``<mujoco>`` (MJCF).

    Raises
    ------
    InvalidRobotDescription
        Markup with another root element, or with a DOCTYPE.
    """
    if not description.lstrip().startswith("<"):
        return None
    root = _root_element(description)
    if root == "robot":
        return "urdf"
    if root == "mujoco":
        return "mjcf"
    raise InvalidRobotDescription(
        description,
        "XML text whose root element is neither <robot> (URDF) nor "
        "<mujoco> (MJCF), or with a DOCTYPE",
    )


class _Refused(Exception):
    """Raised from inside the streaming parse to stop it."""


def _check_structure(
    text: str, fmt: str, max_joints: int, description: str, allow_include: bool
) -> None:
    """Count the joints and the nesting depth of URDF/MJCF ``text`` with expat (streaming,
    O(size)).

    URDF joints are the ``<joint>`` children of ``<robot>`` (not those inside ``<transmission>``);
    MJCF joints every ``<joint>`` and ``<freejoint>`` outside ``<default>``.

    Raises
    ------
    DescriptionTooLarge
        More than ``max_joints`` joints.
    InvalidRobotDescription
        Not well-formed, a DTD, nesting deeper than :data:`MAX_XML_DEPTH`, or an MJCF
        ``<include>`` when not ``allow_include`` (text must not make the node read files).
    """
    parser = xml.parsers.expat.ParserCreate()
    stack: list[str] = []
    joints = 0
    in_default = 0

    def start(name, _attrs):
        nonlocal joints, in_default
        stack.append(name)
        if len(stack) > MAX_XML_DEPTH:
            raise _Refused(f"XML nested deeper than {MAX_XML_DEPTH} levels")
        if fmt == "urdf":
            joints += name == "joint" and len(stack) == 2
        else:
            in_default += name == "default"
            joints += name in ("joint", "freejoint") and not in_default
            if name == "include" and not allow_include:
                raise _Refused("MJCF text may not <include> files")
        if joints > max_joints:
            raise DescriptionTooLarge(
                "the model", joints, "max_description_joints", max_joints, "joints or more"
            )

    def end(name):
        nonlocal in_default
        in_default -= name == "default" and fmt == "mjcf"
        stack.pop()

    def doctype(*_args):
        raise _Refused("a DTD is not accepted")

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = doctype
    try:
        parser.Parse(text, True)
    except _Refused as exc:
        raise InvalidRobotDescription(description, str(exc)) from None
    except xml.parsers.expat.ExpatError as exc:
        raise InvalidRobotDescription(description, f"not well-formed XML ({exc})") from None


def _check_text_size(text: str, max_size: int) -> None:
    size = len(text.encode("utf-8")) if len(text) <= max_size else len(text)
    if size > max_size:
        raise DescriptionTooLarge(
            "the text",
            size,
            "max_description_size",
            max_size,
            "bytes or more" if len(text) > max_size else "bytes",
        )


def _file_under(path: str, directories: Sequence[str], description: str) -> str:
    """The real path of ``path`` if it is a file under one of ``directories``.

    A relative path is looked up in each directory in turn. Links and ``..`` are resolved first,
    so neither leads out.

    Raises
    ------
    DescriptionNotAllowed
        Outside every directory: the same message whether the path exists or not.
    InvalidRobotDescription
        Under a directory, but not a regular file there.
    """
    roots = [os.path.realpath(os.path.expanduser(d)) for d in directories if d]
    candidates = [path] if os.path.isabs(path) else [os.path.join(r, path) for r in roots]
    inside = False
    for candidate in candidates:
        real = os.path.realpath(candidate)
        if not any(os.path.commonpath([real, root]) == root for root in roots):
            continue
        inside = True
        if os.path.isfile(real):  # regular files only: no FIFO or device to block on
            return real
    if inside:
        raise InvalidRobotDescription(description, f"no such file under model_directories {roots}")
    raise DescriptionNotAllowed(roots)


def _resolve(description: str, allowed_directories: Sequence[str] | None) -> tuple[str, bool]:
    """``(absolute file path, True when the description was a path and not a robot name)``."""
    if not description:
        raise InvalidRobotDescription(
            description, "empty (needed when end_effector_poses is empty)"
        )
    path = os.path.expanduser(description)
    if os.path.sep in description or path.lower().endswith(_URDF_SUFFIXES + _MJCF_SUFFIXES):
        if allowed_directories is not None:
            return _file_under(path, allowed_directories, description), True
        if not os.path.isfile(path):
            raise InvalidRobotDescription(description, "no such file")
        return os.path.abspath(path), True
    from dmp_lfd.kinematics.robots import ROBOTS, builtin_model_path

    reason = "not a file and not a known robot name"
    try:
        path = builtin_model_path(description)
    except (KeyError, ValueError, FileNotFoundError) as exc:
        path, reason = None, f"unknown robot name ({exc}); known: {sorted(ROBOTS)}"
    if path is not None:
        return os.path.abspath(path), False
    spec = importlib.util.find_spec("robosuite")
    if spec is not None and spec.submodule_search_locations:
        asset = os.path.join(
            spec.submodule_search_locations[0],
            "models",
            "assets",
            "robots",
            description,
            "robot.xml",
        )
        if os.path.isfile(asset):
            return asset, False
    raise InvalidRobotDescription(description, reason)


def resolve_description(description: str, allowed_directories: Sequence[str] | None = None) -> str:
    """File path of a robot description given as a path or a built-in robot name.

    Parameters
    ----------
    description : str
        A URDF (``.urdf``) or MJCF (``.xml``, ``.mjcf``) file path, or a robot name that
        registered robot-model provider knows
        (:func:`dmp_lfd.kinematics.robots.builtin_model_path`: ``"ur5e"``, ``"panda"`` with
        sim_bridge installed). Without a provider, robosuite's ``robots/<name>/robot.xml`` asset is
        used when installed.
    allowed_directories : sequence of str, optional
        When given, a path must lead (links and ``..`` resolved) to a file under one of these; a
        relative path is looked up in each. None (the default) accepts any existing file, for
        trusted callers (the controller and execution nodes' own parameters, the command line).

    Returns
    -------
    str
        Absolute path of an existing file.

    Raises
    ------
    InvalidRobotDescription
        Empty, a missing file, or an unknown name.
    DescriptionNotAllowed
        A path outside ``allowed_directories`` (the same message whether it exists or not).
    """
    return _resolve(description, allowed_directories)[0]


class RobotModel:
    """A robot's kinematics and one end-effector frame.

    Attributes
    ----------
    model, data : pinocchio.Model, pinocchio.Data
        The loaded model and a data buffer for it.
    frame_id : int
        Pinocchio frame index of the end effector.
    end_effector_frame : str
        Its name.
    joint_names : list of str
        The model's 1-DoF joints in configuration order (what ``joint_names`` may contain).
    description_path : str
        The file the model was loaded from.
    """

    def __init__(self, model, end_effector_frame: str, description_path: str = ""):
        import pinocchio as pin

        self._pin = pin
        self.model = model
        self.data = model.createData()
        self.description_path = description_path
        self.end_effector_frame = end_effector_frame
        frames = [f.name for f in model.frames]
        if end_effector_frame not in frames:
            raise FrameNotFound(end_effector_frame, frames)
        self.frame_id = int(model.getFrameId(end_effector_frame))
        self.joint_names = [
            model.names[j] for j in range(1, model.njoints) if model.joints[j].nq == 1
        ]
        self._q_index = {
            model.names[j]: model.joints[j].idx_q
            for j in range(1, model.njoints)
            if model.joints[j].nq == 1
        }
        self._chain = self._build_chain()

    @classmethod
    def from_description(
        cls,
        description: str,
        end_effector_frame: str,
        allowed_directories: Sequence[str] | None = None,
        max_size: int | None = None,
        max_joints: int | None = None,
    ) -> "RobotModel":
        """Load a built-in robot name, URDF/MJCF text, or a URDF/MJCF file.

        Parameters
        ----------
        description : str
            A robot name or a file path (see :func:`resolve_description`), or URDF/MJCF text
            (see :func:`description_format`).
        end_effector_frame : str
        allowed_directories : sequence of str, optional
            Directories a file must be under; None (default) accepts any path.
        max_size : int, optional
            Largest text or file accepted [bytes]; a file's size is checked before it is read.
        max_joints : int, optional
            Most joints the text or file may declare, counted before Pinocchio parses it.

        The limits apply to text and files, not to built-in robot names. Without them (the
        defaults) any file is loaded as it is, as trusted callers need.

        Raises
        ------
        InvalidRobotDescription
            The description cannot be found or parsed.
        DescriptionNotAllowed
            A path outside ``allowed_directories``.
        DescriptionTooLarge
            Above ``max_size`` or ``max_joints``.
        FrameNotFound
            ``end_effector_frame`` is not a frame (link, body or site) of the model; the message
            lists the frames.
        """
        import pinocchio as pin

        if max_size is not None:
            _check_text_size(description, max_size)
        fmt = description_format(description)
        if fmt is not None:
            if max_joints is not None:
                _check_structure(description, fmt, max_joints, description, allow_include=False)
            return cls(_model_from_text(pin, description, fmt), end_effector_frame, "")
        path, is_file = _resolve(description, allowed_directories)
        limited = is_file and (max_size is not None or max_joints is not None)
        fmt = "urdf" if path.lower().endswith(_URDF_SUFFIXES) else "mjcf"
        if limited:
            text = _read_limited(path, max_size, description)
            if max_joints is not None:
                _check_structure(text, fmt, max_joints, description, allow_include=True)
        try:
            if fmt == "urdf":
                # The checked text itself, so the file cannot change between check and parse.
                model = pin.buildModelFromXML(text) if limited else pin.buildModelFromUrdf(path)
            else:
                model = pin.buildModelFromMJCF(path)
        except Exception as exc:  # pinocchio raises plain ValueError/RuntimeError on parse errors
            raise InvalidRobotDescription(description, f"cannot be loaded: {exc}") from exc
        return cls(model, end_effector_frame, path)

    def configuration_indices(self, joint_names: Sequence[str]) -> np.ndarray:
        """Indices into the configuration vector of ``joint_names``.

        Raises
        ------
        UnknownJoint
            Some names are not 1-DoF joints of the model; the message lists the valid ones.
        """
        unknown = [n for n in joint_names if n not in self._q_index]
        if unknown:
            raise UnknownJoint(unknown, self.joint_names)
        return np.array([self._q_index[n] for n in joint_names], dtype=int)

    def full_configurations(self, joint_names: Sequence[str], q: np.ndarray) -> np.ndarray:
        """Model configurations (n, nq): given joints set, the others at the neutral
        configuration."""
        q = np.asarray(q, dtype=float)
        if q.ndim != 2 or q.shape[1] != len(joint_names):
            raise ValueError(f"q must have shape (n, {len(joint_names)}), got {q.shape}")
        idx = self.configuration_indices(joint_names)
        full = np.tile(self._pin.neutral(self.model), (q.shape[0], 1))
        full[:, idx] = q
        return full

    def forward_kinematics(
        self, joint_names: Sequence[str], q: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """End-effector poses of joint samples.

        Parameters
        ----------
        joint_names : sequence of str, length nj
            Names of the columns of ``q``. Model joints not listed stay at the neutral position.
        q : ndarray, shape (n, nj)
            Joint positions [rad for revolute, m for prismatic joints].

        Returns
        -------
        positions : ndarray, shape (n, 3)
            End-effector frame origin in the model's base frame [m].
        quaternions : ndarray, shape (n, 4)
            End-effector orientation, unit quaternions **wxyz**, w >= 0.

        Raises
        ------
        UnknownJoint
            A name that is not a joint of the model.
        """
        full = self.full_configurations(joint_names, q)
        if self._chain is None:
            rot, pos = self._pinocchio_fk(full)
            return pos, quaternion_from_matrix(rot)
        if _chain_fk_kernel is not None:
            return _chain_fk_kernel(full, *self._chain_arrays)
        rot, pos = self._chain_fk(full)
        return pos, quaternion_from_matrix(rot)

    # -- internals -----------------------------------------------------------------------------

    def _build_chain(self):
        """Joints from the root to the end-effector frame as (idx_q, placement R, p, kind,
        axis)."""
        pin = self._pin
        model = self.model
        frame = model.frames[self.frame_id]
        joints = []
        j = frame.parentJoint
        while j > 0:
            joints.append(j)
            j = model.parents[j]
        chain = []
        for j in reversed(joints):
            jm = model.joints[j]
            name = jm.shortname()
            kind, axis = None, None
            if name in ("JointModelRX", "JointModelRY", "JointModelRZ"):
                kind, axis = "R", np.eye(3)["XYZ".index(name[-1])]
            elif name in ("JointModelPX", "JointModelPY", "JointModelPZ"):
                kind, axis = "P", np.eye(3)["XYZ".index(name[-1])]
            elif name == "JointModelRevoluteUnaligned":
                kind, axis = "R", np.asarray(jm.extract().axis, dtype=float)
            elif name == "JointModelPrismaticUnaligned":
                kind, axis = "P", np.asarray(jm.extract().axis, dtype=float)
            else:
                return None
            placement = model.jointPlacements[j]
            chain.append(
                (
                    jm.idx_q,
                    placement.rotation.copy(),
                    placement.translation.copy(),
                    kind,
                    axis / np.linalg.norm(axis),
                )
            )
        fp = frame.placement
        self._frame_rot = fp.rotation.copy()
        self._frame_pos = fp.translation.copy()
        del pin
        self._chain_arrays = (
            np.array([c[0] for c in chain], dtype=np.int64),
            np.array([c[1] for c in chain], dtype=float).reshape(-1, 3, 3),
            np.array([c[2] for c in chain], dtype=float).reshape(-1, 3),
            np.array([c[3] == "P" for c in chain], dtype=np.bool_),
            np.array([c[4] for c in chain], dtype=float).reshape(-1, 3),
            self._frame_rot,
            self._frame_pos,
        )
        return chain

    def _chain_fk(self, full: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = full.shape[0]
        # rot is kept as (n, 3, 3); products with constant matrices go through one (3n, 3) BLAS
        # call.
        rot = np.broadcast_to(np.eye(3), (n, 3, 3)).copy()
        pos = np.zeros((n, 3))
        for idx_q, r_pl, p_pl, kind, axis in self._chain:
            pos += (rot.reshape(-1, 3) @ p_pl).reshape(n, 3)
            rot = (rot.reshape(-1, 3) @ r_pl).reshape(n, 3, 3)
            qj = full[:, idx_q]
            if kind == "R":
                rot = _rotate_columns(rot, axis, qj)
            else:
                pos += (rot.reshape(-1, 3) @ axis).reshape(n, 3) * qj[:, None]
        pos += (rot.reshape(-1, 3) @ self._frame_pos).reshape(n, 3)
        rot = (rot.reshape(-1, 3) @ self._frame_rot).reshape(n, 3, 3)
        return rot, pos

    def _pinocchio_fk(self, full: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        pin = self._pin
        n = full.shape[0]
        rot = np.empty((n, 3, 3))
        pos = np.empty((n, 3))
        for i in range(n):
            pin.forwardKinematics(self.model, self.data, full[i])
            placement = pin.updateFramePlacement(self.model, self.data, self.frame_id)
            rot[i] = placement.rotation
            pos[i] = placement.translation
        return rot, pos


def _read_limited(path: str, max_size: int | None, description: str) -> str:
    """The text of ``path``, its size checked with ``os.stat`` before reading (and while
    reading)."""
    try:
        size = os.stat(path).st_size
        if max_size is not None and size > max_size:
            raise DescriptionTooLarge("the file", size, "max_description_size", max_size, "bytes")
        with open(path, "rb") as handle:
            data = handle.read(max_size + 1 if max_size is not None else -1)
    except OSError as exc:
        raise InvalidRobotDescription(description, f"cannot be read: {exc.strerror}") from None
    if max_size is not None and len(data) > max_size:  # grew since, or st_size 0 (a device)
        raise DescriptionTooLarge(
            "the file", len(data), "max_description_size", max_size, "bytes or more"
        )
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InvalidRobotDescription(description, f"not UTF-8 text ({exc})") from None


def _model_from_text(pin, text: str, fmt: str):
    """A Pinocchio model from URDF or MJCF text (Pinocchio reads MJCF from files only)."""
    try:
        if fmt == "urdf":
            return pin.buildModelFromXML(text)
        handle = tempfile.NamedTemporaryFile("w", suffix=".xml", encoding="utf-8", delete=False)
        try:
            with handle:
                handle.write(text)
            return pin.buildModelFromMJCF(handle.name)
        finally:
            os.unlink(handle.name)
    except Exception as exc:  # pinocchio raises plain ValueError/RuntimeError on parse errors
        raise InvalidRobotDescription(text, f"cannot be loaded: {exc}") from exc


def _rotate_columns(rot: np.ndarray, axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """``rot @ R(axis, angle)`` for stacks rot (n, 3, 3), a fixed unit axis and angles (n,) [rad].

    Axis-aligned joints (the usual case) only mix two columns; any other axis uses Rodrigues'
    formula ``R = I + sin(a) K + (1 - cos(a)) K^2`` with constant ``K``.
    """
    c = np.cos(angles)[:, None]
    s = np.sin(angles)[:, None]
    aligned = np.flatnonzero(np.abs(axis) > 1.0 - 1e-15)
    if aligned.size == 1:
        k = int(aligned[0])
        i, j = (k + 1) % 3, (k + 2) % 3
        sign = np.sign(axis[k])
        out = rot.copy()
        ci, cj = rot[:, :, i], rot[:, :, j]
        out[:, :, i] = c * ci + sign * s * cj
        out[:, :, j] = -sign * s * ci + c * cj
        return out
    n = rot.shape[0]
    x, y, z = axis
    kmat = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    rk = (rot.reshape(-1, 3) @ kmat).reshape(n, 3, 3)
    rkk = (rot.reshape(-1, 3) @ (kmat @ kmat)).reshape(n, 3, 3)
    return rot + s[:, :, None] * rk + (1.0 - c)[:, :, None] * rkk


@jit
def _matrix_rows(m):
    """The 3x3 array ``m`` as a row-major 9-tuple of scalars (the kernel's matrix form)."""
    return (m[0, 0], m[0, 1], m[0, 2], m[1, 0], m[1, 1], m[1, 2], m[2, 0], m[2, 1], m[2, 2])


@jit
def _matrix_product(a, b):
    """``a @ b`` of 3x3 matrices given and returned as row-major 9-tuples."""
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = a
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = b
    return (
        a00 * b00 + a01 * b10 + a02 * b20,
        a00 * b01 + a01 * b11 + a02 * b21,
        a00 * b02 + a01 * b12 + a02 * b22,
        a10 * b00 + a11 * b10 + a12 * b20,
        a10 * b01 + a11 * b11 + a12 * b21,
        a10 * b02 + a11 * b12 + a12 * b22,
        a20 * b00 + a21 * b10 + a22 * b20,
        a20 * b01 + a21 * b11 + a22 * b21,
        a20 * b02 + a21 * b12 + a22 * b22,
    )


@jit
def _matrix_vector(a, x, y, z):
    """``a @ (x, y, z)`` for a 3x3 matrix ``a`` given as a row-major 9-tuple."""
    return (
        a[0] * x + a[1] * y + a[2] * z,
        a[3] * x + a[4] * y + a[5] * z,
        a[6] * x + a[7] * y + a[8] * z,
    )


@jit
def _axis_rotation(ax, ay, az, angle):
    """Rotation by ``angle`` [rad] about the unit axis ``(ax, ay, az)`` as a row-major 9-tuple.

    Rodrigues' formula ``R = c I + (1 - c) a a^T + s [a]_x`` with ``c, s = cos, sin(angle)``.
    """
    c = np.cos(angle)
    s = np.sin(angle)
    v = 1.0 - c
    return (
        c + ax * ax * v,
        ax * ay * v - az * s,
        ax * az * v + ay * s,
        ay * ax * v + az * s,
        c + ay * ay * v,
        ay * az * v - ax * s,
        az * ax * v - ay * s,
        az * ay * v + ax * s,
        c + az * az * v,
    )


@jit
def _quaternion_from_rows(m):
    """Unit quaternion ``(w, x, y, z)``, w >= 0, of a rotation given as a row-major 9-tuple.

    Shepperd's method, as :func:`dmp_lfd.transforms.quaternion_from_matrix`.
    """
    t00, t01, t02, t10, t11, t12, t20, t21, t22 = m
    tr = t00 + t11 + t22
    if tr >= t00 and tr >= t11 and tr >= t22:
        s4 = 2.0 * np.sqrt(1.0 + tr)
        w, x, y, z = 0.25 * s4, (t21 - t12) / s4, (t02 - t20) / s4, (t10 - t01) / s4
    elif t00 >= t11 and t00 >= t22:
        s4 = 2.0 * np.sqrt(1.0 + t00 - t11 - t22)
        w, x, y, z = (t21 - t12) / s4, 0.25 * s4, (t01 + t10) / s4, (t02 + t20) / s4
    elif t11 >= t22:
        s4 = 2.0 * np.sqrt(1.0 - t00 + t11 - t22)
        w, x, y, z = (t02 - t20) / s4, (t01 + t10) / s4, 0.25 * s4, (t12 + t21) / s4
    else:
        s4 = 2.0 * np.sqrt(1.0 - t00 - t11 + t22)
        w, x, y, z = (t10 - t01) / s4, (t02 + t20) / s4, (t12 + t21) / s4, 0.25 * s4
    norm = np.sqrt(w * w + x * x + y * y + z * z)
    if w < 0.0:
        norm = -norm
    return w / norm, x / norm, y / norm, z / norm


def _chain_fk_python(full, idx_q, r_pl, p_pl, prismatic, axes, r_frame, p_frame):
    """Per-sample serial-chain FK straight to (positions (n, 3), quaternions wxyz (n, 4)).

    Compiled with numba when available; written as scalar loops, with each rotation a 9-tuple of
    scalars through the small compiled helpers above, for that reason. Same math as
    :meth:`RobotModel._chain_fk` and :func:`quaternion_from_matrix`.
    """
    n = full.shape[0]
    nj = idx_q.shape[0]
    pos_out = np.empty((n, 3))
    quat_out = np.empty((n, 4))
    for i in range(n):
        r = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
        px, py, pz = 0.0, 0.0, 0.0
        for j in range(nj):
            dx, dy, dz = _matrix_vector(r, p_pl[j, 0], p_pl[j, 1], p_pl[j, 2])
            px += dx
            py += dy
            pz += dz
            r = _matrix_product(r, _matrix_rows(r_pl[j]))
            qj = full[i, idx_q[j]]
            ax, ay, az = axes[j, 0], axes[j, 1], axes[j, 2]
            if prismatic[j]:
                dx, dy, dz = _matrix_vector(r, ax, ay, az)
                px += dx * qj
                py += dy * qj
                pz += dz * qj
            else:
                r = _matrix_product(r, _axis_rotation(ax, ay, az, qj))
        a0, a1, a2 = p_frame[0], p_frame[1], p_frame[2]
        pos_out[i, 0] = px + r[0] * a0 + r[1] * a1 + r[2] * a2
        pos_out[i, 1] = py + r[3] * a0 + r[4] * a1 + r[5] * a2
        pos_out[i, 2] = pz + r[6] * a0 + r[7] * a1 + r[8] * a2
        w, x, y, z = _quaternion_from_rows(_matrix_product(r, _matrix_rows(r_frame)))
        quat_out[i, 0] = w
        quat_out[i, 1] = x
        quat_out[i, 2] = y
        quat_out[i, 3] = z
    return pos_out, quat_out


# Without numba (or with DMP_CORE_DISABLE_JIT=1) the batched numpy path below runs instead.
_chain_fk_kernel = jit(_chain_fk_python) if HAVE_NUMBA else None


def warm_up() -> None:
    """Load (or compile) the FK kernel now, so the first real call is fast."""
    if _chain_fk_kernel is not None:
        _chain_fk_kernel(
            np.zeros((1, 1)),
            np.zeros(1, dtype=np.int64),
            np.eye(3)[None],
            np.zeros((1, 3)),
            np.zeros(1, dtype=np.bool_),
            np.array([[0.0, 0.0, 1.0]]),
            np.eye(3),
            np.zeros(3),
        )
