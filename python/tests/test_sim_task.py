"""The paper's architecture in the simulated hand-over (python/lissom/sim/task.py): the main
trajectory cut into primitives by the controller's cost maps, the grasp followed in the moving
object frame (mode 2), and the retreat switched to at a future t1 (mode 3)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402, F401  (a broken install must fail, not skip)
import numpy as np
import pytest
from lissom import robot  # noqa: E402
from lissom.sim.grasp import GRASP_POINT_ABOVE_CENTER_M  # noqa: E402
from lissom.sim.run import RunResult, simulate  # noqa: E402
from lissom.sim.scenario import shipped_scenario  # noqa: E402
from lissom.sim.task import TaskPhase  # noqa: E402

_cache: dict[str, RunResult] = {}


def run(name: str) -> RunResult:
    if name not in _cache:
        _cache[name] = simulate(shipped_scenario(name), "controller")
    return _cache[name]


def runs_of(values: list) -> list:
    """Consecutive duplicates collapsed: the order things happened in."""
    out: list = []
    for v in values:
        if not out or out[-1] != v:
            out.append(v)
    return out


@pytest.mark.parametrize("name", ["nominal", "fast_hand"])
def test_the_segmented_task_runs_the_modes_in_the_papers_order(name: str) -> None:
    r = run(name)
    assert r.outcome == "handed_over"
    log = r.log
    phases = runs_of(log["primitive"])
    # The task's phases, in order (a stop may repeat one, never reorder them).
    order = [p.value for p in (TaskPhase.APPROACH, TaskPhase.CLOSE, TaskPhase.HOLD, TaskPhase.RETREAT)]
    firsts = [phases.index(p) for p in order]
    assert firsts == sorted(firsts), phases
    # The approach is the controller's three primitives (figure 7, left): the joint segment in
    # the robot frame, mode 1 toward the entry point in the object frame, mode 2 in the object
    # frame.
    approach = [
        (m, f) for m, f, p in zip(log["mode"], log["frame"], log["primitive"], strict=True) if p == "approach"
    ]
    seen = runs_of(approach)
    expected = [
        ("trajectory_tracking", "robot"),
        ("target_tracking", "object"),
        ("trajectory_tracking", "object"),
    ]
    positions = [seen.index(e) for e in expected]
    assert positions == sorted(positions), seen
    # The retreat: the pending switch (mode 3) first, then the new trajectory in the robot frame.
    retreat = runs_of([m for m, p in zip(log["mode"], log["primitive"], strict=True) if p == "retreat"])
    assert retreat[0] == "trajectory_switch", retreat
    assert "trajectory_tracking" in retreat[1:], retreat
    # The speed factor and the cost are logged every cycle.
    assert np.all((log["speed_factor"] >= 0.0) & (log["speed_factor"] <= 1.0))
    assert np.all((log["cost"] >= 0.0) & (log["cost"] <= 1.0)) and log["cost"].max() > 0.0


def _point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    s = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + s[:, None] * ab), axis=1)


def test_mode_2_keeps_the_tool_on_the_grasp_path_in_the_moving_object_frame() -> None:
    """In the object frame the grasp approach is the straight line from where it starts to the
    grasp point; the tool stays near it while the object (the swaying hand) moves much more."""
    r = run("nominal")
    log = r.log
    mask = np.array(
        [m == "trajectory_tracking" and f == "object" for m, f in zip(log["mode"], log["frame"], strict=True)]
    )
    assert mask.sum() >= 20
    # The tool point in the object's true frame (axes parallel to the base: position-only
    # vision), both from the simulator's truth.
    tool_in_object = log["tcp_meas"][mask] - log["target_truth"][mask]
    start, end = tool_in_object[0], np.array([0.0, 0.0, GRASP_POINT_ABOVE_CENTER_M])
    error = _point_segment_distance(tool_in_object, start, end)
    moved = np.linalg.norm(log["target_truth"][mask] - log["target_truth"][mask][0], axis=1).max()
    print(
        f"\nmode 2: tool off the object-frame path max {error.max() * 1000:.1f} mm,"
        f" object moved {moved * 1000:.1f} mm"
    )
    assert moved > 0.02
    assert error.max() < 0.5 * moved


def test_the_retreat_switch_at_t1_is_continuous() -> None:
    """Across the cycle where the retreat's plan takes over, the commanded motion integrates
    like every other cycle (constant jerk within a cycle): no jump in position, velocity or
    acceleration beyond round-off."""
    r = run("nominal")
    log = r.log
    modes = log["mode"]
    switch = next(
        k
        for k in range(1, len(modes))
        if modes[k - 1] == "trajectory_switch" and modes[k] != "trajectory_switch"
    )
    dt = r.scenario.run.control_cycle_s
    q, qd, qdd = log["q_cmd"], log["qd_cmd"], log["qdd_cmd"]
    jerk = (qdd[1:] - qdd[:-1]) / dt
    q_res = np.abs(q[1:] - (q[:-1] + qd[:-1] * dt + qdd[:-1] * dt**2 / 2 + jerk * dt**3 / 6)).max(axis=1)
    qd_res = np.abs(qd[1:] - (qd[:-1] + (qdd[:-1] + qdd[1:]) * dt / 2)).max(axis=1)
    # The per-cycle acceleration change against the jerk limit: a jump would exceed it.
    jmax = np.asarray(robot.lwr4().joint_limits["jerk_max"])
    qdd_step = (np.abs(qdd[1:] - qdd[:-1]) / (jmax * dt)).max(axis=1)
    around = slice(switch - 2, switch + 2)
    moving = np.abs(qd[1:]).max(axis=1) > 1e-3
    print(
        f"\nswitch at {log['t_s'][switch]:.2f} s: position residual {q_res[around].max():.2e} rad"
        f" (other moving cycles {q_res[moving].max():.2e}), velocity {qd_res[around].max():.2e} rad/s,"
        f" acceleration step {qdd_step[around].max():.3f} of the jerk limit"
    )
    assert q_res[around].max() <= q_res[moving].max() + 1e-9
    assert qd_res[around].max() <= qd_res[moving].max() + 1e-9
    assert qdd_step[around].max() <= 1.0 + 1e-9


def test_the_tool_lag_is_found_beyond_a_second_and_over_the_grasp_window_only() -> None:
    from lissom.sim.metrics import TOOL_LAG_MAX_S, estimate_lag_s

    # A follower 1.2 s behind a sway (the former 1 s search window capped such an answer).
    t = np.arange(0.0, 6.0, 0.01)
    truth = np.stack([0.1 * np.sin(2.0 * t), 0.05 * np.cos(1.3 * t), 0.02 * t], axis=1)
    delayed = np.stack(
        [0.1 * np.sin(2.0 * (t - 1.2)), 0.05 * np.cos(1.3 * (t - 1.2)), 0.02 * (t - 1.2)], axis=1
    )
    assert abs(estimate_lag_s(t, truth, delayed, max_lag_s=TOOL_LAG_MAX_S) - 1.2) < 0.011
    # In a run: the window ends at the grasp and lies within the last 2 s before it.
    from lissom.sim.metrics import TOOL_WINDOW_S, tool_tracking_mask

    r = run("nominal")
    window = tool_tracking_mask(r)
    grasp = next(e["t_s"] for e in r.events if e["kind"] == "grasp")
    times = r.log["t_s"][window]
    assert len(times) > 50
    assert times.max() < grasp and times.min() >= grasp - TOOL_WINDOW_S - 1e-9
