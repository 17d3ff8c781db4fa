"""Segmentation of a demonstration at task-critical events (thesis section 3.3).

Steps, in the order of thesis section 3.3.4, each a function here:

1. :func:`detect_gripper_events`: the gripper-width velocity :math:`\\dot\\Gamma`, Gaussian
   smoothing, single-linkage clustering in time of the samples outside the noise band
   (``gripper_change_threshold``, ``gripper_change_distance_duration``,
   ``gripper_change_min_duration``); each cluster is a grasp (closing) or a release (opening) at
   the moment just before the gripper starts its dominant motion (a contact bump merged into the
   cluster does not count).
2. :func:`track_objects`: which object is held from a grasp to its release (the nearest one at the
   grasp), its pose updated at the release (it moved rigidly with the end effector), and the
   manipulation intervals.
3. :func:`detect_rotation_events`: the roll velocity :math:`\\dot\\Phi` of the end effector, the
   same smoothing and clustering (``roll_angle_change_*``), only while an object is held.
   Each kept rotation starts a segment (the thesis's event) and, with ``rotation_end_events``
   (an extension of the thesis), also ends one where it stops, unless the next rotation, the
   release or the demonstration's end is nearer than ``min_segment_duration``: the roll back
   after a pour is then learned apart from what follows, so that carrying the can on to another
   object does not roll the tool past upright.
4. :func:`detect_proximity_events`: the minimum of the distance to each object in every interval
   where it is below ``object_distance_threshold``; rejected while that object is manipulated, or
   when another event (or the demonstration's start or end) is nearer than
   ``min_segment_duration``.
5. :func:`assign_reference_objects`: for every event the nearest object, the held one excluded, and
   the end-effector pose in that object's frame (the goal offset; thesis section 3.3.3), using the
   object's pose at that moment. A release that sets the object down within ``put_back_radius``
   of the place it was grasped from refers to that place (``put_back_reference``, an extension of
   the thesis): putting a can back where it stood refers to that place, not to the cup it was
   poured into. Each event records why its reference was chosen (``reference_reason``).

The roll velocity is the body-frame angular velocity about the roll axis of the end-effector frame.
It equals the derivative of the Euler roll angle (the last intrinsic rotation) for rotations about
that axis, and unlike a differentiated Euler angle it has no wrap-around or gimbal singularity.

Everything is in seconds and metres and works at any sampling rate, at full rate (no downsampling).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum, IntEnum

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.signal import oaconvolve

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.learning.clustering import cluster_band_exceedances
from dmp_lfd.learning.demonstration import MIN_SEGMENT_SAMPLES
from dmp_lfd.learning.parameters import SegmentationParameters
from dmp_lfd.transforms import body_angular_velocity, pose_compose, pose_inverse

__all__ = [
    "EventKind",
    "GripperAction",
    "CandidateStatus",
    "Event",
    "Manipulation",
    "ProximityCandidate",
    "ObjectTrack",
    "Segmentation",
    "smooth",
    "detect_gripper_events",
    "track_objects",
    "detect_rotation_events",
    "detect_proximity_events",
    "assign_reference_objects",
    "segment_demonstration",
]

#: Walking back from a cluster's first sample, the motion starts where the smoothed velocity falls
#: below this fraction of the band (or stops decreasing): the moment just before it moves.
ONSET_FRACTION = 0.1


class EventKind(IntEnum):
    """What a task-critical event is (values of ``DMPLfDTaskSegment.EVENT_*``)."""

    GRIPPER = 0
    ROTATION = 1
    PROXIMITY = 2
    END = 3


class GripperAction(IntEnum):
    """Gripper command at the end of a segment (values of ``DMPLfDTaskSegment.GRIPPER_*``)."""

    NONE = 0
    GRASP = 1
    RELEASE = 2


class CandidateStatus(str, Enum):
    """Outcome of a proximity candidate (thesis Fig. 3.7: green, blue, red)."""

    ACCEPTED = "accepted"
    TOO_CLOSE = "too_close"  # another event nearer than min_segment_duration
    MANIPULATED = "manipulated"  # the object is held at that moment


@dataclass
class Event:
    """A task-critical event at sample ``index``.

    ``object`` is the grasped or released object (gripper), the candidate's object (proximity) or
    empty. ``reference_object`` is empty when no object qualifies; then the offset is the
    identity. Offsets: position [m], quaternion wxyz, in the reference
    object's frame. ``reference_reason`` says why that reference (for the figures).
    """

    index: int
    time: float
    kind: EventKind
    gripper_action: GripperAction = GripperAction.NONE
    object: str = ""
    held_object: str = ""
    reference_object: str = ""
    offset_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    offset_quaternion: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    reference_reason: str = ""


@dataclass
class Manipulation:
    """``object`` is held from the grasp at ``start_index`` to the release at ``end_index``."""

    object: str
    start_index: int
    end_index: int
    start_time: float
    end_time: float
    released: bool


@dataclass
class ProximityCandidate:
    """A distance minimum below the threshold and what became of it."""

    object: str
    index: int
    time: float
    distance: float
    status: CandidateStatus


@dataclass
class ObjectTrack:
    """Known poses of one object: ``positions[k]``/``quaternions[k]`` (wxyz) hold from
    ``indices[k]``."""

    name: str
    indices: list
    positions: list
    quaternions: list

    def pose_at(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """Pose valid at sample ``index``."""
        k = int(np.searchsorted(self.indices, index, side="right")) - 1
        k = max(k, 0)
        return self.positions[k], self.quaternions[k]

    def positions_over(self, n: int) -> np.ndarray:
        """Position at every sample, shape (n, 3)."""
        k = np.searchsorted(np.asarray(self.indices), np.arange(n), side="right") - 1
        return np.asarray(self.positions)[np.maximum(k, 0)]


@dataclass
class Segmentation:
    """Everything the segmentation found, including the intermediate signals the figures show."""

    t: np.ndarray
    parameters: SegmentationParameters
    object_names: list
    gripper_velocity: np.ndarray
    gripper_velocity_smooth: np.ndarray
    gripper_clusters: list
    gripper_clusters_rejected: list
    roll_velocity: np.ndarray
    roll_velocity_smooth: np.ndarray
    rotation_clusters: list
    rotation_clusters_rejected: list
    manipulations: list
    tracks: dict
    distances: np.ndarray
    proximity_candidates: list
    events: list  # task-critical events in time order (no END pseudo-event)


def smooth(x: np.ndarray, sigma: float, dt: float) -> np.ndarray:
    """Gaussian smoothing along axis 0, standard deviation ``sigma`` [s] (no-op for 0).

    Parameters
    ----------
    x : ndarray, shape (n, ...)
        Samples ``dt`` apart.
    sigma : float
        Standard deviation of the Gaussian [s].
    dt : float
        Sample period [s], > 0.

    Returns
    -------
    ndarray, shape of ``x``

    Notes
    -----
    The ends are mirrored (not extended with the last sample), so one noisy end sample of a
    differentiated signal is not smeared over the kernel's width into a false event.

    The same result as ``scipy.ndimage.gaussian_filter1d(x, sigma / dt, axis=0, mode="reflect")``
    (a test checks it to 1e-12): long kernels (sigma 50 ms at 1 kHz is 401 taps) are applied by FFT
    convolution (overlap-add, one column at a time) of the edge-padded signal instead of
    O(n * taps) direct sums.

    The cost stays O(n log n) whatever ``sigma / dt``: a kernel reaching past the signal (its
    4-sigma radius at least n samples, as tiny ``dt`` would make it) is applied in the frequency
    domain to the 2n-periodic mirror image of the signal, which is what ``mode="reflect"``
    extends it with. That is the untruncated Gaussian, which differs from scipy's kernel (cut at
    4 sigma) by less than 1e-4 of the signal's range.
    """
    x = np.asarray(x, dtype=float)
    if sigma <= 0.0 or x.shape[0] < 2:
        return x
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0 s, got {dt}")
    n = x.shape[0]
    sd = sigma / dt
    if not 4.0 * sd + 0.5 < n:  # also sd = inf
        return _smooth_periodic(x, sd)
    radius = int(4.0 * sd + 0.5)
    if radius <= 32:
        return gaussian_filter1d(x, sd, axis=0, mode="reflect")
    k = np.arange(-radius, radius + 1, dtype=float)
    kernel = np.exp(-0.5 * (k / sd) ** 2)
    kernel /= kernel.sum()
    if x.ndim == 1:
        return oaconvolve(np.pad(x, radius, mode="symmetric"), kernel, mode="valid")
    cols = x.reshape(x.shape[0], -1)
    out = np.empty(cols.shape)
    for j in range(cols.shape[1]):
        out[:, j] = oaconvolve(np.pad(cols[:, j], radius, mode="symmetric"), kernel, mode="valid")
    return out.reshape(x.shape)


def _smooth_periodic(x: np.ndarray, sd: float) -> np.ndarray:
    """Gaussian of ``sd`` samples applied to the 2n-periodic mirror image of ``x`` (n, ...) by
    FFT."""
    n = x.shape[0]
    omega = np.pi * np.arange(n + 1) / n  # the rfft frequencies of period 2n [rad/sample]
    with np.errstate(over="ignore", invalid="ignore"):
        gain = np.exp(-0.5 * (sd * omega) ** 2)
    gain[0] = 1.0  # the mean stays (inf * 0 when sd is inf)
    gain = np.nan_to_num(gain, nan=0.0).reshape((-1,) + (1,) * (x.ndim - 1))
    spectrum = np.fft.rfft(np.concatenate([x, x[::-1]], axis=0), axis=0)
    return np.fft.irfft(spectrum * gain, n=2 * n, axis=0)[:n]


def _nominal_dt(t: np.ndarray) -> float:
    return float(np.median(np.diff(t)))


def _onset_index(v: np.ndarray, first: int, lower: int, level: float) -> int:
    """Last sample before the motion whose cluster starts at ``first`` (not before ``lower``)."""
    i = first
    while i > lower and abs(v[i - 1]) > level and abs(v[i - 1]) < abs(v[i]):
        i -= 1
    return max(i - 1, lower)


def _dominant_run_start(v: np.ndarray, first: int, last: int, threshold: float) -> int:
    """First sample of the run outside the band that holds the cluster's peak ``|v|``.

    The run is the stretch around the peak where ``v`` keeps the peak's sign and stays outside
    ``threshold``; a cluster ``first..last`` (inclusive) may hold smaller runs before it.
    """
    peak = first + int(np.argmax(np.abs(v[first : last + 1])))
    sign = 1.0 if v[peak] >= 0.0 else -1.0
    i = peak
    while i > first and sign * v[i - 1] > threshold:
        i -= 1
    return i


def _smoothed_band_clusters(
    t: np.ndarray, velocity: np.ndarray, sigma: float, band: tuple, mask: np.ndarray | None = None
) -> tuple[np.ndarray, list, list]:
    """The smoothing and clustering that steps 1 and 3 share (thesis section 3.3.2).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s], strictly increasing.
    velocity : ndarray, shape (n,)
        Gripper-width or roll velocity.
    sigma : float
        ``smoothing_sigma`` [s].
    band : (float, float, float)
        ``threshold`` (velocity unit), ``distance_duration`` [s] and ``min_duration`` [s] of
        :func:`~dmp_lfd.learning.clustering.cluster_band_exceedances`.
    mask : ndarray of bool, shape (n,), optional
        Only these samples take part.

    Returns
    -------
    velocity_smooth : ndarray, shape (n,)
    clusters, rejected : list of Cluster
    """
    dt = _nominal_dt(t)
    smoothed = smooth(velocity, sigma, dt)
    kept, rejected = cluster_band_exceedances(t, smoothed, *band, mask=mask, dt=dt)
    return smoothed, kept, rejected


def detect_gripper_events(
    t: np.ndarray, width: np.ndarray, params: SegmentationParameters
) -> tuple[np.ndarray, np.ndarray, list, list, list]:
    """Grasps and releases from the gripper width (thesis section 3.3.2, Fig. 3.4).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s], strictly increasing.
    width : ndarray, shape (n,)
        Gripper opening [m].
    params : SegmentationParameters

    Returns
    -------
    velocity, velocity_smooth : ndarray, shape (n,)
        :math:`\\dot\\Gamma` [m/s] and its Gaussian-smoothed version.
    clusters, rejected : list of Cluster
        Clusters outside the band that last at least / less than ``gripper_change_min_duration``.
    events : list of (int, GripperAction)
        Event sample (just before the gripper starts to move) and kind, one per kept cluster.

    Notes
    -----
    The event is the moment just before the gripper starts its *dominant* motion (thesis section
    3.3.2), not the cluster's first sample: the peak ``|smoothed velocity|`` of the cluster, back
    to the start of the run outside the band that holds it, then back to where the motion begins
    (``ONSET_FRACTION`` of the band, or where the velocity stops decreasing). A cluster can start
    with a small bump of its own: setting a held object down on the table pushes the fingers
    about a second before they open, and single linkage (``gripper_change_distance_duration``)
    merges that bump and the opening into one cluster. Taking its first sample would release
    where the object was still being lowered.
    """
    # Relative to the first sample, a constant width differentiates to exactly 0: the rounding of
    # the non-uniform gradient weights would otherwise scale with the width itself.
    v = np.gradient(width - width[0], t)
    band = (
        params.gripper_change_threshold,
        params.gripper_change_distance_duration,
        params.gripper_change_min_duration,
    )
    vs, kept, rejected = _smoothed_band_clusters(t, v, params.smoothing_sigma, band)
    events = []
    lower = 0
    for c in kept:
        segment = vs[c.first : c.last + 1]
        outside = segment[np.abs(segment) > params.gripper_change_threshold]
        action = GripperAction.GRASP if outside.sum() < 0.0 else GripperAction.RELEASE
        start = _dominant_run_start(vs, c.first, c.last, params.gripper_change_threshold)
        index = _onset_index(vs, start, lower, ONSET_FRACTION * params.gripper_change_threshold)
        events.append((index, action))
        lower = c.last
    return v, vs, kept, rejected, events


def track_objects(
    positions: np.ndarray,
    quaternions: np.ndarray,
    t: np.ndarray,
    gripper_events: list,
    object_names: list,
    object_positions: np.ndarray,
    object_quaternions: np.ndarray,
) -> tuple[list, dict, dict]:
    """Object bookkeeping over the gripper events (thesis section 3.3.2, "update this data").

    At a grasp the nearest object (by its last known position) is taken; it moves rigidly with the
    end effector until its release, where its pose becomes
    ``ee_release * inv(ee_grasp) * obj_grasp``.

    Returns
    -------
    manipulations : list of Manipulation
    tracks : dict name -> ObjectTrack
    grasped : dict event index -> object name (grasps and releases of a held object)
    """
    n = t.shape[0]
    tracks = {
        name: ObjectTrack(
            name,
            [0],
            [np.array(object_positions[k], dtype=float)],
            [np.array(object_quaternions[k], dtype=float)],
        )
        for k, name in enumerate(object_names)
    }
    manipulations: list[Manipulation] = []
    grasped: dict[int, str] = {}
    held = None  # (name, start index, object pose in the end-effector frame)

    def release(index: int) -> None:
        name, start, (op, oq) = held
        p, q = pose_compose(positions[index], quaternions[index], op, oq)
        tracks[name].indices.append(index)
        tracks[name].positions.append(p)
        tracks[name].quaternions.append(q / np.linalg.norm(q))
        manipulations.append(
            Manipulation(name, start, index, float(t[start]), float(t[index]), True)
        )
        grasped[index] = name

    for index, action in gripper_events:
        if action == GripperAction.GRASP:
            if held is not None:  # grasped again without an opening: treat as release + grasp
                release(index)
                held = None
            name = min(
                object_names,
                key=lambda o: np.linalg.norm(tracks[o].pose_at(index)[0] - positions[index]),
            )
            op, oq = tracks[name].pose_at(index)
            ip, iq = pose_inverse(positions[index], quaternions[index])
            held = (name, index, pose_compose(ip, iq, op, oq))
            grasped[index] = name
        elif held is not None:
            release(index)
            held = None
    if held is not None:
        name, start, _ = held
        manipulations.append(
            Manipulation(name, start, n - 1, float(t[start]), float(t[-1]), False)
        )
    return manipulations, tracks, grasped


def _held_mask(n: int, manipulations: list) -> np.ndarray:
    """True where some object is held: after its grasp sample up to and including its release."""
    mask = np.zeros(n, dtype=bool)
    for m in manipulations:
        mask[m.start_index + 1 : m.end_index + 1] = True
    return mask


def held_object_at(index: int, manipulations: list) -> str:
    """The object in the gripper at sample ``index`` (grasp sample excluded, release included)."""
    for m in manipulations:
        if m.start_index < index <= m.end_index:
            return m.object
    return ""


def detect_rotation_events(
    t: np.ndarray, quaternions: np.ndarray, manipulations: list, params: SegmentationParameters
) -> tuple[np.ndarray, np.ndarray, list, list, list]:
    """Rotation events: starts of roll rotations while an object is held (thesis Fig. 3.5) and,
    with ``params.rotation_end_events``, where each of them stops.

    Returns
    -------
    velocity, velocity_smooth : ndarray, shape (n,)
        Roll velocity :math:`\\dot\\Phi` [rad/s] about the end-effector ``roll_axis``, smoothed.
    clusters, rejected : list of Cluster
    events : list of int
        Sample just before each kept rotation starts and (``rotation_end_events``) the first
        sample after it stops, in time order; an end nearer than ``min_segment_duration`` to the
        next rotation's start, to the release of the held object or to the demonstration's end
        is left out.
    """
    v = body_angular_velocity(t, quaternions)[:, params.roll_axis]
    band = (
        params.roll_angle_change_threshold,
        params.roll_angle_change_distance_duration,
        params.roll_angle_change_min_duration,
    )
    held = _held_mask(t.shape[0], manipulations)
    vs, kept, rejected = _smoothed_band_clusters(t, v, params.smoothing_sigma, band, held)
    level = ONSET_FRACTION * params.roll_angle_change_threshold
    starts, ends = [], []
    for c in kept:
        lower = max([m.start_index for m in manipulations if m.start_index <= c.first] + [0])
        starts.append(_onset_index(vs, c.first, lower, level))
        upper = min([m.end_index for m in manipulations if m.end_index >= c.last] + [len(t) - 1])
        ends.append((_offset_index(vs, c.last, upper, level), upper))
    if not params.rotation_end_events:
        return v, vs, kept, rejected, starts
    # The next event after an end: the next rotation's start, or the release (or the end).
    following = [min(s, u) for s, (_, u) in zip(starts[1:] + [len(t) - 1], ends)]
    kept_ends = [
        e
        for (e, _), f in zip(ends, following)
        if t[f] - t[e] >= params.min_segment_duration and f - e + 1 >= MIN_SEGMENT_SAMPLES
    ]
    return v, vs, kept, rejected, sorted(starts + kept_ends)


def _offset_index(v: np.ndarray, last: int, upper: int, level: float) -> int:
    """First sample after the motion whose cluster ends at ``last`` (not after ``upper``): the
    mirror of :func:`_onset_index`."""
    i = last
    while i < upper and abs(v[i + 1]) > level and abs(v[i + 1]) < abs(v[i]):
        i += 1
    return min(i + 1, upper)


def object_distances(positions_smooth: np.ndarray, tracks: dict, object_names: list) -> np.ndarray:
    """Distance [m] of the end effector to each object's known position, shape (m, n)."""
    n = positions_smooth.shape[0]
    out = np.empty((len(object_names), n))
    for k, name in enumerate(object_names):
        track = tracks[name]
        bounds = list(track.indices[1:]) + [n]
        for start, end, pos in zip(track.indices, bounds, track.positions):
            d = positions_smooth[start:end] - pos
            out[k, start:end] = np.sqrt(np.einsum("ij,ij->i", d, d))
    return out


def detect_proximity_events(
    t: np.ndarray,
    distances: np.ndarray,
    object_names: list,
    manipulations: list,
    event_indices: list,
    params: SegmentationParameters,
) -> list:
    """Proximity candidates and their outcome (thesis section 3.3.3, Fig. 3.7).

    Every maximal interval where the distance to an object is below ``object_distance_threshold``
    gives one candidate at its minimum. Candidates are judged in time order: rejected while that
    object is manipulated, or when an event already found, an accepted candidate, or the
    demonstration's start or end is nearer in time than ``min_segment_duration``.

    Returns
    -------
    list of ProximityCandidate
        In time order; the accepted ones are new events.
    """
    found = []
    for k, name in enumerate(object_names):
        below = distances[k] < params.object_distance_threshold
        edges = np.diff(np.concatenate(([0], below.astype(np.int8), [0])))
        for s, e in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
            i = int(s + np.argmin(distances[k, s:e]))
            found.append((i, k))
    found.sort()
    times = [float(t[i]) for i in event_indices] + [float(t[0]), float(t[-1])]
    candidates = []
    for i, k in found:
        name = object_names[k]
        ti = float(t[i])
        if any(m.object == name and m.start_index <= i <= m.end_index for m in manipulations):
            status = CandidateStatus.MANIPULATED
        elif min(abs(ti - te) for te in times) < params.min_segment_duration:
            status = CandidateStatus.TOO_CLOSE
        else:
            status = CandidateStatus.ACCEPTED
            times.append(ti)
        candidates.append(ProximityCandidate(name, i, ti, float(distances[k, i]), status))
    return candidates


def _grasp_place(index: int, name: str, tracks: dict, manipulations: list):
    """Pose of held object ``name`` where it was grasped, for its release at ``index``."""
    for m in manipulations:
        if m.object == name and m.start_index < index <= m.end_index:
            return tracks[name].pose_at(m.start_index)
    return None


def assign_reference_objects(
    events: list,
    positions: np.ndarray,
    quaternions: np.ndarray,
    tracks: dict,
    object_names: list,
    manipulations: list,
    put_back_reference: bool = False,
    put_back_radius: float = 0.05,
) -> None:
    """Reference object and goal offset of every event, in place (thesis section 3.3.3).

    The reference is the object nearest to the end effector at the event, the held object excluded,
    with every object at its pose at that moment (a moved object at its updated pose). The offset
    is the end-effector pose in the object's frame, so ``goal = object_pose * offset``.

    With ``put_back_reference``, a release that sets the held object down within
    ``put_back_radius`` [m] of the place it was grasped from puts it back: the event's reference
    object is the held object itself, its offset taken in the object's frame at the grasp (the
    execution reads a held reference object as "where this object was when it was grasped"; a
    held object's current pose moves with the hand and cannot serve as a goal). A release
    elsewhere refers to the nearest other object. The radius, not a nearest-wins race between
    the place and the other objects, decides: a put-down next to the cup, a few centimetres
    nearer to or farther from the grasp place from one demonstration to the next, always refers
    to the cup (with nearest-wins, three teacher demonstrations of *coke in cup* in twelve
    referred it to the grasp place).
    """
    for ev in events:
        ev.held_object = held_object_at(ev.index, manipulations)
        p, q = positions[ev.index], quaternions[ev.index]
        candidates = {
            name: tracks[name].pose_at(ev.index) for name in object_names if name != ev.held_object
        }
        distances = {name: float(np.linalg.norm(op - p)) for name, (op, _) in candidates.items()}
        best = min(distances, key=distances.get, default="")
        ev.reference_reason = (
            "nearest object: "
            + ", ".join(
                f"{name} {d * 100:.1f} cm"
                for name, d in sorted(distances.items(), key=lambda kv: kv[1])
            )
            if best
            else "no other object"
        )
        if put_back_reference and ev.gripper_action == GripperAction.RELEASE and ev.held_object:
            place = _grasp_place(ev.index, ev.held_object, tracks, manipulations)
            if place is not None:
                moved = float(
                    np.linalg.norm(tracks[ev.held_object].pose_at(ev.index)[0] - place[0])
                )
                if moved <= put_back_radius:
                    best = ev.held_object
                    candidates[best] = place
                    ev.reference_reason = (
                        f"put back: {moved * 100:.1f} cm from where it was "
                        f"grasped (put_back_radius {put_back_radius * 100:g} cm)"
                    )
                else:
                    ev.reference_reason += (
                        f"; not put back: {moved * 100:.1f} cm from where it "
                        f"was grasped (put_back_radius "
                        f"{put_back_radius * 100:g} cm)"
                    )
        ev.reference_object = best
        if best:
            op, oq = candidates[best]
            ip, iq = pose_inverse(op, oq)
            off_p, off_q = pose_compose(ip, iq, p, q)
        else:  # no reference: identity (the DMP's own goal in the task frame)
            off_p, off_q = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
        ev.offset_position = np.asarray(off_p, dtype=float)
        ev.offset_quaternion = np.asarray(off_q, dtype=float) / np.linalg.norm(off_q)


def _required_gripper_events(t, gripper_width, params):
    """Run :func:`detect_gripper_events`; raise ``NO_GRIPPER_EVENT`` when it finds none."""
    n = t.shape[0]
    gv, gvs, gkept, grej, gevents = detect_gripper_events(t, gripper_width, params)
    if not gevents:
        peak = float(np.max(np.abs(gvs))) if n else 0.0
        raise LearningError(
            ErrorCode.NO_GRIPPER_EVENT,
            "gripper_width: no grasp or release found (peak smoothed velocity "
            f"{peak:.4g} m/s, gripper_change_threshold {params.gripper_change_threshold} m/s, "
            f"gripper_change_min_duration {params.gripper_change_min_duration} s)",
        )
    return gv, gvs, gkept, grej, gevents


def _add_proximity_events(
    events, t, dt, positions, quaternions, tracks, object_names, manipulations, params
):
    """Append accepted proximity events to ``events``, sort it and assign reference objects.

    Returns the object distances and the proximity candidates.
    """
    distances = object_distances(
        smooth(positions, params.smoothing_sigma, dt), tracks, object_names
    )
    candidates = detect_proximity_events(
        t, distances, object_names, manipulations, [e.index for e in events], params
    )
    events += [
        Event(c.index, c.time, EventKind.PROXIMITY, object=c.object)
        for c in candidates
        if c.status == CandidateStatus.ACCEPTED
    ]
    events.sort(key=lambda e: (e.index, int(e.kind)))
    assign_reference_objects(
        events,
        positions,
        quaternions,
        tracks,
        object_names,
        manipulations,
        params.put_back_reference,
        params.put_back_radius,
    )
    return distances, candidates


def segment_demonstration(
    t: np.ndarray,
    positions: np.ndarray,
    quaternions: np.ndarray,
    gripper_width: np.ndarray,
    object_names: list,
    object_positions: np.ndarray,
    object_quaternions: np.ndarray,
    params: SegmentationParameters | None = None,
) -> Segmentation:
    """Find the task-critical events of one demonstration (thesis section 3.3.4, all steps).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s], strictly increasing, n >= 2.
    positions : ndarray, shape (n, 3)
        End-effector positions [m] in the task frame.
    quaternions : ndarray, shape (n, 4)
        End-effector orientations, unit quaternions wxyz.
    gripper_width : ndarray, shape (n,)
        Gripper opening [m].
    object_names : list of str, length m >= 1
    object_positions : ndarray, shape (m, 3)
        Object positions at the start of the demonstration [m].
    object_quaternions : ndarray, shape (m, 4)
        Their orientations, wxyz.
    params : SegmentationParameters, optional

    Returns
    -------
    Segmentation

    Raises
    ------
    LearningError
        ``NO_GRIPPER_EVENT`` when the gripper never grasps nor releases.
    """
    params = params or SegmentationParameters()
    t = np.asarray(t, dtype=float)
    dt = _nominal_dt(t)
    gv, gvs, gkept, grej, gevents = _required_gripper_events(t, gripper_width, params)
    manipulations, tracks, grasped = track_objects(
        positions, quaternions, t, gevents, object_names, object_positions, object_quaternions
    )
    events = [
        Event(i, float(t[i]), EventKind.GRIPPER, action, grasped.get(i, ""))
        for i, action in gevents
    ]
    rv, rvs, rkept, rrej, revents = detect_rotation_events(t, quaternions, manipulations, params)
    events += [Event(i, float(t[i]), EventKind.ROTATION) for i in revents]
    distances, candidates = _add_proximity_events(
        events, t, dt, positions, quaternions, tracks, object_names, manipulations, params
    )
    return Segmentation(
        t=t,
        parameters=params,
        object_names=list(object_names),
        gripper_velocity=gv,
        gripper_velocity_smooth=gvs,
        gripper_clusters=gkept,
        gripper_clusters_rejected=grej,
        roll_velocity=rv,
        roll_velocity_smooth=rvs,
        rotation_clusters=rkept,
        rotation_clusters_rejected=rrej,
        manipulations=manipulations,
        tracks=tracks,
        distances=distances,
        proximity_candidates=candidates,
        events=events,
    )
