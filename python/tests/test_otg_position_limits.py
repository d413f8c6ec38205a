"""Position limits against Ruckig's unconstrained optimum, and the Python surface.

For random problems with position limits (``otg_poslim_families``): limits held at dense
sampling and at the trajectory's exact position extrema, target reached within 1e-9, duration
never below Ruckig's unconstrained optimum (a lower bound), and equal to it (and the very same
plan) when the unconstrained trajectory stays inside. ``LISSOM_POSLIM_TRIALS`` sets the count
per family (default 250, about 20 s)::

    LISSOM_POSLIM_TRIALS=100000 .venv/bin/python -m pytest -q -s python/tests/test_otg_position_limits.py
"""

from __future__ import annotations

import os

import lissom
import numpy as np
import pytest
import ruckig  # noqa: E402
from lissom import otg
from otg_poslim_families import KINDS, draw, hardest_reach

TRIALS = int(os.environ.get("LISSOM_POSLIM_TRIALS", "250"))
TOL = 1e-9
SYNC = {
    "time": ruckig.Synchronization.Time,
    "phase": ruckig.Synchronization.Phase,
}


def ruckig_duration(kw: dict, dofs: int, synchronization: str) -> float:
    inp = ruckig.InputParameter(dofs)
    for name in (
        "current_position",
        "current_velocity",
        "current_acceleration",
        "target_position",
        "target_velocity",
        "target_acceleration",
        "max_velocity",
        "max_acceleration",
        "max_jerk",
    ):
        setattr(inp, name, kw[name].tolist())
    inp.synchronization = SYNC[synchronization]
    traj = ruckig.Trajectory(dofs)
    result = ruckig.Ruckig(dofs).calculate(inp, traj)
    assert result in (ruckig.Result.Working, ruckig.Result.Finished), result
    return float(traj.duration)


def worst_excess(kw: dict, trajectory: otg.Trajectory, from_s: float = 0.0) -> float:
    lo, hi = kw["min_position"], kw["max_position"]
    ends = trajectory.profile_durations_s
    times = np.linspace(from_s, trajectory.duration_s, 600)
    p, _, _ = trajectory.sample(times)
    live = times[:, None] <= ends[None, :]
    excess = np.where(live, np.maximum(p - hi, lo - p), -np.inf).max()
    if from_s == 0.0:
        e = trajectory.position_extrema()
        excess = max(excess, float(np.max(e["max"] - hi)), float(np.max(lo - e["min"])))
    return float(excess)


def kinematic_excess(kw: dict, trajectory: otg.Trajectory) -> float:
    """Largest excess over the velocity and acceleration limits at dense samples, relative to
    the limit (each DoF up to its own end; the families' current states keep these limits)."""
    ends = trajectory.profile_durations_s
    times = np.linspace(0.0, trajectory.duration_s, 600)
    _, v, a = trajectory.sample(times)
    live = times[:, None] <= ends[None, :]
    vmax, amax = np.asarray(kw["max_velocity"]), np.asarray(kw["max_acceleration"])
    excess = np.maximum((np.abs(v) - vmax) / vmax, (np.abs(a) - amax) / amax)
    return float(np.where(live, excess, -np.inf).max())


def check_target(kw: dict, trajectory: otg.Trajectory) -> None:
    ends = trajectory.profile_durations_s
    for i, t in enumerate(ends):
        p, v, a = trajectory.at(float(t))
        assert abs(p[i] - kw["target_position"][i]) <= TOL * (1 + abs(kw["target_position"][i]))
        assert abs(v[i] - kw["target_velocity"][i]) <= TOL
        assert abs(a[i] - kw["target_acceleration"][i]) <= TOL


@pytest.mark.parametrize("kind", KINDS)
def test_position_limits_against_ruckig(kind: str, report) -> None:
    rng = np.random.default_rng(20261214 + KINDS.index(kind))
    counts = dict(planned=0, invalid=0, active=0, unavoidable=0, two_sided=0, not_found=0)
    ratios = []
    for _ in range(TRIALS):
        dofs = int(rng.integers(1, 8))
        synchronization = "phase" if rng.uniform() < 0.3 else "time"
        kw = draw(rng, kind, dofs)
        try:
            problem = otg.Problem(**kw, synchronization=synchronization)
        except lissom.InvalidInputError:
            counts["invalid"] += 1
            continue
        free_kw = {k: v for k, v in kw.items() if k not in ("min_position", "max_position")}
        free = otg.plan(otg.Problem(**free_kw, synchronization=synchronization))
        t_ruckig = ruckig_duration(kw, dofs, synchronization)
        # Our unconstrained optimum is Ruckig's (the differential suite checks it widely).
        assert abs(free.duration_s - t_ruckig) <= 1e-9 * max(1.0, t_ruckig)
        counts["planned"] += 1
        free_inside = worst_excess(kw, free) <= TOL
        try:
            trajectory = otg.plan(problem)
        except lissom.PlanningError as e:
            if e.code == otg.ResultCode.POSITION_LIMIT_UNAVOIDABLE and e.two_sided:
                # Both limits in play: no trajectory inside was found, and this one goes out as
                # little as it can; it reports the limit passed farther and how far.
                counts["two_sided"] += 1
                assert not free_inside
                trajectory = e.trajectory
                lo, hi = kw["min_position"][e.dof], kw["max_position"][e.dof]
                assert e.limit in (lo, hi)
                times = np.linspace(0.0, trajectory.duration_s, 2000)
                p = trajectory.sample(times)[0][:, e.dof]
                far = p.max() if e.limit == hi else p.min()
                assert abs(far - e.reach) <= 1e-6 * (1 + abs(e.reach)) + 1e-3 * abs(e.reach - e.limit)
                assert (e.reach - e.limit) * (1 if e.limit == hi else -1) > 0
                assert worst_excess(kw, trajectory, trajectory.position_limit_recovery_s) <= TOL
                assert kinematic_excess(kw, trajectory) <= TOL
                check_target(kw, trajectory)
                continue
            if e.code == otg.ResultCode.POSITION_LIMIT_UNAVOIDABLE:
                counts["unavoidable"] += 1
                assert not free_inside
                assert not e.two_sided
                trajectory = e.trajectory
                # The oracle agrees that the hardest brake crosses some DoF's limit.
                crosses = False
                for i in range(dofs):
                    lo_r, hi_r = hardest_reach(
                        kw["current_position"][i],
                        kw["current_velocity"][i],
                        kw["current_acceleration"][i],
                        kw["max_acceleration"][i],
                        kw["max_jerk"][i],
                        kw["max_velocity"][i],
                    )
                    slack = 1e-6 * (1 + abs(kw["current_position"][i]))
                    crosses |= hi_r > kw["max_position"][i] - slack or lo_r < kw["min_position"][i] + slack
                assert crosses
                assert worst_excess(kw, trajectory, trajectory.position_limit_recovery_s) <= TOL
                assert kinematic_excess(kw, trajectory) <= TOL
                check_target(kw, trajectory)
                continue
            assert e.code == otg.ResultCode.POSITION_LIMITS, e
            counts["not_found"] += 1
            continue
        assert worst_excess(kw, trajectory) <= TOL
        assert kinematic_excess(kw, trajectory) <= TOL
        check_target(kw, trajectory)
        assert trajectory.duration_s >= t_ruckig * (1 - 1e-9)
        if free_inside:
            assert trajectory.duration_s == free.duration_s
            times = np.linspace(0, free.duration_s, 50)
            assert np.array_equal(trajectory.sample(times)[0], free.sample(times)[0])
            assert abs(trajectory.duration_s - t_ruckig) <= 1e-9 * max(1.0, t_ruckig)
        else:
            counts["active"] += 1
            ratios.append(trajectory.duration_s / t_ruckig)
    ratio = np.array(ratios) if ratios else np.array([1.0])
    report(
        "OTG position limits vs Ruckig",
        f"position limits {kind}: {counts}, duration / Ruckig unconstrained over active problems: "
        f"mean {ratio.mean():.4f}, p99 {np.quantile(ratio, 0.99):.4f}, max {ratio.max():.4f}",
    )
    assert counts["planned"] >= TRIALS // 2
    # Current states that can stop short of either limit alone but not of both, or that must
    # cross one and whose least swing back crosses the other (see position_limits.rs; the
    # Rust test shows every problem it can certify feasible planned) are two-sided crossings
    # with a trajectory; measured at 3000 per family: 9 tight (0.30 %) and 7 toward (0.23 %).
    # They used to end with POSITION_LIMITS and no trajectory (0.30 % and 0.43 %); none does now.
    allowed = 0.01 if kind == "toward" else 0.005
    assert counts["two_sided"] <= allowed * counts["planned"], counts
    assert counts["not_found"] == 0, counts
    if kind == "loose":
        assert counts["active"] <= 0.05 * counts["planned"]
    if kind == "tight":
        assert counts["active"] > 0 and counts["unavoidable"] == 0
    if kind == "toward":
        assert 0 < counts["unavoidable"] < counts["planned"]


def test_problem_fields_and_errors() -> None:
    kw = dict(
        current_position=[0.0, 0.0],
        target_position=[0.5, -0.5],
        max_velocity=1.0,
        max_acceleration=1.0,
        max_jerk=1.0,
    )
    p = otg.Problem(**kw, min_position=[-1.0, -1.0], max_position=1.0)
    assert p.min_position.tolist() == [-1.0, -1.0] and p.max_position.tolist() == [1.0, 1.0]
    assert "max_position=[1.0, 1.0]" in repr(p)
    p.max_position = None
    assert p.max_position is None
    with pytest.raises(lissom.InvalidInputError) as e:
        otg.Problem(**kw, min_position=[-1.0, -1.0], max_position=[1.0, -2.0])
    assert e.value.field == "min_position" and e.value.dof == 1
    with pytest.raises(lissom.InvalidInputError) as e:
        otg.Problem(**kw, max_position=[0.4, 1.0])
    assert e.value.field == "target_position" and e.value.dof == 0 and e.value.value == 0.5
    with pytest.raises(lissom.InvalidInputError) as e:
        otg.Problem(**kw, max_position=[float("nan"), 1.0])
    assert e.value.field == "max_position" and e.value.dof == 0
    with pytest.raises(ValueError):
        otg.Problem(**kw, max_position=[0.5, 1.0], target_velocity=[1.0, 0.0])
    # Unavoidable: the braking trajectory rides on the error, and the generator follows it.
    fast = otg.Problem(
        current_position=[0.9],
        current_velocity=[1.0],
        target_position=[0.0],
        max_velocity=[2.0],
        max_acceleration=[1.0],
        max_jerk=[1.0],
        min_position=[-1.0],
        max_position=[1.0],
    )
    with pytest.raises(lissom.PlanningError) as err:
        otg.plan(fast)
    assert err.value.code == otg.ResultCode.POSITION_LIMIT_UNAVOIDABLE == -102
    trajectory = err.value.trajectory
    assert trajectory.position_limit_recovery_s is not None
    assert trajectory.at(trajectory.duration_s)[0][0] == pytest.approx(0.0, abs=1e-9)
    generator = otg.Generator(dofs=1, cycle_s=0.01)
    result = generator.update(fast)
    assert result.code == otg.ResultCode.POSITION_LIMIT_UNAVOIDABLE and not result.ok
    assert np.isfinite(result.new_position).all() and result.new_position[0] > 0.9


def test_plan_batch_takes_position_limits() -> None:
    """``plan_batch`` with ``min_position`` / ``max_position`` gives every row what ``plan``
    gives its ``Problem``: the same code, duration and trajectory (an unavoidable crossing
    keeps its braking trajectory)."""
    rng = np.random.default_rng(20261215)
    dofs = 4
    rows = [draw(rng, kind, dofs) for kind in ("tight", "toward") for _ in range(60)]
    arrays = {name: np.array([row[name] for row in rows]) for name in rows[0]}
    durations, codes, trajectories = otg.plan_batch(**arrays, trajectories=True)
    seen = set()
    for k, kw in enumerate(rows):
        code, trajectory = 0, None
        try:
            trajectory = otg.plan(otg.Problem(**kw))
        except lissom.PlanningError as e:
            code = int(e.code)
            if code == otg.ResultCode.POSITION_LIMIT_UNAVOIDABLE:
                trajectory = e.trajectory
        except lissom.InvalidInputError:
            code = int(otg.ResultCode.INVALID_INPUT)
        seen.add(code)
        assert codes[k] == code, (k, codes[k], code)
        if trajectory is None:
            assert np.isnan(durations[k]) and trajectories[k] is None
            continue
        batch_trajectory = trajectories[k]
        assert batch_trajectory is not None
        assert durations[k] == trajectory.duration_s
        times = np.linspace(0.0, trajectory.duration_s, 64)
        assert np.array_equal(batch_trajectory.sample(times)[0], trajectory.sample(times)[0])
    assert {0, int(otg.ResultCode.POSITION_LIMIT_UNAVOIDABLE)} <= seen, seen
    # The limits are applied: without them some rows plan differently.
    free = {name: a for name, a in arrays.items() if name not in ("min_position", "max_position")}
    free_durations, free_codes = otg.plan_batch(**free)
    assert np.all(free_codes == 0)
    assert np.any(codes != 0) and np.any(free_durations[codes == 0] != durations[codes == 0])
