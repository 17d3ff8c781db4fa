"""Parameters of the segmentation (thesis Table 4.1) and of the DMPs, with units, ranges and
defaults.

Durations are in seconds and velocities per second, so any sampling rate works; the thesis assumed
1 kHz and gave thresholds per 1 ms sample. Each field declares its default and range
(:func:`dmp_lfd.settings.setting`) and takes its description and unit from its class docstring's
``Attributes`` entry: the single source ``learn_node`` declares its ROS parameters from and
``learn_cli`` builds its options from.

Defaults, and where they differ from Table 4.1
----------------------------------------------
- ``gripper_change_threshold`` 0.01 m/s. The thesis value is 5e-5 *rad* per 1 ms sample: a Katana
  finger-joint angle, not a width. Read as 0.05 m/s of the width it would miss a parallel gripper
  closing on a 66 mm can (the fingers travel 1 to 2 cm at a few cm/s). 0.01 m/s is still 10x the
  smoothed velocity noise of a 0.1 mm width sensor (Gaussian sigma 50 ms).
- ``gripper_change_min_duration`` 0.1 s (thesis 1.0 s). The Katana gripper moved for seconds;
  a Franka hand or Robotiq gripper closes in 0.2 to 0.8 s, so a 1 s minimum rejects every real
  grasp. Noise is rejected by the band, not by this minimum.
- ``roll_angle_change_min_duration`` 0.5 s (thesis 1.0 s). A quick 90 degree pour in 1 s spends
  about 0.8 s above 0.2 rad/s; 0.5 s keeps it and still rejects short wobbles of a held object.
- All others are the thesis values: ``min_segment_duration`` 1.0 s,
  ``gripper_change_distance_duration`` 1.5 s, ``roll_angle_change_distance_duration`` 1.0 s,
  ``roll_angle_change_threshold`` 2e-4 rad/ms = 0.2 rad/s, ``object_distance_threshold`` 0.13 m.
- ``smoothing_sigma`` 0.05 s: the thesis does not give its Gaussian's width.
- ``put_back_reference`` True (not in the thesis, whose rule is ``False``): a release may refer to
  the place the released object was grasped from (see
  :func:`dmp_lfd.learning.segmentation.assign_reference_objects`). Putting a can back where it
  stood then does not follow the cup it was poured into when someone moves the cup.
- ``put_back_radius`` 0.05 m (not in the thesis): how close to its grasp place a released object
  must be set down to count as put back; the teacher's pouring put-backs land 0.9-1.4 cm from it
  (seeds 0-7), its coke-in-cup put-downs next to the cup 12-21 cm away (seeds 0-11).
- ``rotation_end_events`` True (not in the thesis, whose rotation events mark only where a roll
  starts): a roll also ends a segment where it stops. After a pour, the roll back then has its
  own segment, its goal in the poured-into cup's frame, and the motion on to another object starts
  upright. Learned together with the carry to a turned tray (task kind ``sequence``), the roll
  back overshot upright by about 30 degrees on the way (see :mod:`dmp_lfd.learning.segmentation`).

Limits of one learning request
------------------------------
:class:`LearningLimits` bounds what one request may cost and carries the bounds to
:func:`dmp_lfd.learning.demonstration.validate_demonstration` and the robot model loader, which
refuse a request outside them with its own error code before any work. At the defaults, a request
of the largest size they allow stays below 1 GB of the learning node's memory (at most 670 MiB) and
2 s of service time (at most 1.7 s; measured with a learn_node process and an rclpy client, see the
README):

- ``max_samples`` 200,000: 200 s at 1 kHz, 400 s at the 500 Hz of a UR arm (the thesis's
  demonstrations last about 30 s). The service time grows with samples x (joints + objects):
  300,000 samples with 16 joints and 32 objects took 1.3 to 2.4 s, 600,000 with 7 joints and
  32 objects 1.6 to 3 s.
- ``max_message_samples`` 25,000: the forms with one message per sample
  (``joint_trajectory.points``, ``end_effector_poses``) cost rclpy about 30 and 13 us a sample
  to deserialize before the node sees the request (60,000 points: 1.9 s); the compact form
  (``sample_times``, ``joint_positions``) costs nanoseconds a sample.
- ``min_sample_spacing`` 0.1 ms: 10 kHz, above any arm's joint-state rate with its jitter. Closer
  samples make the velocities meaningless (the smoothing used to build ``8 sigma / dt`` taps).
- ``max_duration`` 3600 s: an hour; times beyond any demonstration (such as 1e300 s) are refused.
- ``max_joints`` 16: an arm, its gripper's joints and a few more; forward kinematics and the
  request grow with samples x joints.
- ``max_objects`` 32: the segmentation keeps a distance per object and sample.
- ``max_gripper_width`` 0.5 m: wider than any parallel gripper; a width outside 0 .. 0.5 m is a
  unit or sensor error.
- ``max_description_size`` 1 MiB: a URDF/MJCF for kinematics is tens of kB (the built-in UR5e and
  Panda MJCF files are 27 and 34 kB); checked before a file is read.
- ``max_description_joints`` 128: Pinocchio's MJCF parser needs memory growing with the cube of
  the joint count (about 75 MB for 128 joints, 1 GB for 300, 10 GB for 700), whatever the text's
  size.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from dmp_lfd.settings import live_setting, setting, validate

__all__ = ["DEMONSTRATION_LIMIT_NAMES", "LearningLimits", "SegmentationParameters", "DmpSettings"]


@dataclass(frozen=True)
class LearningLimits:
    """Bounds on one learning request (see the module docstring for the defaults).

    Attributes
    ----------
    max_samples : int
        [samples] Largest demonstration accepted (default 200 s at 1 kHz, 400 s at 500 Hz).
    max_message_samples : int
        [samples] Largest demonstration accepted in the message-per-sample forms
        (``joint_trajectory.points``, ``end_effector_poses``): rclpy makes Python objects of
        every point and pose before the node sees the request; longer ones use the compact form
        (``sample_times``, ``joint_positions``).
    min_sample_spacing : float
        [s] Smallest time between two consecutive samples accepted.
    max_duration : float
        [s] Longest demonstration accepted (first to last sample).
    max_joints : int
        [joints] Most joint names accepted in one demonstration.
    max_objects : int
        [objects] Most objects accepted in one demonstration.
    max_gripper_width : float
        [m] Widest gripper opening accepted; openings outside 0 .. this are refused.
    max_description_size : int
        [bytes] Largest ``robot_description`` accepted, as text or as a file (checked before
        reading it).
    max_description_joints : int
        [joints] Most joints a URDF/MJCF ``robot_description`` may declare (Pinocchio's MJCF
        parser needs memory growing with the cube of the joint count).
    model_directories : tuple of str or None
        The directories a robot description file may be in (links and ``..`` resolved); None
        allows any readable path (a local user's tools), an empty tuple none (built-in robot
        names and URDF/MJCF text only, the service's default).
    """

    max_samples: int = setting(200_000, 2, 100_000_000)
    max_message_samples: int = setting(25_000, 2, 100_000_000)
    min_sample_spacing: float = setting(1e-4, 1e-6, 1.0)
    max_duration: float = setting(3600.0, 1.0, 86_400.0)
    max_joints: int = setting(16, 1, 1000)
    max_objects: int = setting(32, 1, 1000)
    max_gripper_width: float = setting(0.5, 1e-3, 10.0)
    max_description_size: int = setting(1_048_576, 1024, 67_108_864)
    max_description_joints: int = setting(128, 1, 256)
    model_directories: tuple | None = None


#: The limits that concern the demonstration itself (also options of ``learn_cli``).
DEMONSTRATION_LIMIT_NAMES = (
    "max_samples",
    "min_sample_spacing",
    "max_duration",
    "max_joints",
    "max_objects",
    "max_gripper_width",
)


@dataclass
class SegmentationParameters:
    """Segmentation parameters (thesis Table 4.1), durations in seconds; see the module docstring.

    Attributes
    ----------
    min_segment_duration : float
        [s] Minimum duration of one DMP segment; a proximity candidate nearer than this to
        another event (or the demonstration's start or end) is rejected (thesis 1.0 s).
    gripper_change_threshold : float
        [m/s] Half-width of the noise band of the smoothed gripper-width velocity; samples
        outside it are gripper motion (thesis 5e-5 per 1 ms sample of the Katana finger).
    gripper_change_min_duration : float
        [s] Minimum time the gripper velocity stays outside the band for a grasp or release
        (thesis 1.0 s for the slow Katana gripper).
    gripper_change_distance_duration : float
        [s] Single-linkage cut distance: minimum time between two gripper events (thesis 1.5 s).
    roll_angle_change_threshold : float
        [rad/s] Half-width of the noise band of the smoothed end-effector roll velocity (thesis
        2e-4 rad per 1 ms sample = 0.2 rad/s).
    roll_angle_change_min_duration : float
        [s] Minimum time the roll velocity stays outside the band for a rotation event (thesis
        1.0 s).
    roll_angle_change_distance_duration : float
        [s] Single-linkage cut distance: minimum time between two rotation events (thesis 1.0 s).
    object_distance_threshold : float
        [m] Maximum end-effector to object distance of a proximity candidate (thesis 0.13 m).
    put_back_radius : float
        [m] A release that sets the held object down this close to where it was grasped puts it
        back: its goal refers to that place (``put_back_reference``; not in the thesis).
    smoothing_sigma : float
        [s] Standard deviation of the Gaussian smoothing of velocities and of the end-effector
        path before the proximity test (not given in the thesis).
    roll_axis : int
        [1] End-effector axis whose rotation is the roll: 0 = x, 1 = y, 2 = z (the approach axis
        of the usual tool frames: Franka hand, UR tool0).
    put_back_reference : bool
        A release within ``put_back_radius`` of the place the released object was grasped from
        may refer to that place; false: the thesis's rule, the nearest other object (the held
        object excluded).
    rotation_end_events : bool
        A roll rotation also ends a segment where it stops, unless the next roll, the release of
        the held object or the demonstration's end is nearer than ``min_segment_duration``;
        false: the thesis's rule, a rotation only starts one.
    """

    min_segment_duration: float = live_setting(1.0, 0.0, 60.0)
    gripper_change_threshold: float = live_setting(0.01, 1e-6, 10.0)
    gripper_change_min_duration: float = live_setting(0.1, 0.0, 60.0)
    gripper_change_distance_duration: float = live_setting(1.5, 0.0, 60.0)
    roll_angle_change_threshold: float = live_setting(0.2, 1e-6, 100.0)
    roll_angle_change_min_duration: float = live_setting(0.5, 0.0, 60.0)
    roll_angle_change_distance_duration: float = live_setting(1.0, 0.0, 60.0)
    object_distance_threshold: float = live_setting(0.13, 0.0, 10.0)
    put_back_radius: float = live_setting(0.05, 0.0, 1.0)
    smoothing_sigma: float = live_setting(0.05, 0.0, 10.0)
    roll_axis: int = live_setting(2, 0, 2, choices=(0, 1, 2))
    put_back_reference: bool = live_setting(True)
    rotation_end_events: bool = live_setting(True)

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first parameter outside its range."""
        validate(self)

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]


@dataclass
class DmpSettings:
    """How each segment's Cartesian DMP is learned (dmp_core ``CartesianDMP``).

    Attributes
    ----------
    n_basis : int
        [1] Basis functions per DMP dimension.
    formulation : str
        DMP transformation system: ``modified`` (thesis eq. 2.5) or ``original`` (eq. 2.1).
    """

    n_basis: int = live_setting(30, 2, 1000)
    formulation: str = live_setting("modified", choices=("modified", "original"))
