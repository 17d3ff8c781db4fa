"""The thesis's two experiments (section 4.2) and a proximity event, with known ground truth."""

import numpy as np
import pytest

from dmp_lfd import synthetic_demos as sd
from dmp_lfd.parameters import SegmentationParameters
from dmp_lfd.segmentation import CandidateStatus, EventKind, segment_demonstration

TOLERANCE = 0.05  # [s]


def _segment(demo, params=None):
    """Segment with the thesis's rules (a release never refers to the released object's place)."""
    return segment_demonstration(
        demo.t, demo.positions, demo.quaternions, demo.gripper_width, demo.object_names,
        demo.object_positions, demo.object_quaternions,
        params or SegmentationParameters(put_back_reference=False),
    )


def _check_events(seg, truth):
    true_events = [e for e in truth.events if e.kind != EventKind.END]
    found = [(round(e.time, 3), e.kind.name, e.gripper_action.name, e.reference_object)
             for e in seg.events]
    assert len(seg.events) == len(true_events), found
    for ev, te in zip(seg.events, true_events):
        assert ev.kind == te.kind, found
        assert ev.gripper_action == te.gripper_action, found
        assert abs(ev.time - te.time) <= TOLERANCE, (ev.time, te.time)
        assert ev.reference_object == te.reference_object, found


def _check_candidates(seg, truth):
    for name, time, statuses in truth.candidates:
        near = [c for c in seg.proximity_candidates if c.object == name and abs(c.time - time) < 1.0]
        assert len(near) == 1, (name, time, seg.proximity_candidates)
        assert near[0].status.value in statuses, (name, time, near[0])
    accepted_truth = sum("accepted" in s for _, _, s in truth.candidates)
    accepted = [c for c in seg.proximity_candidates if c.status == CandidateStatus.ACCEPTED]
    assert len(accepted) == accepted_truth, accepted


SCENARIOS = [sd.coke_in_cup, sd.pouring, sd.touch]


@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda f: f.__name__)
@pytest.mark.parametrize("noise", [False, True], ids=["clean", "noisy"])
def test_events_references_and_candidates(scenario, noise):
    truth = scenario(noise=noise, seed=3)
    seg = _segment(truth.demonstration)
    _check_events(seg, truth)
    _check_candidates(seg, truth)


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_pouring_robust_to_noise_seeds(seed):
    truth = sd.pouring(noise=True, seed=seed)
    seg = _segment(truth.demonstration)
    _check_events(seg, truth)
    _check_candidates(seg, truth)


@pytest.mark.parametrize("rate", [100.0, 250.0, 2000.0])
def test_any_sampling_rate(rate):
    truth = sd.coke_in_cup(rate=rate, noise=True, seed=5)
    _check_events(_segment(truth.demonstration), truth)


def test_coke_in_cup_bookkeeping():
    """Fig. 4.3: the can is moved next to the cup, then into it; its pose follows the releases."""
    truth = sd.coke_in_cup(noise=False)
    seg = _segment(truth.demonstration)
    assert [m.object for m in seg.manipulations] == ["can", "can"]
    track = seg.tracks["can"]
    assert len(track.indices) == 3
    place = sd.CUP + [0.0, -0.11, 0.02]
    np.testing.assert_allclose(track.positions[1], place, atol=1e-3)
    np.testing.assert_allclose(track.positions[2], sd.CUP + [0.0, 0.0, 0.10], atol=1e-3)
    # The second grasp refers to the can at its updated place, with the grasp offset.
    second_grasp = seg.events[2]
    np.testing.assert_allclose(second_grasp.offset_position, sd.GRASP_OFFSET @ np.eye(3), atol=2e-3)


def test_no_rotation_events_without_roll():
    """Fig. 4.4b: the coke task has no rotation events."""
    seg = _segment(sd.coke_in_cup(noise=True).demonstration)
    assert not seg.rotation_clusters
    assert all(e.kind != EventKind.ROTATION for e in seg.events)


def test_rotation_only_while_holding():
    """A roll with nothing in the gripper is no event (thesis section 3.3.2)."""
    b = sd._Builder(sd.HOME)
    b.hold(1.0)
    b.move(2.0, roll=1.5)          # free roll: ignored
    b.hold(1.0)
    b.move(2.0, pos=sd.CAN + sd.GRASP_OFFSET)
    b.grip(0.7, sd.CLOSED, "can")
    b.hold(1.0)
    demo = sd._noisy_demo(b, 1000.0, True, 0, [("can", sd.CAN)])
    seg = _segment(demo)
    assert [e.kind for e in seg.events] == [EventKind.GRIPPER]


def test_put_back_refers_to_the_place_the_can_was_grasped_from():
    """With ``put_back_reference`` (the default) the pouring put-back refers to the can's grasp
    place, 1.5 cm from where it is put down, instead of the cup 20 cm away; other events keep
    the thesis's references."""
    truth = sd.pouring(noise=True, seed=3)
    demo = truth.demonstration
    seg = segment_demonstration(
        demo.t, demo.positions, demo.quaternions, demo.gripper_width, demo.object_names,
        demo.object_positions, demo.object_quaternions, SegmentationParameters())
    grasp, release = seg.events[0], seg.events[-1]
    assert (release.reference_object, release.held_object) == ("can", "can")
    np.testing.assert_allclose(release.offset_position[:2] - grasp.offset_position[:2],
                               [0.015, 0.0], atol=0.005)
    thesis = _segment(demo)
    assert [e.reference_object for e in seg.events[:-1]] == \
        [e.reference_object for e in thesis.events[:-1]]
