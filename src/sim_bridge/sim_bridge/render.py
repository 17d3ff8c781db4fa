"""Pictures of a run: offscreen frames to PNG files and an animated GIF; a viewer with a display.

Headless rendering needs ``MUJOCO_GL=egl`` (Mesa llvmpipe) or ``MUJOCO_GL=osmesa`` set before
MuJoCo is imported; ``scripts/env.sh`` sets ``egl``.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

from .tasks import TASKS

__all__ = ["FrameRecorder", "save_gif", "save_pngs", "view", "main"]


class FrameRecorder:
    """Grab a frame of a :class:`~sim_bridge.simulation.Simulation` every ``period`` [s] of
    simulated time; use it as a step callback (``recorder(sim)``).

    Parameters
    ----------
    period : float
        Simulated time [s] between frames (0.1 = a 10 fps film).
    width, height : int
        Image size [px].
    camera : str
        Camera of the scene: ``"overview"`` or ``"front"``.
    """

    def __init__(
        self, period: float = 0.1, width: int = 480, height: int = 360, camera: str = "overview"
    ):
        self.period = float(period)
        self.width, self.height, self.camera = int(width), int(height), camera
        self.frames: list = []
        self.times: list = []
        self._next = None

    def __call__(self, sim) -> None:
        if self._next is None:
            self._next = sim.time
        if sim.time + 1e-9 >= self._next:
            self.frames.append(sim.render(self.width, self.height, self.camera))
            self.times.append(sim.time)
            self._next += self.period


def save_pngs(frames, directory: str, prefix: str = "frame") -> list:
    """Write frames (H, W, 3) uint8 as ``directory/prefix_00000.png``...; returns the paths."""
    from PIL import Image

    os.makedirs(directory, exist_ok=True)
    paths = []
    for i, frame in enumerate(frames):
        path = os.path.join(directory, f"{prefix}_{i:05d}.png")
        Image.fromarray(np.asarray(frame, dtype=np.uint8)).save(path)
        paths.append(path)
    return paths


def save_gif(frames, path: str, fps: float = 10.0) -> str:
    """Write frames as an animated GIF that loops forever; returns ``path``."""
    from PIL import Image

    if not frames:
        raise ValueError("frames must not be empty")
    images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=int(1000 / fps),
        loop=0,
        optimize=True,
    )
    return path


def view(sim) -> None:
    """Open MuJoCo's interactive viewer on a simulation (needs a display); blocks until closed."""
    import mujoco.viewer

    mujoco.viewer.launch(sim.model, sim.data)


def main(argv=None) -> int:
    """Console script ``render_run``: film a teacher demonstration to PNG frames and a GIF."""
    parser = argparse.ArgumentParser(
        prog="render_run",
        description=(
            "Film a scripted demonstration offscreen (MUJOCO_GL=egl) to PNG frames and a GIF."
        ),
    )
    parser.add_argument("--task", choices=TASKS, default="coke_in_cup")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", required=True, help="output directory (frames/ and <task>.gif)")
    parser.add_argument(
        "--fps", type=float, default=10.0, help="frames per second of simulated time"
    )
    parser.add_argument("--camera", default="overview", choices=("overview", "front"))
    parser.add_argument("--size", default="480x360", help="WIDTHxHEIGHT in pixels")
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    from .teacher import perform

    width, height = (int(v) for v in args.size.lower().split("x"))
    frames = FrameRecorder(1.0 / args.fps, width, height, args.camera)
    sim, _, _, _ = perform(args.task, args.seed, frame_callback=frames)
    save_pngs(frames.frames, os.path.join(args.out, "frames"))
    gif = save_gif(frames.frames, os.path.join(args.out, f"{args.task}.gif"), fps=args.fps)
    print(f"{len(frames.frames)} frames in {os.path.join(args.out, 'frames')}, film: {gif}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
