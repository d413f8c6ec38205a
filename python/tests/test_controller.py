"""The Python controller API: typed config, step(observation) -> command, faults as statuses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from lissom import robot
from lissom.controller import Controller, ControllerConfig, Human, Observation

Q0 = np.array([0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0])


def make(**kw) -> Controller:
    return Controller(ControllerConfig(robot=robot.lwr4(), q0=Q0, cycle_s=0.01, **kw))


def person(t: float, looking: bool) -> Human:
    return Human(t_s=t, head=[1.6, 0, 1.6], gaze=[-1, 0, -0.5], shoulder=[1.6, -0.2, 1.4], looking=looking)


def test_tracking_reaches_a_static_target_and_reports_state_mode_primitive():
    arm = robot.lwr4()
    ctl = make()
    ctl.track()
    target = arm.fk(Q0)[:3, 3] + np.array([0.1, -0.1, 0.05])
    q, qd = Q0.copy(), np.zeros(7)
    vmax = np.array(ctl._native.config()["velocity_max_rad_s"])
    for k in range(300):
        cmd = ctl.step(Observation(t_s=k * 0.01, q=q, qd=qd, vision=[(k * 0.01, target)]))
        q, qd = cmd.q, cmd.qd
        assert np.all(np.abs(qd) <= vmax * (1 + 1e-9))
    assert (cmd.state, cmd.mode, cmd.primitive) == ("executing", "target_tracking", 0)
    assert np.linalg.norm(arm.fk(q)[:3, 3] - target) < 0.005
    assert ctl.state == "executing" and ctl.active_primitive == 0
    assert cmd.step_ns > 0


def test_not_looking_suspends_in_the_same_cycle_and_is_logged():
    ctl = make()
    ctl.track()
    q, qd = Q0.copy(), np.zeros(7)
    states = []
    for k in range(60):
        t = k * 0.01
        obs = Observation(t_s=t, q=q, qd=qd, vision=[(t, [-0.5, -0.1, 0.5])], human=person(t, k < 30))
        cmd = ctl.step(obs)
        q, qd = cmd.q, cmd.qd
        states.append(cmd.state)
    assert states[29] == "executing" and states[30] == "suspended"
    assert ("suspended" in [e[1] for e in ctl.events()]) and ctl.last_event[1] == "suspended"


def test_nan_is_a_latched_fault_not_an_exception():
    ctl = make()
    q = Q0.copy()
    ctl.step(Observation(t_s=0.0, q=q, qd=np.zeros(7)))
    bad = q.copy()
    bad[2] = math.nan
    cmd = ctl.step(Observation(t_s=0.01, q=bad, qd=np.zeros(7)))
    assert cmd.status == "fault_non_finite" and cmd.status_code < 0 and cmd.state == "stopping"
    cmd = ctl.step(Observation(t_s=0.02, q=cmd.q, qd=cmd.qd))
    assert cmd.status == "fault_non_finite"
    ctl.reset()
    cmd = ctl.step(Observation(t_s=0.03, q=cmd.q, qd=np.zeros(7)))
    assert cmd.status == "idle"


def test_plan_through_waypoints_runs_to_done():
    ctl = make()
    goal = Q0 + np.array([0.3, -0.2, 0.1, 0.2, 0.0, -0.1, 0.2])
    plan = ctl.plan_waypoints(np.stack([Q0, goal]))
    q, qd = Q0.copy(), np.zeros(7)
    for k in range(int(plan.duration_s / 0.01) + 20):
        cmd = ctl.step(Observation(t_s=k * 0.01, q=q, qd=qd, new_plan=plan if k == 0 else None))
        q, qd = cmd.q, cmd.qd
    assert cmd.state == "done"
    np.testing.assert_allclose(q, goal, atol=1e-6)


def test_bad_config_raises_invalid_input():
    with pytest.raises(ValueError, match="cycle_s"):
        Controller(ControllerConfig(robot=robot.lwr4(), q0=Q0, cycle_s=-1.0))
    with pytest.raises(ValueError, match="q0"):
        Controller(ControllerConfig(robot=robot.lwr4(), q0=Q0[:6]))
