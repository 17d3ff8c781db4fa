"""The node path and the in-process path are one control loop: the same inputs, the same commands.

Node path: the real :class:`~dmp_lfd.ros.execute_node.ExecuteNode` runs in this process (its
action server on a MultiThreadedExecutor in a thread, its subscriptions and control timer on its
own WaitLoop thread) against a sim_node, track_object and Cartesian controller process, and
executes a short task that follows the tracked can (noisy, late, pushed aside mid-run) and opens
the gripper at its end. Every call the node makes into its
:class:`~dmp_lfd.execution.control_loop.ControlLoop` is recorded with its arguments and its
return value (each tick's :class:`LoopOutput`). Replaying those calls in order
into a fresh ControlLoop, built with the node's forward kinematics and LoopSettings and a fresh
TaskExecution from the node's own ``_load_execution``, must return the very same outputs: targets
bit for bit, gripper commands, goal changes, feedback, the end code. So nothing but the loop's
inputs decides what the node commands, and the targets it publishes are the loop's.

In-process path: :func:`sim_bridge.in_process.run_in_simulation` runs the same task (the can
tracked with the same noise and latency, pushed the same way) with ``ControlLoop`` replaced by a
recording subclass; its recording replays just as exactly into a
plain ControlLoop (with a fresh IK, so the joint commands match too). Both paths therefore drive
the same object, and a trial figure is a figure of the code the node runs.
"""

import copy
import dataclasses
import enum
import math
import signal
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("lfd_msgs")
pytest.importorskip("mujoco")
pytest.importorskip("sim_bridge.sim_node")

from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from ros_testing import PYTHON, line_task, spin_until  # noqa: E402

import dmp_lfd.ros.execute_node as execute_node  # noqa: E402
import sim_bridge.in_process as in_process  # noqa: E402
from dmp_lfd.execution import (
    ExecuteErrorCode,
    ExecutionError,
    TaskExecution,  # noqa: E402
    segments_from_task,
)
from dmp_lfd.execution.control_loop import ControlLoop, LoopSettings  # noqa: E402
from dmp_lfd.io.conversions import task_from_msg  # noqa: E402
from dmp_lfd.learning.segmentation import GripperAction  # noqa: E402
from dmp_lfd.ros.client import LfdClient, TaskResult  # noqa: E402
from dmp_lfd.ros.pipeline import ros_args  # noqa: E402
from dmp_lfd.ros.processes import start_process, stop_processes  # noqa: E402
from lfd_msgs.srv import MoveObject  # noqa: E402

#: The ControlLoop methods a caller feeds; every call of them is recorded.
INPUTS = (
    "on_joint_state",
    "on_gripper_width",
    "on_objects",
    "on_controller_error",
    "begin",
    "tick",
    "watchdog",
    "stop",
)
ABOVE_CAN = np.array([0.0, 0.0, 0.25])  # goal offset in the can's frame [m]
PUSH = np.array([0.0, 0.06, 0.0])  # how far the can is pushed during the node's run [m]
CONTROL_RATE = 250.0  # [Hz] of the node (as in tests/ros_testing.panda_world_commands)


class _Execution:
    """Stands for the TaskExecution argument of a recorded ``begin``."""


def _frozen(value):
    """A copy of a call's argument or result that later mutations cannot change."""
    if isinstance(value, TaskExecution):
        return _Execution()
    return copy.deepcopy(value)


class Recorder:
    """Wraps the :data:`INPUTS` methods of a ControlLoop instance, recording every call.

    ``calls`` holds ``(method, args, kwargs, outcome)``; ``outcome`` is ``("returned", value)`` or
    ``("raised", code, message)``. A lock keeps the order of calls from different threads (the
    node's executor begins a goal while its WaitLoop delivers sensor data) the order they ran in.
    """

    def __init__(self, loop: ControlLoop):
        self.loop = loop
        self.calls = []
        self.executions = []  # the TaskExecution objects passed to begin
        self._lock = threading.Lock()
        for name in INPUTS:
            setattr(loop, name, self._wrap(name, getattr(loop, name)))

    def _wrap(self, name, method):
        def recorded(*args, **kwargs):
            with self._lock:
                if name == "begin":
                    self.executions.append(args[0] if args else kwargs["execution"])
                frozen = (
                    tuple(_frozen(a) for a in args),
                    {k: _frozen(v) for k, v in kwargs.items()},
                )
                outcome = ("raised", None, "not an ExecutionError")
                try:
                    value = method(*args, **kwargs)
                except ExecutionError as exc:
                    outcome = ("raised", exc.code, str(exc))
                    raise
                else:
                    outcome = ("returned", _frozen(value))
                    return value
                finally:
                    self.calls.append((name, *frozen, outcome))

        return recorded

    def snapshot(self):
        with self._lock:
            return list(self.calls)


def replay(calls, loop: ControlLoop, make_execution):
    """Feed recorded ``calls`` in order into ``loop``; the outcomes, like ``Recorder.calls``."""
    outcomes = []
    for name, args, kwargs, _ in calls:
        args = tuple(
            make_execution() if isinstance(a, _Execution) else copy.deepcopy(a) for a in args
        )
        try:
            value = getattr(loop, name)(*args, **copy.deepcopy(kwargs))
            outcomes.append(("returned", _frozen(value)))
        except ExecutionError as exc:
            outcomes.append(("raised", exc.code, str(exc)))
    return outcomes


def _same(a, b, path="") -> list[str]:
    """Where ``a`` and ``b`` differ: arrays and floats bit for bit (NaN equals NaN)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        same = a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
        return [] if same else [f"{path}: {a!r} != {b!r}"]
    if dataclasses.is_dataclass(a) and type(a) is type(b):
        return [
            d
            for f in dataclasses.fields(a)
            for d in _same(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
        ]
    if isinstance(a, (tuple, list)) and type(a) is type(b) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in _same(x, y, f"{path}[{i}]")]
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return []
    if type(a) is not type(b) and not (isinstance(a, enum.Enum) or isinstance(b, enum.Enum)):
        return [f"{path}: {type(a).__name__} {a!r} != {type(b).__name__} {b!r}"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def _assert_replay_matches(calls, outcomes):
    assert len(outcomes) == len(calls)
    for i, ((name, *_, recorded), replayed) in enumerate(zip(calls, outcomes)):
        diff = _same(recorded, replayed, f"call {i} {name}")
        assert not diff, "\n".join(diff[:10])


def _ticks(calls):
    """The LoopOutputs of the recorded ticks (None for a tick while the clock stood)."""
    return [c[3][1] for c in calls if c[0] == "tick"]


def _push(node, name, position, quaternion_wxyz, duration):
    """Push an object of sim_node to ``position`` [m] over ``duration`` [s] (/move_object)."""
    client = node.create_client(MoveObject, "/move_object")
    try:
        assert client.wait_for_service(timeout_sec=10.0), "no /move_object"
        request = MoveObject.Request(name=name, duration=float(duration))
        request.pose.position.x, request.pose.position.y, request.pose.position.z = (
            float(v) for v in position
        )
        w, x, y, z = (float(v) for v in quaternion_wxyz)
        request.pose.orientation.x, request.pose.orientation.y = x, y
        request.pose.orientation.z, request.pose.orientation.w = z, w
        response = spin_until(node, client.call_async(request), 10.0)
        assert response.success, response.message
    finally:
        node.destroy_client(client)


def _task_message(can):
    """A 2 s line to above the can that follows it and opens the gripper at the end."""
    msg = line_task(can + ABOVE_CAN, 2.0, reference="can", offset=ABOVE_CAN)
    msg.segments[0].gripper_action = int(GripperAction.RELEASE)
    return msg


# -- the node path ---------------------------------------------------------------------------


@pytest.fixture
def world(tmp_path):
    """sim_node (Panda, 2x real time), track_object (2 mm noise, 20 ms late) and the Cartesian
    controller."""
    commands = {
        "sim": [
            PYTHON,
            "-m",
            "sim_bridge.sim_node",
            *ros_args({"robot": "panda", "real_time_factor": 2.0}),
        ],
        "track": [
            PYTHON,
            "-m",
            "sim_bridge.track_object_node",
            *ros_args({"use_sim_time": True, "noise_std": 0.002, "latency": 0.02}),
        ],
        "controller": [PYTHON, "-m", "dmp_lfd.ros.cartesian_controller_node"],
    }
    procs = {k: start_process(v, tmp_path / f"{k}.log", append=True) for k, v in commands.items()}
    yield procs
    stop_processes(procs.values(), signal.SIGINT)


@pytest.fixture
def recorded_node(world, context):
    """An ExecuteNode in this process, its loop recorded from its construction on."""
    node = execute_node.ExecuteNode(
        context=context,
        parameter_overrides=[
            Parameter("use_sim_time", Parameter.Type.BOOL, True),
            Parameter("control_rate", Parameter.Type.DOUBLE, CONTROL_RATE),
            # A busy machine must not lose the can: the test is about equal outputs, not timeouts.
            Parameter("object_timeout", Parameter.Type.DOUBLE, 2.0),
        ],
    )
    # Wrapped before its executor spins; sensor data that came meanwhile is overwritten by the
    # next messages (each joint state, width and object pose replaces the one before).
    recorder = Recorder(node.loop)
    loads = []
    load = node._load_execution

    def recorded_load(goal):
        loads.append(goal)
        return load(goal)

    node._load_execution = recorded_load
    executor = MultiThreadedExecutor(num_threads=2, context=context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        yield node, recorder, load, loads
    finally:
        executor.shutdown()
        spinner.join(5.0)
        node.destroy_node()


def _wait_for_sensors(recorder, timeout=20.0):
    """The can as the node sees it (mean position of 10 observations, quaternion wxyz)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        calls = recorder.snapshot()
        objects = [c for c in calls if c[0] == "on_objects" and "can" in c[1][0]]
        if len(objects) >= 10 and any(c[0] == "on_joint_state" for c in calls):
            seen = [
                (args[1][list(args[0]).index("can")], args[2][list(args[0]).index("can")])
                for _, args, _, _ in objects[-10:]
            ]
            return np.mean([p for p, _ in seen], axis=0), np.asarray(seen[-1][1])
        time.sleep(0.05)
    pytest.fail("no joint states or tracked can reached the execute node")


def _wait_for_controller(ros_node, timeout=30.0):
    """On a loaded machine the controller process may come up after the node: wait until it
    subscribes to the targets and the joint states (else IK_FAILED, no joint states)."""
    end = time.monotonic() + timeout
    while (
        ros_node.count_subscribers("/cartesian_controller/target") < 2
        or ros_node.count_subscribers("/joint_states") < 2
    ):
        assert time.monotonic() < end, "the controller did not subscribe"
        time.sleep(0.05)
    time.sleep(1.0)  # its first joint states arrive


def test_the_node_commands_only_what_its_control_loop_returns(recorded_node, ros_node):
    node, recorder, load, loads = recorded_node
    assert type(node.loop) is ControlLoop and node.loop.ik is None
    assert execute_node.ControlLoop is ControlLoop
    assert node.loop.settings == LoopSettings(
        control_rate=CONTROL_RATE,
        feedback_rate=20.0,
        joint_state_timeout=0.25,
        joint_state_wall_timeout=0.5,
        future_stamp_tolerance=0.2,
    )
    client = LfdClient(node=ros_node, executor=ros_node.executor_for_test)
    targets = []
    sub = ros_node.create_subscription(
        PoseStamped, "/cartesian_controller/target", targets.append, 1000
    )
    try:
        assert client.wait_for_servers(30.0, learn=False), "execute_task server did not come up"
        can, can_quaternion = _wait_for_sensors(recorder)
        _wait_for_controller(ros_node)
        assert client.execute(task=_task_message(can))
        end = time.monotonic() + 20.0
        while client.feedback is None:  # the arm is on its way: push the can 6 cm aside
            assert not client.is_task_complete(0.05), client.result_message
            assert time.monotonic() < end, "no feedback"
        _push(ros_node, "can", can + PUSH, can_quaternion, 0.5)
        assert client.wait(30) == TaskResult.SUCCEEDED, client.result_message
        end = time.monotonic() + 0.5
        while time.monotonic() < end:  # the last targets on their way
            client.executor.spin_once(timeout_sec=0.05)
    finally:
        ros_node.destroy_subscription(sub)
        client.close()
    calls = recorder.snapshot()

    # The run went through every kind of input and output.
    names = [c[0] for c in calls]
    assert names.count("begin") == 1 and len(loads) == 1
    assert names.count("on_joint_state") > 100 and names.count("on_gripper_width") > 100
    assert names.count("on_objects") > 10 and names.count("watchdog") > 5
    assert any(c[3][1][1] for c in calls if c[0] == "on_objects"), "no reaction to the can"
    outs = [o for o in _ticks(calls) if o is not None]
    assert len(outs) > 50  # ticks with a moving clock: fewer on a loaded machine
    assert [o.gripper_width for o in outs if o.gripper_width is not None] == [node.gripper_open]
    goals = [o.goal for o in outs if o.goal is not None]
    assert len(goals) > 2, "the goal did not follow the pushed can"
    assert goals[-1][0][1] - goals[0][0][1] == pytest.approx(PUSH[1], abs=0.01)
    assert sum(o.feedback for o in outs) > 10
    ended = [o.ended for o in outs if o.ended is not None]
    assert ended == [(ExecuteErrorCode.SUCCESS, "")]
    assert client.result_code == ExecuteErrorCode.SUCCESS

    # The same inputs into a fresh loop built the node's way give the same outputs.
    fresh = ControlLoop(node.kinematics.forward_kinematics, copy.deepcopy(node.loop.settings))
    outcomes = replay(calls, fresh, lambda: load(loads[0])[0])
    _assert_replay_matches(calls, outcomes)
    assert fresh.summary() == node.loop.summary()
    assert recorder.executions[0] is not fresh.execution

    # What the node published is what its loop returned (a subsequence: the last targets of a
    # busy test process may be dropped), in order, bit for bit.
    commands = [o.command for o in outs if o.command is not None]
    k = 0
    for msg in targets:
        p, o = msg.pose.position, msg.pose.orientation
        pose = np.array([p.x, p.y, p.z, o.w, o.x, o.y, o.z])
        while k < len(commands) and not np.array_equal(
            np.r_[commands[k].position, commands[k].quaternion], pose
        ):
            k += 1
        assert k < len(commands), f"published target {pose} is no output of the loop"
        k += 1
    assert len(targets) > len(commands) // 2, (len(targets), len(commands))


def test_every_loop_setting_is_a_node_parameter(context):
    """LoopSettings: "Every field is an ``execute_node`` parameter of the same name"."""
    node = execute_node.ExecuteNode(
        context=context,
        parameter_overrides=[
            Parameter(f.name, Parameter.Type.DOUBLE, f.default * 0.5)
            for f in dataclasses.fields(LoopSettings)
        ],
    )
    try:
        settings = {
            f.name: getattr(node.loop.settings, f.name) for f in dataclasses.fields(LoopSettings)
        }
        halved = {f.name: f.default * 0.5 for f in dataclasses.fields(LoopSettings)}
        missing = [name for name in halved if not node.has_parameter(name)]
        assert not missing, f"not parameters of execute_node: {missing}"
        assert settings == halved
    finally:
        node.destroy_node()


# -- the in-process path ---------------------------------------------------------------------


class RecordingLoop(ControlLoop):
    """A ControlLoop that records its inputs and outputs (see :class:`Recorder`)."""

    instances = []

    def __init__(self, forward_kinematics, settings=None, ik=None):
        super().__init__(forward_kinematics, settings, ik)
        self.recorder = Recorder(self)
        RecordingLoop.instances.append(self)


def test_the_in_process_runner_drives_the_same_control_loop(monkeypatch):
    simulation = pytest.importorskip("sim_bridge.simulation")
    assert in_process.ControlLoop is ControlLoop
    monkeypatch.setattr(in_process, "ControlLoop", RecordingLoop)
    monkeypatch.setattr(RecordingLoop, "instances", [])
    sim = simulation.Simulation("panda")
    try:
        can, can_quaternion = sim.object_poses()["can"]
        task = task_from_msg(_task_message(can))
        push = (0.3, lambda s: s.move_object("can", can + PUSH, can_quaternion, duration=0.5))
        tracker = in_process.SimulatedTracker(noise=0.002, latency=0.02, seed=1)
        run = in_process.run_in_simulation(
            sim, segments_from_task(task), tracker=tracker, events=[push], settle_after=0.0
        )
        open_width, closed_width = sim.gripper_open_width, sim.gripper_closed_width
    finally:
        sim.close()
    assert run.result.success, run.result.error_msg
    assert len(RecordingLoop.instances) == 1
    loop = RecordingLoop.instances[0]
    calls = loop.recorder.snapshot()
    outs = _ticks(calls)
    assert len(outs) > 500 and all(o is not None for o in outs)
    assert all(o.joint_command is not None for o in outs)
    assert [o.gripper_width for o in outs if o.gripper_width is not None] == [open_width]
    goals = [o.goal for o in outs if o.goal is not None]
    assert len(goals) > 2, "the goal did not follow the pushed can"
    assert goals[-1][0][1] - goals[0][0][1] == pytest.approx(PUSH[1], abs=0.01)
    assert outs[-1].ended == (ExecuteErrorCode.SUCCESS, "")
    assert loop.summary().segments_completed == run.result.segments_completed == 1

    ik = in_process.arm_ik("panda")  # fresh: the IK's warm start is part of the loop's state
    fresh = ControlLoop(ik.forward_kinematics, copy.deepcopy(loop.settings), ik=ik)
    outcomes = replay(
        calls, fresh, lambda: TaskExecution(segments_from_task(task), open_width, closed_width)
    )
    _assert_replay_matches(calls, outcomes)
    assert fresh.summary() == loop.summary()
