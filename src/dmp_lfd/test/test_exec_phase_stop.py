"""The phase waits for an arm that lags the command (phase stopping) and runs on for one that
follows."""

import numpy as np

from dmp_core import CartesianDMP
from dmp_lfd.execution import ExecutionSegment, ExecutionSettings, TaskExecution

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # tool z down (wxyz)
START = np.array([0.4, 0.0, 0.3])
GOAL = np.array([0.5, 0.1, 0.2])


def _phase_after(seconds, gain, lag):
    """Phase after ``seconds`` of a 2 s segment when the measured pose stays ``lag`` [m] behind."""
    t = np.linspace(0.0, 2.0, 201)
    u = t / 2.0
    p = START + np.outer(10 * u**3 - 15 * u**4 + 6 * u**5, GOAL - START)
    dmp = CartesianDMP(n_basis=20).fit(t, p, np.tile(DOWN, (t.size, 1)))
    ex = TaskExecution(
        [ExecutionSegment(dmp)], 0.08, settings=ExecutionSettings(phase_stop_gain=gain)
    )
    ex.start(0.0, START, DOWN)
    now, dt, cmd = 0.0, 0.002, None
    measured = START.copy()
    while now < seconds:
        cmd = ex.step(now, dt, measured, DOWN)
        measured = cmd.position + [lag, 0.0, 0.0]
        now += dt
    return cmd.phase


def test_a_lagging_arm_slows_the_phase():
    assert _phase_after(1.0, 200.0, 0.05) > 2.0 * _phase_after(1.0, 0.0, 0.05)


def test_an_arm_that_follows_keeps_the_demonstrated_timing():
    assert abs(_phase_after(1.0, 200.0, 0.0) - _phase_after(1.0, 0.0, 0.0)) < 1e-9
