"""`otg.plan` through intermediate waypoints (``Problem(waypoints=...)``).

On seeded random problems (``otg_waypoint_problems``; count per family from
``LISSOM_WAYPOINT_TRIALS``, default 30): every waypoint is passed within 1e-9 (sampled at the
trajectory's own waypoint times and at the segments' knots), position, velocity and
acceleration are continuous across every joint, the limits hold at dense sampling and the final
state is reached (``otg_families.check_trajectory``), and the duration is no longer than
resting at every waypoint and no shorter than Ruckig's straight trajectory (a lower bound).
One summary line per family is printed (``pytest -s``).
"""

from __future__ import annotations

import os
import re

import lissom
import numpy as np
import pytest
import ruckig  # noqa: E402
from lissom import otg
from otg_families import check_trajectory
from otg_waypoint_problems import draw, ruckig_straight_s, stop_at_each_s

TRIALS = int(os.environ.get("LISSOM_WAYPOINT_TRIALS", "30"))
SEED = 20261214


def check_waypoints(kw: dict, waypoints: np.ndarray, trajectory: otg.Trajectory) -> None:
    k, dofs = waypoints.shape
    times = trajectory.waypoint_times_s
    assert times.shape == (k,)
    assert np.all(np.diff(np.concatenate([[0.0], times, [trajectory.duration_s]])) >= 0.0)
    # Every waypoint, found by sampling the trajectory at the time it says it passes it.
    P, V, A = trajectory.sample(times)
    assert np.max(np.abs(P - waypoints), initial=0.0) <= 1e-9 * (1.0 + np.max(np.abs(waypoints)))
    np.testing.assert_allclose(V, trajectory.waypoint_velocities, rtol=0, atol=1e-9)
    # Continuity across each joint: the states just before and just after differ by O(eps).
    eps = 1e-7
    before = trajectory.sample(times - eps)
    after = trajectory.sample(times + eps)
    jmax, amax = np.asarray(kw["max_jerk"]), np.asarray(kw["max_acceleration"])
    vmax = np.asarray(kw["max_velocity"])
    assert np.all(np.abs(after[2] - before[2]) <= 2 * eps * jmax * (1 + 1e-6) + 1e-9)
    assert np.all(np.abs(after[1] - before[1]) <= 2 * eps * amax * (1 + 1e-6) + 1e-9)
    assert np.all(np.abs(after[0] - before[0]) <= 2 * eps * vmax * (1 + 1e-6) + 1e-9)
    # The concatenated constant-jerk pieces integrate to the knots, through every waypoint.
    for j in range(dofs):
        durations, jerks = trajectory.segments(j)
        p, v, a = trajectory.knots(j)
        assert len(p) == len(durations) + 1
        for i, (t, jerk) in enumerate(zip(durations, jerks, strict=True)):
            assert abs(jerk) <= jmax[j] * (1 + 1e-12)
            p_next = p[i] + t * (v[i] + t * (a[i] / 2 + t * jerk / 6))
            assert abs(p_next - p[i + 1]) <= 1e-9 * (1 + abs(p[i + 1]))
        for w in waypoints[:, j]:
            assert np.min(np.abs(p - w)) <= 1e-9 * (1 + abs(w)), f"waypoint {w} is no knot of DoF {j}"


@pytest.mark.parametrize(
    ("family", "rest", "synchronization"),
    [
        ("along", False, "time"),
        ("along", True, "time"),
        ("zigzag", False, "time"),
        ("along", False, "phase"),
        ("along", True, "phase"),
        ("along", False, "time_if_necessary"),
        ("zigzag", True, "none"),
    ],
)
def test_random_waypoint_problems(family: str, rest: bool, synchronization: str) -> None:
    rng = np.random.default_rng([SEED, hash((family, rest, synchronization)) % 2**32])
    to_stop, to_straight = [], []
    for trial in range(TRIALS):
        dofs = 1 + trial % 7
        k = 1 + trial % 5
        kw, waypoints = draw(rng, dofs, k, family, rest)
        kw["synchronization"] = synchronization
        trajectory = otg.plan(otg.Problem(**kw, waypoints=waypoints))
        check = check_trajectory(kw, trajectory, samples=2048)
        assert check.ok(), (check, repr(otg.Problem(**kw, waypoints=waypoints)))
        check_waypoints(kw, waypoints, trajectory)
        stop = stop_at_each_s(kw, waypoints)
        assert trajectory.duration_s <= stop * (1 + 1e-12)
        to_stop.append(trajectory.duration_s / stop)
        if synchronization in ("time", "phase"):
            straight = ruckig_straight_s(kw, ruckig)
            assert trajectory.duration_s >= straight * (1 - 1e-9), repr(
                otg.Problem(**kw, waypoints=waypoints)
            )
            to_straight.append(trajectory.duration_s / straight)
    print(
        f"\n{family} rest={rest} {synchronization}: duration / stop-at-each mean {np.mean(to_stop):.3f} "
        f"median {np.median(to_stop):.3f}"
        + (f"; / straight (ruckig) mean {np.mean(to_straight):.3f}" if to_straight else "")
    )
    # Passing through is the point: on average it must beat stopping at every waypoint.
    assert np.mean(to_stop) < (0.95 if family == "along" else 1.0)


def problem_kw() -> dict:
    return {
        "current_position": [0.0, 0.0, 0.0],
        "target_position": [3.0, -1.0, 2.0],
        "max_velocity": [1.0, 2.0, 1.5],
        "max_acceleration": [2.0, 2.0, 3.0],
        "max_jerk": [10.0, 8.0, 9.0],
    }


WAYPOINTS = np.array([[1.0, -0.5, 0.5], [2.0, -0.6, 1.5]])


def test_waypoints_round_trip_and_shorten_the_stop_at_each() -> None:
    problem = otg.Problem(**problem_kw(), waypoints=WAYPOINTS)
    np.testing.assert_array_equal(problem.waypoints, WAYPOINTS)
    assert eval(repr(problem), {"Problem": otg.Problem, "float": float}) == problem
    trajectory = otg.plan(problem)
    assert trajectory.waypoint_velocities.shape == (2, 3)
    # Every DoF keeps its direction at both waypoints here: none stops there.
    assert np.all(np.abs(trajectory.waypoint_velocities[:, 0]) > 0.1)
    assert trajectory.duration_s < 0.9 * stop_at_each_s(problem_kw(), WAYPOINTS)
    extrema = trajectory.position_extrema()
    P, _, _ = trajectory.sample(np.linspace(0.0, trajectory.duration_s, 4001))
    assert np.all(extrema["max"] >= P.max(axis=0) - 1e-12)
    assert np.all(extrema["min"] <= P.min(axis=0) + 1e-12)
    # Removing the waypoints gives the plain trajectory again.
    problem.waypoints = None
    assert otg.plan(problem).duration_s == otg.plan(otg.Problem(**problem_kw())).duration_s
    assert otg.plan(problem).waypoint_times_s.shape == (0,)
    problem.waypoints = np.zeros((0, 3))
    assert otg.plan(problem).duration_s == otg.plan(otg.Problem(**problem_kw())).duration_s


@pytest.mark.parametrize(
    ("waypoints", "needle"),
    [
        (np.zeros((2, 4)), "shape (k, 3)"),
        (np.zeros(3), "shape (k, 3)"),
        (np.zeros((17, 3)), "at most 16"),
        ([[0.0, np.nan, 0.0]], "waypoints[0][1] = NaN"),
        ([[0.0, 1.0, np.inf]], "is not finite"),
        ("abc", "waypoints"),
    ],
)
def test_bad_waypoints_name_the_field(waypoints: object, needle: str) -> None:
    with pytest.raises(lissom.InvalidInputError, match=re.escape(needle)) as err:
        otg.Problem(**problem_kw(), waypoints=waypoints)
    assert err.value.field == "waypoints"
    assert isinstance(err.value, ValueError)


def test_waypoints_need_position_control_and_no_generator() -> None:
    kw = problem_kw()
    with pytest.raises(lissom.InvalidInputError, match="control_interface") as err:
        otg.Problem(**kw, control_interface="velocity", waypoints=WAYPOINTS)
    assert err.value.field == "waypoints"
    problem = otg.Problem(**kw, waypoints=WAYPOINTS)
    with pytest.raises(lissom.InvalidInputError, match="Generator") as err:
        otg.Generator(dofs=3).update(problem)
    assert err.value.field == "waypoints"
    # A value set after construction is checked when planning.
    problem.waypoints = [[0.0, np.nan, 0.0]]
    with pytest.raises(lissom.InvalidInputError, match="not finite"):
        otg.plan(problem)


def test_discrete_durations_and_minimum_duration_through_waypoints() -> None:
    problem = otg.Problem(
        **problem_kw(), waypoints=WAYPOINTS, duration_discretization="discrete", cycle_s=0.01
    )
    trajectory = otg.plan(problem)
    for t in [*trajectory.waypoint_times_s, trajectory.duration_s]:
        assert abs(t / 0.01 - round(t / 0.01)) < 1e-9
    slow = otg.Problem(**problem_kw(), waypoints=WAYPOINTS, minimum_duration_s=2 * trajectory.duration_s)
    assert otg.plan(slow).duration_s == pytest.approx(2 * trajectory.duration_s, rel=1e-12)


def test_plan_batch_through_waypoints_matches_plan_row_by_row() -> None:
    """``plan_batch(waypoints=...)`` plans each row as ``plan`` does, to the same bit, with
    per-row ``(n, k, dofs)`` waypoints, shared ``(k, dofs)`` ones, and position limits."""
    rng = np.random.default_rng(20261215)
    n, dofs, k = 6, 3, 2
    rows = [draw(rng, dofs, k, "along", rest=False) for _ in range(n)]
    fields = ("current_position", "current_velocity", "current_acceleration", "target_position")
    fields += ("target_velocity", "target_acceleration", "max_velocity", "max_acceleration", "max_jerk")
    batch = {f: np.array([kw[f] for kw, _ in rows]) for f in fields}
    waypoints = np.array([w for _, w in rows])
    durations, codes, trajectories = otg.plan_batch(**batch, waypoints=waypoints, trajectories=True)
    for i, (kw, w) in enumerate(rows):
        one = otg.plan(otg.Problem(**kw, waypoints=w))
        assert codes[i] == 0 and durations[i] == one.duration_s, (i, codes[i], durations[i], one.duration_s)
        check_waypoints(kw, w, trajectories[i])
        assert np.array_equal(trajectories[i].waypoint_times_s, one.waypoint_times_s)
        assert np.array_equal(trajectories[i].waypoint_velocities, one.waypoint_velocities)
    # Shared waypoints and position limits that hold them all.
    shared = waypoints[0]
    lo, hi = np.full(dofs, -500.0), np.full(dofs, 500.0)
    durations, codes = otg.plan_batch(**batch, waypoints=shared, min_position=lo, max_position=hi)
    for i, (kw, _) in enumerate(rows):
        one = otg.plan(otg.Problem(**kw, waypoints=shared, min_position=lo, max_position=hi))
        assert codes[i] == 0 and durations[i] == one.duration_s
    # Without waypoints the same call plans straight to the target: shorter or equal.
    straight, _ = otg.plan_batch(**batch)
    assert np.all(straight <= durations * (1 + 1e-12))


def test_plan_batch_waypoints_bad_shape_and_failed_rows() -> None:
    rng = np.random.default_rng(7)
    kw, w = draw(rng, 2, 1, "along", rest=True)
    batch = {f: np.array([v, v]) for f, v in kw.items() if isinstance(v, np.ndarray) and v.shape == (2,)}
    with pytest.raises(lissom.InvalidInputError, match="waypoints"):
        otg.plan_batch(**batch, waypoints=np.zeros((3, 1, 2)))
    with pytest.raises(lissom.InvalidInputError, match="waypoints"):
        otg.plan_batch(**batch, waypoints=np.zeros((1, 3)))
    # A NaN waypoint fails its row only, as invalid input.
    rows = np.array([w, w])
    rows[1, 0, 0] = np.nan
    durations, codes = otg.plan_batch(**batch, waypoints=rows)
    assert codes[0] == 0 and np.isfinite(durations[0])
    assert codes[1] == otg.ResultCode.INVALID_INPUT and np.isnan(durations[1])
