"""The thesis's two experiments (section 4.2) and a proximity event, with known ground truth."""

import numpy as np
import pytest

from dmp_lfd.learning import synthetic_demos as sd
from dmp_lfd.learning.parameters import SegmentationParameters
from dmp_lfd.learning.segmentation import CandidateStatus, EventKind, segment_demonstration

TOLERANCE = 0.05  # [s]


def _segment(demo, params=None):
    """Segment ``demo`` with ``params``; by default the thesis's rules (a release never refers to
    the released object's place, a rotation only starts a segment)."""
    if params is None:
        params = SegmentationParameters(put_back_reference=False, rotation_end_events=False)
    return segment_demonstration(
        demo.t,
        demo.positions,
        demo.quaternions,
        demo.gripper_width,
        demo.object_names,
        demo.object_positions,
        demo.object_quaternions,
        params,
    )


def _check_events(seg, truth):
    true_events = [e for e in truth.events if e.kind != EventKind.END]
    found = [
        (round(e.time, 3), e.kind.name, e.gripper_action.name, e.reference_object)
        for e in seg.events
    ]
    assert len(seg.events) == len(true_events), found
    for ev, te in zip(seg.events, true_events):
        assert ev.kind == te.kind, found
        assert ev.gripper_action == te.gripper_action, found
        assert abs(ev.time - te.time) <= TOLERANCE, (ev.time, te.time)
        assert ev.reference_object == te.reference_object, found


def _check_candidates(seg, truth):
    for name, time, statuses in truth.candidates:
        near = [
            c for c in seg.proximity_candidates if c.object == name and abs(c.time - time) < 1.0
        ]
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
    np.testing.assert_allclose(
        second_grasp.offset_position, sd.GRASP_OFFSET @ np.eye(3), atol=2e-3
    )


def test_no_rotation_events_without_roll():
    """Fig. 4.4b: the coke task has no rotation events."""
    seg = _segment(sd.coke_in_cup(noise=True).demonstration)
    assert not seg.rotation_clusters
    assert all(e.kind != EventKind.ROTATION for e in seg.events)


def _rotations(seg):
    return [e for e in seg.events if e.kind == EventKind.ROTATION]


def test_a_rotation_also_ends_a_segment_where_it_stops():
    """``rotation_end_events`` (the default): the pour and the roll back each also end a segment
    where the roll stops (1.8 s after it starts), referring to the cup; every other event stays
    as the thesis finds it."""
    truth = sd.pouring(noise=True, seed=3)
    thesis = _segment(truth.demonstration)
    seg = _segment(truth.demonstration, SegmentationParameters(put_back_reference=False))
    starts = [e.time for e in _rotations(thesis)]
    assert len(starts) == 2
    ends = [e for e in _rotations(seg) if e.time not in starts]
    assert [e.reference_object for e in ends] == ["cup", "cup"]
    np.testing.assert_allclose([e.time for e in ends], np.add(starts, 1.8), atol=0.1)
    others = [(e.time, e.kind) for e in seg.events if e not in ends]
    assert others == [(e.time, e.kind) for e in thesis.events]


def test_a_rotation_end_too_near_the_next_event_is_left_out():
    """The pour stops 1.5 s before the roll back starts: with a 2 s ``min_segment_duration`` that
    end is no event, the roll back's (5.5 s before the release) still is."""
    truth = sd.pouring(noise=True, seed=3)
    params = SegmentationParameters(put_back_reference=False, min_segment_duration=2.0)
    rotations = _rotations(_segment(truth.demonstration, params))
    starts = [e.time for e in _rotations(_segment(truth.demonstration))]
    assert len(rotations) == 3
    assert abs(rotations[2].time - (starts[1] + 1.8)) < 0.1


def test_a_rotation_end_too_near_the_release_is_left_out():
    """With a 6 s ``min_segment_duration`` the roll back's end (5.5 s before the release, 10 s
    before the demonstration's end) is no event either: only the thesis's starts remain."""
    truth = sd.pouring(noise=True, seed=3)
    params = SegmentationParameters(put_back_reference=False, min_segment_duration=6.0)
    starts = [e.time for e in _rotations(_segment(truth.demonstration))]
    assert [e.time for e in _rotations(_segment(truth.demonstration, params))] == starts


def test_rotation_only_while_holding():
    """A roll with nothing in the gripper is no event (thesis section 3.3.2)."""
    b = sd._Builder(sd.HOME)
    b.hold(1.0)
    b.move(2.0, roll=1.5)  # free roll: ignored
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
    seg = _segment(demo, SegmentationParameters(rotation_end_events=False))
    grasp, release = seg.events[0], seg.events[-1]
    assert (release.reference_object, release.held_object) == ("can", "can")
    np.testing.assert_allclose(
        release.offset_position[:2] - grasp.offset_position[:2], [0.015, 0.0], atol=0.005
    )
    thesis = _segment(demo)
    assert [e.reference_object for e in seg.events[:-1]] == [
        e.reference_object for e in thesis.events[:-1]
    ]


def _put_down_at(place):
    """Grasp the can, set it down at ``place`` (a put-down, the cup standing 25 cm from the
    can)."""
    b = sd._Builder(sd.HOME)
    b.hold(1.0)
    sd._approach_and_grasp(b, sd.CAN, "can")
    b.move(2.0, pos=b.pos + [0.0, 0.0, 0.15])
    b.move(2.0, pos=place + sd.GRASP_OFFSET + [0.0, 0.0, 0.12])
    b.move(1.5, pos=place + sd.GRASP_OFFSET)
    b.hold(0.3)
    b.grip(0.7, sd.OPEN, "")
    b.hold(0.2)
    b.move(2.0, pos=sd.HOME)
    b.hold(1.0)
    demo = sd._noisy_demo(b, 1000.0, True, 0, [("can", sd.CAN), ("cup", sd.CUP)])
    return _segment(demo, SegmentationParameters())


@pytest.mark.parametrize("toward_cup", [0.30, 0.40, 0.60])
def test_a_put_down_away_from_the_grasp_place_refers_to_the_nearest_other_object(toward_cup):
    """Set down 7.5 to 15 cm from where it was grasped (nearer to that place than to the cup for
    the first two): not put back, so the cup, whatever the teacher's jitter; nearest-wins between
    the place and the cup chose the place for the first two."""
    seg = _put_down_at(sd.CAN + toward_cup * (sd.CUP - sd.CAN))
    release = seg.events[1]
    assert release.reference_object == "cup", release.reference_reason
    assert "not put back" in release.reference_reason


def test_a_put_down_where_it_was_grasped_puts_it_back():
    seg = _put_down_at(sd.CAN + [0.0, 0.02, 0.0])
    release = seg.events[1]
    assert (release.reference_object, release.held_object) == ("can", "can")
    assert release.reference_reason.startswith("put back:")


def test_the_trajectory_figure_says_why_each_reference_was_chosen():
    from dmp_lfd.learning.figures import _trajectory_figure
    from dmp_lfd.learning.task_learning import learn_task

    figure = _trajectory_figure(learn_task(sd.coke_in_cup(rate=200.0).demonstration, "coke"))
    legend = [t.get_text() for t in figure.axes[0].get_legend().get_texts()]
    assert "goal relative to cup" in legend[1] and "not put back" in legend[1], legend
    assert "nearest object: can" in legend[0], legend
