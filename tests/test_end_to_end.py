"""End to end without ROS, faster than real time: the teacher demonstrates coke-in-cup on the UR5e,
the task is learned from the recorded bag, and the Panda executes it while the cup is pushed 10 cm
aside; the simulator must end with the can in the cup.

(The same pipeline through the nodes is ``make demo``; tests/test_execute_action.py covers the
action server itself.)
"""

import pytest

pytest.importorskip("mujoco")
teacher = pytest.importorskip("sim_bridge.teacher")

from dmp_lfd.execution import segments_from_task  # noqa: E402
from dmp_lfd.io.demonstration_reader import read_demonstration  # noqa: E402
from dmp_lfd.kinematics.robots import ROBOTS  # noqa: E402
from dmp_lfd.learning.parameters import SegmentationParameters  # noqa: E402
from dmp_lfd.learning.task_learning import learn_task  # noqa: E402
from sim_bridge import judge  # noqa: E402
from sim_bridge.in_process import SimulatedTracker, run_in_simulation  # noqa: E402
from sim_bridge.simulation import Simulation  # noqa: E402


def test_ur5e_demo_to_panda_with_the_cup_pushed(tmp_path):
    bag, truth = teacher.record_demonstration("coke_in_cup", 0, str(tmp_path))
    assert truth["success"]
    demo = read_demonstration(bag, "ur5e", "tcp", joint_names=ROBOTS["ur5e"].arm_joint_names)
    task = learn_task(
        demo, "coke_in_cup", SegmentationParameters(roll_axis=teacher.ROLL_AXIS)
    ).task
    refs = [s.reference_object for s in task.segments]
    assert "can" in refs and "cup" in refs
    last_cup = max(i for i, r in enumerate(refs) if r == "cup")

    sim = Simulation("panda")
    pushed = {}

    def push_cup_on_the_way(s, execution, cmd):
        if not pushed and execution.index == last_cup and cmd.phase < 0.8:
            p, q = s.object_poses()["cup"]
            s.move_object("cup", p + [0.0, 0.10, 0.0], q, duration=1.0)
            pushed["at"] = s.time

    run = run_in_simulation(
        sim,
        segments_from_task(task),
        on_tick=push_cup_on_the_way,
        tracker=SimulatedTracker(noise=0.001, latency=0.03, dropout=0.05),
    )
    assert pushed, "the cup was never pushed"
    assert run.result.success, run.result.error_msg
    assert run.result.goal_updates > 0
    cup = sim.object_poses()["cup"][0]
    assert cup[1] == pytest.approx(0.25, abs=0.02)  # it really moved 10 cm
    assert judge.can_in_cup(*(sim.object_poses()[n] for n in ("can", "cup")))


@pytest.mark.slow
def test_demo_through_the_nodes(tmp_path):
    """``scripts/demo.py`` through sim_node, /learn_dmp_lfd and /execute_task (about a minute)."""
    import json
    import os
    import subprocess
    import sys

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    done = subprocess.run(
        [
            sys.executable,
            os.path.join(root, "scripts", "demo.py"),
            "--no-gif",
            "--real-time-factor",
            "2.0",
            "--output",
            str(tmp_path),
        ],
        env=dict(os.environ),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    with open(tmp_path / "demo_coke_in_cup.json") as handle:
        summary = json.load(handle)
    assert summary["success"] and summary["pushed_cm"] == pytest.approx(10.0)
