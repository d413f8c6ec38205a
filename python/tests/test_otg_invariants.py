"""Properties of our trajectories that need no oracle.

* continuity: integrating the segments independently from the problem's start state reaches
  every stored knot, and sampling just before and after each knot agrees;
* jerk within its limit on every segment;
* synchronized end time (time and phase sync), discrete durations, minimum durations,
  independent minimum durations (each DoF planned alone);
* step-through consistency: replanning from a state sampled on the trajectory gives the same
  remaining trajectory (principle of optimality); the online Generator, fed back its own
  output every cycle, samples its plan exactly, and replanning every cycle still arrives on
  time;
* position extrema bound the dense samples and are attained.

``LISSOM_OTG_INVARIANT_TRIALS`` sets the problems per family (default 200).
"""

from __future__ import annotations

import os

import lissom
import numpy as np
import pytest
from lissom import otg
from otg_families import FAMILIES, FINAL_TOL, Batch, draw, full_states
from otg_replan import lissom_loop, ruckig_loop

TRIALS = int(os.environ.get("LISSOM_OTG_INVARIANT_TRIALS", "200"))
SEED = int(os.environ.get("LISSOM_OTG_SEED", "20261214")) + 1
FAMILY_NAMES = [f for f in FAMILIES if f != "tiny_motion"] + ["tiny_motion"]


def planned(family: str, m: int = TRIALS):
    """(batch, row, kwargs, trajectory) for every problem of ``family`` we can plan."""
    for batch in draw(family, SEED, m):
        _, codes, trajectories = batch.plan_batch()
        for i in range(batch.m):
            if codes[i] == 0:
                yield batch, i, batch.row(i), trajectories[i]


def integrate(t: float, p: float, v: float, a: float, j: float) -> tuple[float, float, float]:
    # In extended precision: a plain f64 chain over long pieces drifts by more than the
    # tolerance below (the planner's own knots are integrated in double-double).
    t, p, v, a, j = (np.longdouble(x) for x in (t, p, v, a, j))
    return p + t * (v + t * (a / 2 + t * j / 6)), v + t * (a + t * j / 2), a + t * j


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_segments_are_continuous_and_jerk_limited(family: str) -> None:
    for _, _, kw, traj in planned(family, TRIALS // 2):
        jmax = np.broadcast_to(np.asarray(kw["max_jerk"], dtype=float), (traj.dofs,))
        start = [
            np.broadcast_to(np.asarray(kw.get(k, 0.0), dtype=float), (traj.dofs,))
            for k in (
                "current_position",
                "current_velocity",
                "current_acceleration",
            )
        ]
        for dof in range(traj.dofs):
            durations, jerks = traj.segments(dof)
            kp, kv, ka = traj.knots(dof)
            assert np.all(durations > 0.0), "zero-length segments are dropped"
            assert np.all(np.abs(jerks) <= jmax[dof] * (1 + 1e-12)), (dof, jerks, jmax[dof])
            assert (kp[0], kv[0], ka[0]) == tuple(float(x[dof]) for x in start)
            # Each knot is the end of the segment before it, integrated from the knot before
            # that, to round-off of the terms summed (relative 1e-12; an acceleration stored as
            # exactly zero at a knot may differ from the integral by 1e-15 of the largest one).
            a_big = float(np.max(np.abs(ka)))
            scale = 1.0 + float(np.max(np.abs(kp)))
            for k, (t, j) in enumerate(zip(durations, jerks, strict=True)):
                p, v, a = integrate(float(t), kp[k], kv[k], ka[k], float(j))
                t, j = float(t), abs(float(j))
                tol_p = 1e-12 * (1 + abs(kp[k]) + t * (abs(kv[k]) + t * (a_big / 2 + t * j / 6)))
                tol_v = 1e-12 * (1 + abs(kv[k]) + t * (a_big + t * j / 2))
                tol_a = 1e-12 * (1 + a_big + t * j)
                assert abs(kp[k + 1] - p) <= tol_p, (dof, k, kp[k + 1], p)
                assert abs(kv[k + 1] - v) <= tol_v, (dof, k, kv[k + 1], v)
                assert abs(ka[k + 1] - a) <= tol_a, (dof, k, ka[k + 1], a)
            # Sampling on both sides of each knot agrees, within Lipschitz bounds over the gap.
            ends = np.cumsum(durations)
            if len(ends):
                eps = 1e-10 * max(1.0, float(ends[-1]))
                before, after = ends - eps, ends + eps
                dt = after - before
                pb, vb, ab = (x[:, dof] for x in traj.sample(before))
                pa, va, aa = (x[:, dof] for x in traj.sample(after))
                a_big = np.maximum(np.abs(ab), np.abs(aa)) + dt * jmax[dof]
                v_big = np.maximum(np.abs(vb), np.abs(va)) + dt * a_big
                # Sample times are rounded to the spacing of floats near the end time.
                dt = dt + 8 * np.spacing(max(1.0, float(ends[-1])))
                assert np.all(np.abs(pa - pb) <= dt * v_big * (1 + 1e-9) + 1e-12 * scale)
                assert np.all(np.abs(va - vb) <= dt * a_big * (1 + 1e-9) + 1e-12 * (1 + v_big))
                assert np.all(np.abs(aa - ab) <= dt * jmax[dof] * (1 + 1e-9) + 1e-12 * (1 + a_big))


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_synchronization_and_durations(family: str) -> None:
    for batch, i, kw, traj in planned(family):
        enabled = np.asarray(kw.get("enabled", np.ones(traj.dofs, bool)), dtype=bool)
        tmin = traj.independent_min_durations_s
        ends = traj.profile_durations_s
        T = traj.duration_s
        tol = 1e-12 * max(1.0, T)
        assert T >= np.max(tmin[enabled], initial=0.0) - tol
        if batch.synchronization in ("time", "phase") and batch.control_interface == "position":
            assert np.all(np.abs(ends[enabled] - T) <= tol), (ends, T)
        if batch.synchronization == "time_if_necessary" and batch.control_interface == "position":
            # DoFs heading for a moving target end with the slowest DoF of all (as in Ruckig),
            # also when that one is heading for a target at rest.
            moving = enabled & ((kw["target_velocity"] != 0.0) | (kw["target_acceleration"] != 0.0))
            assert np.all(np.abs(ends[moving] - T) <= tol), (ends, T, moving)
        if batch.synchronization == "none":
            assert np.all(np.abs(ends[enabled] - tmin[enabled]) <= tol)
        if batch.duration_discretization == "discrete":
            assert batch.cycle_s is not None
            cycles = T / batch.cycle_s
            assert abs(cycles - round(cycles)) <= 1e-9 * max(1.0, cycles), (T, batch.cycle_s)
        if batch.minimum_duration_s is not None:
            assert T >= batch.minimum_duration_s[i] - tol


@pytest.mark.parametrize("family", ["ruckig_random", "rest_to_rest", "sync_time", "asymmetric"])
def test_independent_min_durations_equal_single_dof_plans(family: str) -> None:
    for _, _, kw, traj in planned(family, TRIALS // 4):
        for dof in range(traj.dofs):
            one = {k: (v[dof : dof + 1] if isinstance(v, np.ndarray) else v) for k, v in kw.items()}
            one.update(synchronization="time", duration_discretization="continuous", minimum_duration_s=None)
            alone = otg.plan(otg.Problem(**one))
            expect = traj.independent_min_durations_s[dof]
            assert alone.duration_s == pytest.approx(expect, rel=1e-12, abs=1e-15), (dof, one)


def step_through_tolerance_s(kw: dict, duration_s: float) -> float:
    """How far the remaining duration may move when replanning from a sampled state.

    The remaining duration is fixed by optimality, but it is not smooth in the state: the last
    jerk phase into a target lasts about cbrt(6 e / j) for a position error e, so a state
    that is off by round-off at the 1e-9 level (the precision both plans promise) can end up
    to cbrt(6e-9 / j) seconds earlier or later. Failures beyond that are real.
    """
    jmin = float(np.min(kw["max_jerk"]))
    return 1e-6 * max(1.0, duration_s) + np.cbrt(6.0 * FINAL_TOL / jmin)


def _restart(problem: otg.Problem, p: np.ndarray, v: np.ndarray, a: np.ndarray) -> otg.Problem:
    q = problem.copy()
    q.current_position, q.current_velocity, q.current_acceleration = p, v, a
    return q


def _known_gap(reason: str) -> pytest.MarkDecorator:
    """A real failure of ours the test keeps showing; strict, so a fix must remove the mark."""
    return pytest.mark.xfail(reason=reason, strict=True)


STEP_THROUGH_GAPS: dict[str, str] = {}
"""Families whose step-through replanning is a known failure (strict xfail)."""


@pytest.mark.parametrize(
    "family",
    [
        pytest.param(f, marks=_known_gap(STEP_THROUGH_GAPS[f])) if f in STEP_THROUGH_GAPS else f
        for f in ["rest_to_rest", "sync_time", "sync_none", "ruckig_random", "discrete"]
    ],
)
def test_step_through_replanning_gives_the_remaining_trajectory(family: str) -> None:
    mismatches = []
    for batch, _, kw, traj in planned(family, TRIALS // 4):
        problem = otg.Problem(**kw)
        T = traj.duration_s
        # With sync "none" a DoF that has finished continues with constant acceleration: restart
        # only while every DoF is still on its own profile.
        t_last = float(np.min(traj.profile_durations_s)) if batch.synchronization == "none" else T
        for frac in (0.13, 0.5, 0.87):
            t = frac * t_last
            if batch.duration_discretization == "discrete":
                t = np.floor(t / batch.cycle_s) * batch.cycle_s
            restart = _restart(problem, *traj.at(t))
            try:
                rest = otg.plan(restart)
            except lissom.PlanningError as e:
                mismatches.append((frac, T, T - t, f"replan failed: {e}", restart))
                continue
            taus = np.linspace(0.0, T - t, 33)
            P1, P2 = traj.sample(t + taus)[0], rest.sample(taus)[0]
            position_err = float(np.max(np.abs(P1 - P2) / (1.0 + np.abs(P1))))
            dt = abs(rest.duration_s - (T - t))
            if dt > step_through_tolerance_s(kw, T) or (
                batch.synchronization == "none" and position_err > 1e-6
            ):
                mismatches.append((frac, T, T - t, rest.duration_s, position_err, restart))
    assert not mismatches, f"{len(mismatches)} replans differ; first: {mismatches[0]}"


def test_generator_fed_back_samples_its_plan_without_replanning() -> None:
    """The control-loop idiom: update, then pass the output back as the current state. The
    generator then only samples its plan, exactly, and finishes on time in the target."""
    rng = np.random.default_rng(SEED)
    batch = Batch("generator", full_states(rng, 10, 7))
    cycle_s = 0.004
    for i in range(batch.m):
        problem = batch.problem(i)
        traj = otg.plan(problem)
        generator = otg.Generator(dofs=7, cycle_s=cycle_s)
        cycles = int(np.ceil(traj.duration_s / cycle_s - 1e-9))
        for k in range(1, cycles + 1):
            result = generator.update(problem)
            assert result.ok
            assert result.new_calculation == (k == 1), k
            assert result.time_s == pytest.approx(k * cycle_s)
            p, v, a = traj.at(result.time_s)
            np.testing.assert_array_equal(result.new_position, p)
            np.testing.assert_array_equal(result.new_velocity, v)
            np.testing.assert_array_equal(result.new_acceleration, a)
            assert result.finished == (k == cycles), (k, cycles)
            result.pass_to_input(problem)
        assert generator.trajectory.duration_s == traj.duration_s


REPLAN_EVERY_CYCLE_GAPS: dict[str, str] = {}


@pytest.mark.parametrize(
    "synchronization",
    [
        pytest.param(s, marks=_known_gap(REPLAN_EVERY_CYCLE_GAPS[s])) if s in REPLAN_EVERY_CYCLE_GAPS else s
        for s in ["none", "time"]
    ],
)
def test_generator_replanning_every_cycle_still_arrives_on_time(synchronization: str) -> None:
    """Replanning from the commanded state every cycle (reset before each update) must reach
    the target within the first plan's duration; with independent DoFs (sync "none") it
    follows the first plan."""
    rng = np.random.default_rng(SEED + 3)
    arrays = full_states(rng, 10, 7)
    if synchronization == "none":
        # Targets at rest: with sync "none" a DoF that arrives early keeps its target velocity
        # and acceleration, so with a moving target it has left the target again by the time
        # the last DoF arrives, and the problem replanned from there never finishes (by
        # definition, not by drift). The step-through test covers moving targets.
        arrays["target_velocity"] = np.zeros_like(arrays["target_velocity"])
        arrays["target_acceleration"] = np.zeros_like(arrays["target_acceleration"])
    batch = Batch("generator", arrays, synchronization=synchronization)
    cycle_s = 0.01
    for i in range(batch.m):
        problem = batch.problem(i)
        traj = otg.plan(problem)
        generator = otg.Generator(dofs=7, cycle_s=cycle_s)
        max_cycles = int(np.ceil(traj.duration_s / cycle_s)) + 2
        for k in range(1, max_cycles + 1):
            generator.reset()
            result = generator.update(problem)
            assert result.ok and result.new_calculation
            if synchronization == "none":
                # Only DoFs still on their own profile: one that has arrived keeps its target
                # acceleration, and a replan from there must leave the target and come back.
                on_profile = k * cycle_s <= traj.profile_durations_s
                p, _, _ = traj.at(k * cycle_s)
                error = np.abs(result.new_position - p)[on_profile]
                assert np.max(error, initial=0.0) <= 1e-7, (i, k, problem)
            result.pass_to_input(problem)
            if result.finished:
                break
        assert result.finished, f"problem {i} did not finish within {max_cycles} cycles: {batch.row(i)}"
        last = generator.trajectory
        p_end, v_end, _ = last.at(last.duration_s)
        np.testing.assert_allclose(p_end, problem.target_position, atol=FINAL_TOL)
        np.testing.assert_allclose(v_end, problem.target_velocity, atol=FINAL_TOL)


@pytest.mark.parametrize("index", range(10))
def test_replanning_every_cycle_keeps_the_duration_where_edges_meet_by_round_off(index: int) -> None:
    """Problems of the loop above: each replan from the commanded state has exactly the
    remaining duration of the first plan (within 1e-9 s), to the end and finishing on time.

    Near the end several DoFs sit on edges of their feasible durations at once (their
    remaining profiles are extremal), and each edge is found only to round-off:

    * problem 0 at 12.76 s: edges missing each other by 1e-16 to 1e-11 s made the common
      duration jump by 10 s (`within_round_off` in calculator.rs);
    * problem 9 at 5.85 s: a DoF on its last ramp into a target with acceleration would
      overshoot a velocity limit if it stopped; it used to brake first (6.3 s instead of
      0.21 s) although its direct window holds the common duration (`may_brake`);
    * problems 1, 2 and 5, in the last cycles: a DoF's earliest duration is an isolated point
      of profile existence whose reach round-off loses (`DofProblem::earliest_profile`);
    * problem 8 at 8.52 s: the same point with a profile but the goal a round-off outside it
      (`Scan::earliest_with_profile`);
    * problems 3 and 7: the DoF that sets the common duration has its minimum a round-off too
      high, past the end of another DoF's window (`common_window_end`);
    * problem 0 at 13.69 s: a state on the last ramp missed the direct ramp by 4e-13 in
      velocity and took 0.73 s instead of 0.003 s (`tol::RAMP_EDGE`);
    * problem 6 at 12.55 s: the closed-form edge of profile existence a round-off early hid
      the window before the true edge (`reach_edge`);
    * problem 6 at 12.71 s: a DoF's window 5e-11 s wide ends where its profiles end, inside
      one scan interval, and the crossing at its end was taken for its start (`Sample::opens`
      in block.rs);
    * problem 6 at 12.81 s: five DoFs' windows, each narrower than 1e-12 s, scatter by 1e-12
      s after 1280 replans, so no duration is in all of them; each DoF ends at its own edge
      when all lie within 1e-11 s (`ends_near`, `tol::SYNC_NEAR`)."""
    rng = np.random.default_rng(SEED + 3)
    problem = Batch("generator", full_states(rng, 10, 7), synchronization="time").problem(index)
    first = otg.plan(problem).duration_s
    cycle_s = 0.01
    generator = otg.Generator(dofs=7, cycle_s=cycle_s)
    last = int(np.ceil(first / cycle_s - 1e-9))
    for k in range(1, last + 1):
        generator.reset()
        result = generator.update(problem)
        remaining = generator.trajectory.duration_s
        assert remaining == pytest.approx(first - (k - 1) * cycle_s, abs=1e-9), (k, remaining)
        result.pass_to_input(problem)
    assert result.finished, (index, last)


REPLAN_TRIALS = int(os.environ.get("LISSOM_OTG_REPLAN_TRIALS", "40"))


def test_replanning_every_cycle_mostly_keeps_the_plan_and_more_often_than_ruckig() -> None:
    """The loop above on random problems of another seed, against Ruckig on the same ones
    (``bench/otg_replan_every_cycle.py`` runs 400: lissom leaves its plan in 46, Ruckig in
    all). Near the end of a plan into a moving target every DoF's window of durations is a
    point, and each replan's round-off moves those points apart; before the padding to a
    common end (`ends_near`), the balance point of narrow windows and the isolated earliest
    points within `tol::EARLIEST_GOAL`, lissom left its plan in 142 of the 400."""
    import ruckig  # noqa: F401

    arrays = full_states(np.random.default_rng(SEED + 7), REPLAN_TRIALS, 7)
    names = [n for n in arrays if n.startswith(("current_", "target_", "max_"))]
    ours = theirs = 0
    for i in range(REPLAN_TRIALS):
        kw = {n: np.asarray(arrays[n][i], dtype=float).tolist() for n in names}
        ours += lissom_loop(kw).left_at is not None
        other = ruckig_loop(kw)
        assert np.isfinite(other.first_s), "Ruckig plans every valid full state"
        theirs += other.left_at is not None
    print(f"replanning every cycle: lissom left its plan in {ours} of {REPLAN_TRIALS}, Ruckig in {theirs}")
    assert ours <= 0.2 * REPLAN_TRIALS
    assert ours < theirs


def test_generator_replans_when_the_input_changes() -> None:
    rng = np.random.default_rng(SEED + 1)
    problem = Batch("generator", full_states(rng, 1, 7)).problem(0)
    generator = otg.Generator(dofs=7, cycle_s=0.004)
    assert generator.update(problem).new_calculation
    generator.pass_to_input(problem)
    assert not generator.update(problem).new_calculation
    generator.pass_to_input(problem)
    problem.target_position = problem.target_position + 1e-3
    moved = generator.update(problem)
    assert moved.new_calculation and moved.time_s == pytest.approx(0.004)
    generator.pass_to_input(problem)
    generator.reset()
    assert generator.update(problem).new_calculation
    # An input whose current state is not fed back is a new problem every cycle.
    assert generator.update(problem).new_calculation


@pytest.mark.parametrize("family", ["ruckig_random", "rest_to_rest", "sync_phase", "velocity_interface"])
def test_position_extrema_bound_the_samples(family: str) -> None:
    for _, _, _, traj in planned(family, TRIALS // 2):
        ext = traj.position_extrema()
        P, _, _ = traj.sample(np.linspace(0.0, traj.duration_s, 257))
        scale = 1e-12 * (1.0 + np.abs(P).max(axis=0))
        assert np.all(P.min(axis=0) >= ext["min"] - scale)
        assert np.all(P.max(axis=0) <= ext["max"] + scale)
        for key, tkey in (("min", "t_min_s"), ("max", "t_max_s")):
            for dof in range(traj.dofs):
                p, _, _ = traj.at(float(ext[tkey][dof]))
                assert p[dof] == pytest.approx(ext[key][dof], abs=1e-9 * (1 + abs(ext[key][dof])))


def test_phase_synchronization_moves_on_a_straight_line() -> None:
    rng = np.random.default_rng(SEED + 2)
    for _ in range(50):
        dofs = 6
        direction = rng.normal(size=dofs)
        p0 = rng.uniform(-1, 1, dofs)
        # Limits proportional to the direction, so that the limiting DoF's shape fits every DoF
        # and phase synchronization cannot fall back to time synchronization.
        size = np.abs(direction)
        problem = otg.Problem(
            current_position=p0,
            current_velocity=0.3 * direction,
            target_position=p0 + rng.uniform(0.5, 3.0) * direction,
            max_velocity=rng.uniform(0.5, 2.0) * size,
            max_acceleration=rng.uniform(0.5, 2.0) * size,
            max_jerk=rng.uniform(1.0, 10.0) * size,
            synchronization="phase",
        )
        traj = otg.plan(problem)
        P, _, _ = traj.sample(np.linspace(0.0, traj.duration_s, 101))
        d = (P - p0) @ direction / (direction @ direction)
        off_line = P - p0 - d[:, None] * direction
        assert np.max(np.abs(off_line)) <= 1e-9, np.max(np.abs(off_line))
