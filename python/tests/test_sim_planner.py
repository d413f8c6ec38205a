"""The simulation's controller adapter plans its joint motions with the controller's real
planner (RRT-Connect around the table and the person) instead of straight lines."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402, F401  (a broken install must fail, not skip)
import numpy as np
import pytest
from lissom import collision, robot  # noqa: E402
from lissom.controller import Observation  # noqa: E402
from lissom.sim.drivers import DriverConfig
from lissom.sim.scene import ARM_MOUNT_HEIGHT_M, static_boxes_in_base  # noqa: E402
from lissom.sim.task import ControllerDriver  # noqa: E402


def table_world() -> collision.World:
    """The table in the controller's (arm base) frame, independent of the adapter's copy."""
    world = collision.World(robot.lwr4())
    for center, half in static_boxes_in_base():
        world.add_box(center=center - [0.0, 0.0, ARM_MOUNT_HEIGHT_M], half_extents_m=half)
    return world


def driver(**kw) -> ControllerDriver:
    d = ControllerDriver(robot.lwr4(), cycle_s=0.01, tcp_from_flange_m=0.125, config=DriverConfig(**kw))
    d.controller.step(Observation(t_s=0.0, q=d.q_home, qd=np.zeros(7)))
    return d


def goal_behind_the_table(world: collision.World, home: np.ndarray, margin_m: float) -> np.ndarray:
    """A seeded search for a clear goal whose straight joint line from ``home`` hits the table."""
    rng = np.random.default_rng(5)
    arm = robot.lwr4()
    limits = arm.joint_limits
    lo, hi = limits["position_min"] * 0.8, limits["position_max"] * 0.8
    margins = collision.Margins(obstacle_m=margin_m)
    for _ in range(2000):
        goal = rng.uniform(lo, hi)
        clear = world.clearance(goal).obstacles
        if clear is None or clear.distance_m < margin_m + 0.05:
            continue
        if not world.sweep_path(np.array([home, goal]), margins=margins).is_clear:
            return goal
    raise AssertionError("no goal behind the table found")


def test_the_adapter_plans_around_the_table_where_the_straight_line_hits_it():
    d = driver()
    assert d.controller.has_planner
    world = table_world()
    margin = d.config.planner_obstacle_margin_m
    goal = goal_behind_the_table(world, d.q_home, margin)
    d._plan_to(goal)
    plan = d.pending_plan
    assert plan is not None and plan.n_pieces >= 2
    assert d.plan_events and d.plan_events[-1][1].startswith("rrt_connect")
    samples = [plan.sample(t)[0] for t in np.linspace(0.0, plan.duration_s, 1000)]
    closest = min(world.clearance(q).obstacles.distance_m for q in samples)
    assert closest >= margin - 1e-9, closest
    np.testing.assert_allclose(samples[-1], goal, atol=1e-9)
    # The straight-line adapter (the former behaviour) goes through the table's margin.
    s = driver(planner="straight")
    assert not s.controller.has_planner
    s._plan_to(goal)
    straight = [s.pending_plan.sample(t)[0] for t in np.linspace(0.0, s.pending_plan.duration_s, 1000)]
    assert min(world.clearance(q).obstacles.distance_m for q in straight) < margin


def test_an_unknown_planner_name_is_an_error():
    with pytest.raises(ValueError, match="planner"):
        driver(planner="prm")
