"""lissom.collision: distances against hand-computed cases, the swept checks, and errors."""

from __future__ import annotations

import math

import lissom
import numpy as np
import pytest
from lissom import collision, robot

UPRIGHT = np.zeros(7)


def lwr4_world() -> collision.World:
    return collision.World(robot.lwr4())


def test_capsule_obstacle_distance_next_to_the_upright_arm() -> None:
    world = lwr4_world()
    assert world.add_capsule(a_in_world=[0.5, 0.0, 0.0], b_in_world=[0.5, 0.0, 2.0], radius_m=0.1) == 0
    c = world.clearance(UPRIGHT)
    # The upright arm's axis is x = y = 0 and its thickest capsules have radius 0.07.
    assert c.obstacles is not None
    assert c.obstacles.distance_m == pytest.approx(0.5 - 0.1 - 0.07, abs=1e-9)
    assert (c.obstacles.other_kind, c.obstacles.other) == ("obstacle", 0)
    assert c.human is None and c.self_collision is None
    assert not c.in_contact


def test_person_in_front_is_closest_at_the_torso() -> None:
    world = lwr4_world()
    world.set_human(collision.HumanJoints.standing(0.6, 0.0))
    c = world.clearance(UPRIGHT)
    assert c.human is not None
    # Link 4's top end (z = 0.9055, radius 0.07) to the torso's bottom end (x = 0.6, z = 0.95,
    # radius 0.17).
    expected = math.hypot(0.6, 0.95 - 0.9055) - 0.17 - 0.07
    assert c.human.distance_m == pytest.approx(expected, abs=1e-9)
    assert (c.human.link, c.human.other_kind, c.human.other) == (4, "human", "torso")
    assert c.human.point_on_other_in_world[0] == pytest.approx(0.6 - 0.17 * 0.6 / math.hypot(0.6, 0.0445))
    names = [part for part, *_ in world.human_capsules()]
    assert names == list(collision.BODY_PART_NAMES) and len(names) == 8
    world.set_human(None)
    assert world.clearance(UPRIGHT).human is None


def test_penetration_is_a_negative_distance_and_contact() -> None:
    world = lwr4_world()
    world.add_box(center=[0.0, 0.0, 0.6], half_extents_m=[0.3, 0.3, 0.02])
    c = world.clearance(UPRIGHT)
    assert c.obstacles is not None and c.in_contact
    # Link 3 (z 0.5105..0.7105, radius 0.07) runs through the slab (z 0.58..0.62): the
    # shortest push is up, until its bottom end clears the top face, plus the radius.
    assert c.obstacles.distance_m == pytest.approx(-((0.62 - 0.5105) + 0.07), abs=1e-9)


def test_self_collision_is_reported_only_when_asked() -> None:
    world = lwr4_world()
    assert (1, 3) in world.self_collision_pairs
    # Links 5 and 7 overlap around the short link 6 by construction: not a pair.
    assert (5, 7) not in world.self_collision_pairs
    c = world.clearance(UPRIGHT, check_self=True)
    assert c.self_collision is not None and c.self_collision.other_kind == "link"
    assert c.self_collision.distance_m > 0.0
    assert world.clearance(UPRIGHT).self_collision is None


def test_sweep_catches_a_pole_the_endpoints_miss() -> None:
    world = lwr4_world()
    world.add_capsule(a_in_world=[0.6, 0.0, 0.0], b_in_world=[0.6, 0.0, 1.5], radius_m=0.05)
    # Leaning forward and turning from -90 to +90 degrees about the base sweeps through +x.
    start = np.array([-math.pi / 2, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    goal = np.array([math.pi / 2, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    margins = collision.Margins(obstacle_m=0.02)
    for q in (start, goal):
        assert world.sweep_path(q[None, :], margins=margins).is_clear
        assert world.clearance(q).min_distance_m > 0.3
    report = world.sweep_path(np.stack([start, goal]), margins=margins)
    assert not report.is_clear and report.first_violation is not None
    v = report.first_violation
    assert (v.other_kind, v.other) == ("obstacle", 0)
    # The violation is never reported after the first densely sampled one.
    first = next(
        s
        for s in np.linspace(0.0, 1.0, 2001)
        if world.clearance(start + s * (goal - start)).min_distance_m < 0.02
    )
    assert v.at <= first + 1e-12
    assert v.at >= first - 2.0 / 64.0


def test_trajectory_sweep_with_a_python_callable() -> None:
    world = lwr4_world()
    world.add_capsule(a_in_world=[0.6, 0.0, 0.0], b_in_world=[0.6, 0.0, 1.5], radius_m=0.05)
    arm = robot.lwr4()
    vmax = float(arm.joint_limits["velocity_max"][0])
    amax = float(arm.joint_limits["acceleration_max"][0])
    # q0(t) = -pi/2 + A (1 - cos(w t)) keeps |qd| <= A w <= vmax and |qdd| <= A w^2 <= amax.
    amplitude = math.pi / 2
    w = min(vmax / amplitude, math.sqrt(amax / amplitude))

    def trajectory(t: float) -> np.ndarray:
        q = np.array([0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        q[0] = -math.pi / 2 + amplitude * (1.0 - math.cos(w * t))
        return q

    duration = math.pi / w
    clear = world.sweep_trajectory(trajectory, t_start_s=0.0, horizon_s=0.2 * duration, step_s=0.05)
    assert clear.is_clear and clear.min_slack_m > 0.0
    hit = world.sweep_trajectory(trajectory, t_start_s=0.0, horizon_s=duration, step_s=0.25)
    assert hit.first_violation is not None
    first = next(
        t for t in np.linspace(0.0, duration, 2001) if world.clearance(trajectory(t)).min_distance_m < 0.02
    )
    assert hit.first_violation.at <= first

    def broken(t: float) -> np.ndarray:
        raise RuntimeError("sensor dropped out")

    with pytest.raises(RuntimeError, match="sensor dropped out"):
        world.sweep_trajectory(broken, t_start_s=0.0, horizon_s=1.0, step_s=0.1)


def test_person_speed_makes_the_margin_grow() -> None:
    world = lwr4_world()
    world.set_human(collision.HumanJoints.standing(0.6, 0.0))
    gap = world.clearance(UPRIGHT).min_distance_m
    margins = collision.Margins(human_m=0.05, human_speed_m_s=1.0)
    report = world.sweep_trajectory(
        lambda t: UPRIGHT, t_start_s=0.0, horizon_s=1.0, step_s=0.05, margins=margins
    )
    assert report.first_violation is not None
    # 0.05 + 1.0 t exceeds the gap at t = gap - 0.05; never reported later than that.
    assert gap - 0.05 - 0.05 / 64 - 1e-9 <= report.first_violation.at <= gap - 0.05


def test_bad_input_raises_invalid_input_error() -> None:
    world = lwr4_world()
    with pytest.raises(lissom.InvalidInputError):
        world.clearance([0.0] * 6)
    with pytest.raises(ValueError):
        world.clearance([math.nan] + [0.0] * 6)
    with pytest.raises(lissom.InvalidInputError, match="radius"):
        world.add_capsule(a_in_world=[0, 0, 0], b_in_world=[0, 0, 1], radius_m=-0.1)
    with pytest.raises(lissom.InvalidInputError):
        world.add_box(half_extents_m=[0.1, 0.1, 0.1])
    with pytest.raises(lissom.InvalidInputError):
        world.add_box(center=[0, 0, 0], half_extents_m=[0.1, -0.1, 0.1])
    joints = collision.HumanJoints.standing(0.5, 0.0)
    bad = collision.HumanJoints(**{**joints.__dict__, "elbow_left": np.array([0.5, math.inf, 1.1])})
    with pytest.raises(lissom.InvalidInputError, match="elbow_left"):
        world.set_human(bad)
    with pytest.raises(lissom.InvalidInputError, match="step_s"):
        world.sweep_trajectory(lambda t: UPRIGHT, t_start_s=0.0, horizon_s=1.0, step_s=0.0)
    with pytest.raises(lissom.InvalidInputError):
        world.sweep_path(np.zeros((2, 6)))
