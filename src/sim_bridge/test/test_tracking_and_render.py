"""Fake object recognition (noise, latency, drop-outs, seeds) and pictures of a run."""

import os

import numpy as np
import pytest

from sim_bridge.tracking import ObjectTracker, TrackerConfig, parse_hidden_windows


def _feed(tracker, t_end=2.0, dt=0.01):
    for t in np.arange(0.0, t_end, dt):
        tracker.observe(
            t,
            {
                "can": (np.array([t, 0.0, 0.0]), np.array([1.0, 0, 0, 0])),
                "cup": (np.zeros(3), np.array([1.0, 0, 0, 0])),
            },
        )


def test_tracker_latency_noise_dropouts_and_hidden_windows():
    config = TrackerConfig(
        objects=["can"],
        noise_std=0.002,
        latency=0.3,
        hidden=parse_hidden_windows(["can:0.5:0.8"]),
        seed=7,
    )
    tracker = ObjectTracker(config)
    _feed(tracker)
    stamp, poses = tracker.sample(1.99)
    assert stamp == pytest.approx(1.69, abs=0.011)  # observed 0.3 s earlier
    assert list(poses) == ["can"]  # the cup was not asked for
    assert abs(poses["can"][0][0] - stamp) < 0.01  # noisy, but close to the truth at the stamp
    errors = []
    live = ObjectTracker(config)
    for t in np.arange(0.0, 2.0, 0.01):
        live.observe(t, {"can": (np.array([t, 0.0, 0.0]), np.array([1.0, 0, 0, 0]))})
        if t > 1.2:  # after the hidden window (observation times 0.5 to 0.8 s)
            s, p = live.sample(t)
            errors.append(p["can"][0][0] - s)
    assert 0.001 < np.std(errors) < 0.003
    hidden = ObjectTracker(config)
    _feed(hidden, t_end=1.0)
    assert hidden.sample(0.99)[1] == {}  # observed at 0.69 s: inside the hidden window
    lossy = ObjectTracker(TrackerConfig(dropout_probability=0.5, seed=1))
    _feed(lossy)
    seen = [len(lossy.sample(1.99)[1]) for _ in range(200)]
    assert 0.35 < np.mean(seen) / 2 < 0.65
    again = ObjectTracker(TrackerConfig(dropout_probability=0.5, seed=1))
    _feed(again)
    assert seen == [len(again.sample(1.99)[1]) for _ in range(200)], "seeded: the same drop-outs"


def test_render_frames_to_png_and_gif(tmp_path):
    os.environ.setdefault("MUJOCO_GL", "egl")
    from PIL import Image

    from sim_bridge.render import FrameRecorder, save_gif, save_pngs
    from sim_bridge.simulation import Simulation

    sim = Simulation("panda")
    frames = FrameRecorder(period=0.1, width=160, height=120)
    sim.set_arm_command(sim.arm_joint_positions() + 0.3)
    for _ in range(3):
        frames(sim)
        sim.step(100)
    assert len(frames.frames) == 3
    first = frames.frames[0]
    assert first.shape == (120, 160, 3) and first.std() > 5, "a picture, not a blank frame"
    assert np.abs(frames.frames[-1].astype(int) - first).mean() > 0.5, (
        "the arm moved between frames"
    )
    paths = save_pngs(frames.frames, str(tmp_path / "frames"))
    gif = save_gif(frames.frames, str(tmp_path / "run.gif"))
    assert Image.open(paths[0]).size == (160, 120)
    with Image.open(gif) as image:
        assert image.n_frames == 3
    sim.close()
