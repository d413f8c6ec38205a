"""The camera on a pan-tilt head: the arm's camera chain, and what a wrong or stale chain does.

The expected poses and offsets are computed here, independently of lissom.sim.perception: the
camera's true pose from MuJoCo's kinematics of the scene's head bodies, and the offsets from a
rotation about the pan axis written out below.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import replace

os.environ.setdefault("MUJOCO_GL", "egl")

import lissom
import mujoco
import numpy as np
import pytest
from lissom.sim.camera import StereoCamera
from lissom.sim.distribution import DistributionError, parse_distribution
from lissom.sim.drivers import Command, Observation, VisionMeasurement, make_driver
from lissom.sim.metrics import metrics
from lissom.sim.run import RunResult, simulate
from lissom.sim.scenario import (
    HeadConfig,
    Scenario,
    ScenarioError,
    VisionConfig,
    dump_scenario,
    parse_scenario,
    shipped_scenario,
)
from lissom.sim.scene import TCP_FROM_FLANGE_M

HEAD_BASE = [0.2, -0.9, 1.6]


class Recorder:
    """The reactive driver, recording every measurement it is given (arm frame)."""

    def __init__(self, cycle_s: float) -> None:
        self.inner = make_driver(
            "reactive", lissom.robot.lwr4(), cycle_s=cycle_s, tcp_from_flange_m=TCP_FROM_FLANGE_M
        )
        self.q_home = self.inner.q_home
        self.name = "recorder"
        self.seen: list[VisionMeasurement] = []

    def step(self, observation: Observation) -> Command:
        self.seen.extend(observation.measurements)
        return self.inner.step(observation)


def run_recorded(scenario: Scenario) -> tuple[RunResult, list[VisionMeasurement]]:
    recorder = Recorder(scenario.run.control_cycle_s)
    result = simulate(scenario, recorder)
    return result, recorder.seen


def exact_scenario(duration_s: float, **head: object) -> Scenario:
    """No noise, outliers, dropouts or occlusion: a measurement is the truth seen through the chain."""
    return parse_scenario(
        {
            "run": {"duration_s": duration_s, "seed": 3, "baselines": False},
            "vision": {
                "position_noise_m": 0.0,
                "dropouts": [],
                "occlusion": False,
                "camera_position": HEAD_BASE,
            },
            "human": {"distractions": []},
            "head": head,
        },
        name="head_test",
    )


def truth_and_measured_in_base(
    result: RunResult, seen: list[VisionMeasurement]
) -> tuple[np.ndarray, np.ndarray]:
    """For each measurement the driver got: the object's true centre at its capture time and the
    measurement, both in the base frame. Captures fall on the control cycles here (20 Hz, 100 Hz)."""
    cycle_s = result.scenario.run.control_cycle_s
    rows = [round(m.t_s / cycle_s) for m in seen]
    assert all(abs(r * cycle_s - m.t_s) < 1e-9 for r, m in zip(rows, seen, strict=True))
    base_from_arm = result.scene.base_from_arm
    measured = np.array([base_from_arm[:3, :3] @ m.position + base_from_arm[:3, 3] for m in seen])
    return result.log["target_truth"][rows], measured


def rotated_about_pan_axis(points: np.ndarray, angle_rad: np.ndarray | float) -> np.ndarray:
    """``points`` (base frame) turned by ``angle_rad`` about the vertical line through the head."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    d = points - np.array(HEAD_BASE)
    out = points.copy()
    out[:, 0] = HEAD_BASE[0] + c * d[:, 0] - s * d[:, 1]
    out[:, 1] = HEAD_BASE[1] + s * d[:, 0] + c * d[:, 1]
    return out


def radius_from_pan_axis(points: np.ndarray) -> np.ndarray:
    return np.hypot(points[:, 0] - HEAD_BASE[0], points[:, 1] - HEAD_BASE[1])


# ---- 1. the chain is composed for every measurement, and it is the camera's true pose ----


def test_chain_is_composed_every_cycle_with_a_measurement_and_is_the_true_camera_pose() -> None:
    scenario = shipped_scenario("head_follow").with_overrides(duration_s=4.0)
    result, seen = run_recorded(scenario)
    chain, head = result.camera_chain, result.camera_head
    assert chain is not None and head is not None
    # One composition per measurement delivered, and every one reached the driver.
    assert len(chain.compositions) == result.vision_counts["delivered"] == len(seen) > 50
    assert [t for t, _ in chain.compositions] == [m.t_s for m in seen]
    cycles_with_a_measurement = int((~np.isnan(result.log["target_measurement"][:, 0])).sum())
    assert len(chain.compositions) == cycles_with_a_measurement
    # The head turns while it follows the swaying object, so the composed pose changes.
    rotations = [arm_from_camera[:3, :3] for _, arm_from_camera in chain.compositions]
    turned_rad = max(np.linalg.norm(lissom.frames.so3_log(r.T @ rotations[0])) for r in rotations)
    assert turned_rad > math.radians(1.0)
    # Against MuJoCo: pose the scene's head bodies at the true angles of each capture time.
    scene = result.scene
    arm_from_base = np.linalg.inv(scene.base_from_arm)
    worst = 0.0
    for t_s, arm_from_camera in chain.compositions:
        scene.set_head(*head.angles_at(t_s))
        mujoco.mj_kinematics(scene.model, scene.data)
        worst = max(worst, float(np.abs(arm_from_base @ scene.head_camera_pose() - arm_from_camera).max()))
    print(f"\ncamera chain vs MuJoCo's camera body: {len(chain.compositions)} poses, worst {worst:.1e}")
    assert worst < 1e-9


@pytest.mark.parametrize("head_latency_s", [0.0, 0.02, 0.08])
def test_a_correct_chain_delivers_the_truth_whichever_latency_is_longer(head_latency_s: float) -> None:
    # 0.08 s is longer than the camera's 0.05 s: measurements wait for their reading.
    result, seen = run_recorded(exact_scenario(3.0, motion="follow", latency_s=head_latency_s))
    truth, measured = truth_and_measured_in_base(result, seen)
    assert len(seen) > 40
    assert np.abs(measured - truth).max() < 1e-9


def test_occlusion_is_checked_from_where_the_head_puts_the_camera() -> None:
    camera = StereoCamera(VisionConfig(camera_position=(0.0, 0.0, 1.0)), seed=0)
    target = np.array([1.0, 0.0, 1.0])
    # A short upright capsule on the line from (0, 1, 1) to the target, 0.5 m off the line from
    # the configured position.
    occluders = (np.array([[0.5, 0.5, 0.9]]), np.array([[0.5, 0.5, 1.1]]), np.array([0.05]))
    assert not camera.occluded(target, occluders)
    base_from_camera = np.eye(4)
    base_from_camera[:3, 3] = [0.0, 1.0, 1.0]
    camera.place(base_from_camera)
    assert camera.occluded(target, occluders)


# ---- 2. tracking with a moving head is as good as with the fixed camera ----


def test_tracking_with_a_moving_head_is_close_to_the_fixed_camera() -> None:
    with_head = shipped_scenario("head_follow").with_overrides(duration_s=15.0)
    fixed = replace(with_head, head=HeadConfig())
    m_head, m_fixed = metrics(simulate(with_head)), metrics(simulate(fixed))
    assert m_head["outcome"] == m_fixed["outcome"] == "handed_over"
    rms_head, rms_fixed = m_head["tracking_error_m"]["rms"], m_fixed["tracking_error_m"]["rms"]
    raw_head, raw_fixed = m_head["raw_measurement_error_m"]["rms"], m_fixed["raw_measurement_error_m"]["rms"]
    print(f"\ntracking RMS: head {rms_head * 1000:.2f} mm, fixed {rms_fixed * 1000:.2f} mm")
    # The noise is the same size in either frame; what differs is which captures it falls on.
    assert abs(rms_head - rms_fixed) < 0.2 * rms_fixed
    assert abs(raw_head - raw_fixed) < 0.2 * raw_fixed


# ---- 3. a wrong or stale arm_from_camera shows as the expected offset ----


def test_a_one_degree_pan_error_offsets_measurements_by_distance_times_tan_one_degree() -> None:
    bias_rad = math.radians(1.0)
    scenario = exact_scenario(
        3.0, motion="sinusoid", pan_amplitude_rad=0.3, pan_period_s=3.0, pan_bias_rad=bias_rad
    )
    result, seen = run_recorded(scenario)
    truth, measured = truth_and_measured_in_base(result, seen)
    assert len(seen) > 40
    # The chain believes the head is panned 1 degree further: it sees the world turned by 1 degree
    # about the pan axis.
    np.testing.assert_allclose(measured, rotated_about_pan_axis(truth, bias_rad), atol=1e-9)
    offset = np.linalg.norm(measured - truth, axis=1)
    r = radius_from_pan_axis(truth)
    # distance * tan(1 deg) is the small-angle offset; the exact one is the chord 2 r sin(0.5 deg).
    tolerance = r * (math.tan(bias_rad) - 2.0 * math.sin(0.5 * bias_rad)) + 1e-9
    assert np.all(np.abs(offset - r * math.tan(bias_rad)) <= tolerance)
    assert np.abs(measured[:, 2] - truth[:, 2]).max() < 1e-9  # about a vertical axis: no height error
    mm = offset * 1000
    print(f"\n1 deg pan error: offset {mm.min():.2f}-{mm.max():.2f} mm at r = {r.mean():.3f} m")


@pytest.mark.parametrize("stamp_error_s", [0.0, 0.02, -0.03])
def test_a_stale_reading_while_panning_offsets_by_pan_rate_times_delay_times_distance(
    stamp_error_s: float,
) -> None:
    amplitude_rad, period_s = 0.3, 3.0
    scenario = exact_scenario(
        3.0,
        motion="sinusoid",
        pan_amplitude_rad=amplitude_rad,
        pan_period_s=period_s,
        reading_stamp_error_s=stamp_error_s,
    )
    result, seen = run_recorded(scenario)
    truth, measured = truth_and_measured_in_base(result, seen)
    assert len(seen) > 40
    t = np.array([m.t_s for m in seen])
    omega = 2.0 * math.pi / period_s
    # A reading stamped t was taken at t - stamp_error: the chain uses the pan of that instant.
    pan_error = amplitude_rad * (np.sin(omega * (t - stamp_error_s)) - np.sin(omega * t))
    np.testing.assert_allclose(measured, rotated_about_pan_axis(truth, pan_error), atol=1e-9)
    offset = np.linalg.norm(measured - truth, axis=1)
    r = radius_from_pan_axis(truth)
    pan_rate = amplitude_rad * omega * np.cos(omega * t)
    # rate x delay x distance, to within the pan's curvature over the delay and the chord.
    tolerance = r * (0.5 * amplitude_rad * omega**2 * stamp_error_s**2 + np.abs(pan_error) ** 3 / 24.0) + 1e-9
    assert np.all(np.abs(offset - np.abs(pan_rate) * abs(stamp_error_s) * r) <= tolerance)
    if stamp_error_s != 0.0:
        # It is large enough to matter for a grasp: about a centimetre at the fastest pan.
        assert offset.max() > 0.5 * amplitude_rad * omega * abs(stamp_error_s) * r.min()
    print(f"\nstamp error {stamp_error_s * 1000:.0f} ms: largest offset {offset.max() * 1000:.2f} mm")


# ---- 4. bad head keys name the key ----


@pytest.mark.parametrize(
    ("text", "key", "words"),
    [
        ('[head]\nmotion = "follow"\nlatency_s = nan\n', "head.latency_s", "must be finite, got nan"),
        ('[head]\nmotion = "follow"\nlatency_s = -0.01\n', "head.latency_s", "got -0.01"),
        ('[head]\nmotion = "follow"\nmax_speed_rad_s = "fast"\n', "head.max_speed_rad_s", "got str 'fast'"),
        ('[head]\nmotion = "follow"\nmax_speed_rad_s = 0.0\n', "head.max_speed_rad_s", "must be in (0.0"),
        ('[head]\nmotion = "follow"\npan_bias_rad = true\n', "head.pan_bias_rad", "got bool True"),
        ('[head]\nmotion = "follow"\nfollow_gain_per_s = inf\n', "head.follow_gain_per_s", "must be finite"),
        ('[head]\nmotion = "sinusoid"\npan_period_s = [1.0]\n', "head.pan_period_s", "must be a number"),
        ('[head]\nmotion = "nod"\n', "head.motion", "must be one of"),
        ("[head]\nmotion = 1\n", "head.motion", "got 1"),
        ('[head]\nmotion = "follow"\nyaw = 0.1\n', "head.yaw", "unknown key"),
        ("[head]\npan_bias_rad = 0.01\n", "head.pan_bias_rad", "no effect without a head"),
        (
            '[head]\nmotion = "sinusoid"\npan_amplitude_rad = 1.0\npan_period_s = 1.0\n',
            "head.pan_amplitude_rad",
            "exceeds head.max_speed_rad_s",
        ),
        (
            '[vision]\nlatency_s = 0.5\n[head]\nmotion = "follow"\n',
            "head.latency_s",
            "at most 14 control cycles",
        ),
        ("head = 3\n", "head", "must be a table"),
    ],
)
def test_bad_head_values_name_the_key(text: str, key: str, words: str) -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(tomllib.loads(text))
    assert info.value.key == key
    assert str(info.value).startswith(f"{key}: ")
    assert words in str(info.value)
    assert isinstance(info.value, ValueError)


def test_head_scenarios_round_trip_and_headless_files_have_no_head_table() -> None:
    s = shipped_scenario("head_follow")
    assert s.head.motion == "follow" and s.head.latency_s == 0.02
    assert parse_scenario(tomllib.loads(dump_scenario(s)), name=s.name) == s
    headless = dump_scenario(shipped_scenario("nominal"))
    assert "[head]" not in headless
    assert parse_scenario(tomllib.loads(headless), name="nominal") == shipped_scenario("nominal")


# ---- campaigns can draw heads ----


def test_a_distribution_draws_heads_with_their_keys_and_none_without() -> None:
    d = parse_distribution(
        {
            "head": {
                "motion": {"choices": ["none", "follow", "sinusoid"]},
                "latency_s": {"range": [0.0, 0.04]},
                "pan_amplitude_rad": {"range": [0.0, 0.4]},
                "pan_bias_rad": 0.01,
            }
        }
    )
    draws = [d.draw(5, i) for i in range(60)]
    motions = {s.head.motion for s in draws}
    assert motions == {"none", "follow", "sinusoid"}
    for s in draws:
        if s.head.motion == "none":
            assert s.head == HeadConfig()
        else:
            assert 0.0 <= s.head.latency_s <= 0.04 and 0.0 <= s.head.pan_amplitude_rad <= 0.4
            assert s.head.pan_bias_rad == 0.01
            assert parse_scenario(tomllib.loads(dump_scenario(s)), name=s.name) == s
    assert [d.draw(5, i) for i in range(60)] == draws


@pytest.mark.parametrize(
    ("head", "key"),
    [
        ({"latency_s": 0.02}, "head.latency_s"),
        ({"motion": "none", "pan_bias_rad": 0.1}, "head.pan_bias_rad"),
        ({"motion": "follow", "latency_s": {"range": [-0.1, 0.02]}}, "head.latency_s"),
        ({"motion": {"choices": ["follow", "nod"]}}, "head.motion"),
    ],
)
def test_a_bad_head_distribution_names_the_key(head: dict, key: str) -> None:
    with pytest.raises(DistributionError) as info:
        parse_distribution({"head": head})
    assert info.value.key == key
