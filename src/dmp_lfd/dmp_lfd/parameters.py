"""Parameters of the segmentation (thesis Table 4.1) and of the DMPs, with units, ranges and defaults.

Durations are in seconds and velocities per second, so any sampling rate works; the thesis assumed
1 kHz and gave thresholds per 1 ms sample. :data:`PARAMETER_SPECS` is the single source the node
declares its ROS parameters from (description, unit, range) and the CLI builds its options from.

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
  :func:`dmp_lfd.segmentation.assign_reference_objects`). Putting a can back where it stood then
  does not follow the cup it was poured into when someone moves the cup.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import NamedTuple

__all__ = ["ParameterSpec", "PARAMETER_SPECS", "SegmentationParameters", "DmpSettings"]


class ParameterSpec(NamedTuple):
    """Metadata of one numeric parameter."""

    name: str
    default: float
    unit: str
    minimum: float
    maximum: float
    description: str


PARAMETER_SPECS: tuple[ParameterSpec, ...] = (
    ParameterSpec("min_segment_duration", 1.0, "s", 0.0, 60.0,
                  "Minimum duration of one DMP segment; a proximity candidate nearer than this to "
                  "another event (or the demonstration's start or end) is rejected (thesis 1.0 s)."),
    ParameterSpec("gripper_change_threshold", 0.01, "m/s", 1e-6, 10.0,
                  "Half-width of the noise band of the smoothed gripper-width velocity; samples "
                  "outside it are gripper motion (thesis 5e-5 per 1 ms sample of the Katana finger)."),
    ParameterSpec("gripper_change_min_duration", 0.1, "s", 0.0, 60.0,
                  "Minimum time the gripper velocity stays outside the band for a grasp or release "
                  "(thesis 1.0 s for the slow Katana gripper)."),
    ParameterSpec("gripper_change_distance_duration", 1.5, "s", 0.0, 60.0,
                  "Single-linkage cut distance: minimum time between two gripper events (thesis 1.5 s)."),
    ParameterSpec("roll_angle_change_threshold", 0.2, "rad/s", 1e-6, 100.0,
                  "Half-width of the noise band of the smoothed end-effector roll velocity "
                  "(thesis 2e-4 rad per 1 ms sample = 0.2 rad/s)."),
    ParameterSpec("roll_angle_change_min_duration", 0.5, "s", 0.0, 60.0,
                  "Minimum time the roll velocity stays outside the band for a rotation event "
                  "(thesis 1.0 s)."),
    ParameterSpec("roll_angle_change_distance_duration", 1.0, "s", 0.0, 60.0,
                  "Single-linkage cut distance: minimum time between two rotation events (thesis 1.0 s)."),
    ParameterSpec("object_distance_threshold", 0.13, "m", 0.0, 10.0,
                  "Maximum end-effector to object distance of a proximity candidate (thesis 0.13 m)."),
    ParameterSpec("smoothing_sigma", 0.05, "s", 0.0, 10.0,
                  "Standard deviation of the Gaussian smoothing of velocities and of the end-effector "
                  "path before the proximity test (not given in the thesis)."),
)


@dataclass
class SegmentationParameters:
    """Segmentation parameters (thesis Table 4.1), durations in seconds. See :data:`PARAMETER_SPECS`.

    ``roll_axis`` (0, 1 or 2: x, y or z of the end-effector frame) is the axis whose rotation is the
    roll; z is the approach axis of the usual tool frames (Franka hand, UR tool0).

    ``put_back_reference``: at a release, the place the released object was grasped from is a
    reference candidate too (nearest wins); False is the thesis rule (held object excluded).
    """

    min_segment_duration: float = 1.0
    gripper_change_threshold: float = 0.01
    gripper_change_min_duration: float = 0.1
    gripper_change_distance_duration: float = 1.5
    roll_angle_change_threshold: float = 0.2
    roll_angle_change_min_duration: float = 0.5
    roll_angle_change_distance_duration: float = 1.0
    object_distance_threshold: float = 0.13
    smoothing_sigma: float = 0.05
    roll_axis: int = 2
    put_back_reference: bool = True

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first parameter outside its range."""
        for spec in PARAMETER_SPECS:
            value = getattr(self, spec.name)
            if not (spec.minimum <= float(value) <= spec.maximum):
                raise ValueError(
                    f"{spec.name} = {value} {spec.unit} is outside "
                    f"[{spec.minimum}, {spec.maximum}]"
                )
        if self.roll_axis not in (0, 1, 2):
            raise ValueError(f"roll_axis must be 0, 1 or 2 (x, y, z), got {self.roll_axis}")

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]


@dataclass
class DmpSettings:
    """How each segment's Cartesian DMP is learned (dmp_core ``CartesianDMP``)."""

    n_basis: int = 30
    formulation: str = "modified"
