"""The built-in driver's joint guard and reach limit, on their own (no simulator)."""

from __future__ import annotations

import numpy as np
import pytest
from lissom import robot
from lissom.sim.drivers import ReactiveDriver, tool_pose
from lissom.sim.geometry import norm

TCP_M = 0.125


@pytest.fixture(scope="module")
def driver() -> ReactiveDriver:
    return ReactiveDriver(robot.lwr4(), cycle_s=0.01, tcp_from_flange_m=TCP_M)


def _wrist_from_shoulder_m(d: ReactiveDriver, point: np.ndarray) -> float:
    z = tool_pose(point, 0.0, d.config.approach_tilt_rad)[:3, 2]
    return norm(point - (TCP_M + 0.078) * z - np.array([0.0, 0.0, 0.3105]))


def test_point_within_reach_is_unchanged(driver: ReactiveDriver) -> None:
    p = np.array([0.5, 0.2, 0.5])
    assert _wrist_from_shoulder_m(driver, p) < 0.9 * 0.79
    q, moved = driver._within_reach(p)
    assert moved == 0.0 and np.array_equal(q, p)


def test_point_beyond_reach_is_pulled_in_to_the_reach_fraction(driver: ReactiveDriver) -> None:
    # LWR-IV: shoulder at 0.3105 m, upper arm 0.40 m, forearm 0.39 m, wrist to flange 0.078 m.
    p = np.array([0.7, 0.25, 0.9])
    before = _wrist_from_shoulder_m(driver, p)
    q, moved = driver._within_reach(p)
    after = _wrist_from_shoulder_m(driver, q)
    assert after == pytest.approx(driver.config.reach_fraction * 0.79, abs=1e-9)
    assert moved == pytest.approx(before - after, abs=1e-9)
    # Same azimuth, so the tool keeps its orientation.
    assert np.arctan2(q[1], q[0]) == pytest.approx(np.arctan2(p[1], p[0]), abs=1e-12)


def test_joint_guard_turns_toward_a_reference_coming_back(driver: ReactiveDriver) -> None:
    """A reference just ahead but moving back toward the joints: the guard must turn and meet
    it, not run up past it to arrive "at its old position with its velocity" (what a position
    target does, the arm swung away from the object that way)."""
    d = ReactiveDriver(robot.lwr4(), cycle_s=0.01, tcp_from_flange_m=TCP_M)
    q0 = np.array(d.config.home_q)
    qd0 = np.zeros(7)
    qd0[3] = 0.3
    d.cmd_q, d.cmd_qd = q0.copy(), qd0.copy()
    d.problem.current_position = q0
    d.problem.current_velocity = qd0
    d.problem.current_acceleration = np.zeros(7)
    ref_v = np.zeros(7)
    ref_v[3] = -0.5
    highest = q0[3]
    errors = []
    for k in range(200):
        ref = q0 + 0.02 * np.eye(7)[3] + ref_v * (k + 1) * 0.01
        d._follow(ref, ref_v, d.config.guard_scale)
        r = d.generator.update(d.problem)
        r.pass_to_input(d.problem)
        d.cmd_q, d.cmd_qd = np.array(r.new_position), np.array(r.new_velocity)
        highest = max(highest, d.cmd_q[3])
        errors.append(abs(d.cmd_q[3] - ref[3]))
    # Braking from 0.3 rad/s within 90 % of the limits takes about 2 cm (the reference's start
    # is 2 cm ahead); a position target with the reference's velocity runs up to about 5 cm.
    assert highest < q0[3] + 0.03
    assert errors[-1] < 0.05 * max(errors)
    assert abs(d.cmd_qd[3] - ref_v[3]) < 0.02


@pytest.mark.parametrize("scenario", ["nominal", "intrusion"])
def test_imm_estimate_tracks_the_hand_better_than_constant_velocity(scenario: str) -> None:
    """The built-in driver's default estimator (the IMM bank) against one constant-velocity
    filter, in the simulated hand-over: lower RMS error of the estimate while tracking."""
    from dataclasses import replace

    import mujoco  # noqa: F401  (a broken install must fail, not skip)
    from lissom.sim.drivers import DriverConfig
    from lissom.sim.metrics import metrics
    from lissom.sim.run import simulate
    from lissom.sim.scenario import shipped_scenario
    from lissom.sim.scene import TCP_FROM_FLANGE_M

    errors = {}
    for model in ("imm", "constant_velocity"):
        config = replace(DriverConfig(), estimator_model=model)
        drv = ReactiveDriver(robot.lwr4(), cycle_s=0.01, tcp_from_flange_m=TCP_FROM_FLANGE_M, config=config)
        m = metrics(simulate(shipped_scenario(scenario), drv))
        assert m["outcome"] == "handed_over"
        errors[model] = m["tracking_error_m"]["rms"]
    imm_mm, cv_mm = errors["imm"] * 1000, errors["constant_velocity"] * 1000
    print(f"\n{scenario}: estimate RMS error IMM {imm_mm:.1f} mm, constant velocity {cv_mm:.1f} mm")
    assert errors["imm"] < errors["constant_velocity"]
