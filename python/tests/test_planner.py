"""lissom.planner: paths around a box are clear at dense sampling, start and end where asked
and keep the joint limits; timing through the waypoints keeps the limits; bad or unreachable
goals raise typed errors."""

from __future__ import annotations

from collections.abc import Callable

import lissom
import numpy as np
import pytest
from lissom import collision, planner, robot

START = np.array([-1.2, -0.9, 0.0, 0.6, 0.0, -0.5, 0.0])
GOAL = np.array([1.2, -0.9, 0.0, 0.6, 0.0, -0.5, 0.0])
MARGINS = collision.Margins(human_m=0.05, obstacle_m=0.03)


def boxed_world() -> collision.World:
    """A box on the x axis where the leaning LWR-IV's forearm passes when turning straight."""
    world = collision.World(robot.lwr4())
    world.add_box(center=[0.5, 0.0, 0.57], half_extents_m=[0.08, 0.15, 0.1])
    world.set_human(collision.HumanJoints.standing(-0.9, 0.0))
    return world


def densely_clear(world: collision.World, path: np.ndarray, per_segment: int) -> float:
    """Smallest distance over `per_segment` samples of every segment."""
    smallest = np.inf
    for a, b in zip(path[:-1], path[1:], strict=True):
        for s in np.linspace(0.0, 1.0, per_segment):
            c = world.clearance(a + s * (b - a))
            assert c.human is not None and c.obstacles is not None
            smallest = min(
                smallest, c.human.distance_m - MARGINS.human_m, c.obstacles.distance_m - MARGINS.obstacle_m
            )
    return smallest


def test_path_around_a_box_is_clear_at_dense_sampling() -> None:
    world = boxed_world()
    assert not world.sweep_path(np.stack([START, GOAL]), margins=MARGINS).is_clear, (
        "the box must be in the way"
    )
    path = planner.plan_path(world, START, GOAL, seed=7, margins=MARGINS)
    assert path.shape[1] == 7 and path.shape[0] >= 3
    np.testing.assert_array_equal(path[0], START)
    np.testing.assert_array_equal(path[-1], GOAL)
    limits = robot.lwr4().joint_limits
    assert np.all(path >= limits["position_min"]) and np.all(path <= limits["position_max"])
    assert densely_clear(world, path, 200) >= 0.0


def test_seed_reproduces_the_path() -> None:
    world = boxed_world()
    a = planner.plan_path(world, START, GOAL, seed=3, margins=MARGINS)
    b = planner.plan_path(world, START, GOAL, seed=3, margins=MARGINS)
    np.testing.assert_array_equal(a, b)


def test_trajectory_through_the_waypoints(report: Callable[[str, str], None]) -> None:
    world = boxed_world()
    path = planner.plan_path(world, START, GOAL, seed=7, margins=MARGINS)
    arm = robot.lwr4()
    limits = arm.joint_limits
    durations = {}
    for timing in ("pass_through", "stop_at_each"):
        traj = planner.time_parameterize(world, path, timing=timing, margins=MARGINS)
        durations[timing] = traj.duration_s
        t = np.linspace(0.0, traj.duration_s, 3000)
        q, qd, qdd = traj.sample(t)
        np.testing.assert_allclose(q[0], START, atol=1e-12)
        np.testing.assert_allclose(q[-1], GOAL, atol=1e-9)
        assert np.all(np.abs(qd) <= limits["velocity_max"] * (1 + 1e-9))
        assert np.all(np.abs(qdd) <= limits["acceleration_max"] * (1 + 1e-9))
        assert np.all(q >= limits["position_min"]) and np.all(q <= limits["position_max"])
        # Waypoints are passed at their times.
        qw, _, _ = traj.sample(traj.waypoint_times_s)
        np.testing.assert_allclose(qw, path, atol=1e-9)
        for qk in q[::10]:
            c = world.clearance(qk)
            assert c.obstacles is not None and c.obstacles.distance_m >= MARGINS.obstacle_m
    report(
        "planner",
        f"{len(path)} waypoints: pass-through {durations['pass_through']:.3f} s, "
        f"stop-at-each {durations['stop_at_each']:.3f} s",
    )
    assert durations["pass_through"] < durations["stop_at_each"]


def test_goal_in_collision_is_a_typed_error() -> None:
    world = boxed_world()
    # Turned straight at the box: the forearm is inside it.
    inside = np.array([0.0, -0.9, 0.0, 0.6, 0.0, -0.5, 0.0])
    with pytest.raises(planner.GoalInCollisionError) as goal_error:
        planner.plan_path(world, START, inside, seed=1, margins=MARGINS)
    assert goal_error.value.violation["other_kind"] == "obstacle"
    assert isinstance(goal_error.value, planner.PathPlanningError) and isinstance(
        goal_error.value, lissom.LissomError
    )
    with pytest.raises(planner.StartInCollisionError):
        planner.plan_path(world, inside, GOAL, seed=1, margins=MARGINS)


def test_unreachable_goals_are_typed_errors() -> None:
    world = boxed_world()
    beyond = GOAL.copy()
    beyond[1] = -3.0  # joint 2 is limited to +-120 degrees
    with pytest.raises(lissom.InvalidInputError, match="outside the joint limits"):
        planner.plan_path(world, START, beyond, seed=1, margins=MARGINS)
    with pytest.raises(planner.NoPathFoundError) as budget:
        planner.plan_path(world, START, GOAL, seed=1, max_iterations=1, margins=MARGINS)
    assert budget.value.iterations == 1
    with pytest.raises(ValueError):
        planner.plan_path(world, START, GOAL[:6], seed=1)
    with pytest.raises(lissom.InvalidInputError):
        planner.time_parameterize(world, np.stack([START, GOAL]), speed_scale=2.0)
