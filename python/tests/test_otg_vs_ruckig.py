"""Differential test of lissom's OTG against Ruckig on seeded random problem families.

The number of problems comes from ``LISSOM_OTG_TRIALS`` (default 100000, what ``make test``
runs); ``LISSOM_OTG_SEED`` picks the seed and ``LISSOM_OTG_SAMPLES`` the samples per trajectory
for the limit check. The long run (1e7 problems, about 35 min on 2 cores)::

    LISSOM_OTG_TRIALS=10000000 .venv/bin/python -m pytest -q -s python/tests/test_otg_vs_ruckig.py

For every problem whose target Ruckig accepts:

* we succeed wherever Ruckig does;
* our final state is within 1e-9 of the target, and the limits hold at dense sampling
  (``otg_families.check_trajectory``: safe-set rule, 1e-9 relative);
* our duration equals Ruckig's within 1e-9 relative, or is shorter and still valid (counted);
  a longer duration fails the test unless Ruckig's own trajectory misses the same 1e-9
  standard (counted separately as "ruckig imprecise"). Longer durations from a start outside
  the limits are reported apart (the brake strategies differ), but fail too. Problems whose
  start already equals the target within 1e-9 are not compared ("sub-tolerance"): there a
  zero-length trajectory is as valid as any.

Cases where Ruckig fails and we succeed are counted. One summary line per family is printed.
Our side is planned with ``plan_batch(..., trajectories=True)`` (timed); every 50th problem
is planned again with ``plan``, which must give exactly the same duration.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
import ruckig  # noqa: E402
from lissom import otg
from otg_families import FAMILIES, FINAL_TOL, Batch, check_trajectory, draw, in_safe_set

TRIALS = int(os.environ.get("LISSOM_OTG_TRIALS", "100000"))
SEED = int(os.environ.get("LISSOM_OTG_SEED", "20261214"))
SAMPLES = int(os.environ.get("LISSOM_OTG_SAMPLES", "128"))
DURATION_REL_TOL = 1e-9
MAX_REPRODUCERS = 5
PLAN_CHECK_EVERY = 50
"""Every so many problems, `plan` must give exactly the duration `plan_batch` gave."""

_SYNC = {
    "time": ruckig.Synchronization.Time,
    "time_if_necessary": ruckig.Synchronization.TimeIfNecessary,
    "phase": ruckig.Synchronization.Phase,
    "none": ruckig.Synchronization.No,
}


@dataclass
class Tally:
    drawn: int = 0
    skipped: int = 0
    ruckig_failed: int = 0
    ruckig_failed_we_succeeded: int = 0
    both_failed: int = 0
    we_failed: int = 0
    invalid: int = 0
    equal: int = 0
    shorter_valid: int = 0
    longer: int = 0
    longer_braking: int = 0
    max_braking_excess: float = 0.0
    sub_tolerance: int = 0
    ruckig_imprecise: int = 0
    tmin_differs: int = 0
    max_final_error: float = 0.0
    max_limit_excess: float = -np.inf
    max_rel_dt: float = 0.0
    ours_s: float = 0.0
    ruckig_s: float = 0.0
    reproducers: list[str] = field(default_factory=list)

    def fail(self, why: str, batch: Batch, i: int) -> None:
        if len(self.reproducers) < MAX_REPRODUCERS:
            kw = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in batch.row(i).items()}
            self.reproducers.append(f"{why}\n    otg.Problem(**{kw!r})")

    @property
    def compared(self) -> int:
        return self.drawn - self.skipped


def ruckig_input(batch: Batch, i: int) -> ruckig.InputParameter:
    inp = ruckig.InputParameter(batch.dofs)
    a = batch.arrays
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
        "min_velocity",
        "min_acceleration",
        "enabled",
    ):
        if name in a:
            setattr(inp, name, a[name][i].tolist())
    if batch.control_interface == "velocity":
        inp.control_interface = ruckig.ControlInterface.Velocity
        inp.max_velocity = [1e300] * batch.dofs
    inp.synchronization = _SYNC[batch.synchronization]
    if batch.duration_discretization == "discrete":
        inp.duration_discretization = ruckig.DurationDiscretization.Discrete
    if batch.minimum_duration_s is not None:
        inp.minimum_duration = float(batch.minimum_duration_s[i])
    return inp


class RuckigView:
    """Ruckig's trajectory behind the interface `check_trajectory` samples."""

    def __init__(self, trajectory: ruckig.Trajectory, dofs: int, synchronization: str) -> None:
        self.t = trajectory
        self.dofs = dofs
        self.duration_s = trajectory.duration
        ends = trajectory.independent_min_durations if synchronization == "none" else None
        self.profile_durations_s = np.asarray(ends if ends is not None else [self.duration_s] * dofs)

    def at(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p, v, a = self.t.at_time(t_s)
        return np.asarray(p), np.asarray(v), np.asarray(a)

    def sample(self, times_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rows = [self.at(float(t)) for t in times_s]
        return tuple(np.array([r[k] for r in rows]) for k in range(3))  # type: ignore[return-value]

    def sample_with_jerk(self, times_s: np.ndarray) -> tuple[np.ndarray, ...]:
        p, v, a = self.sample(times_s)
        return p, v, a, np.zeros_like(a)


def _get(kw: dict, name: str, dofs: int) -> np.ndarray:
    value = kw.get(name)
    return np.zeros(dofs) if value is None else np.asarray(value, dtype=float)


def below_tolerance(kw: dict) -> bool:
    """True when the current state already equals the target within FINAL_TOL."""
    dofs = len(kw["current_position"])
    pairs = [("current_velocity", "target_velocity"), ("current_acceleration", "target_acceleration")]
    if kw.get("control_interface", "position") == "position":
        pairs.append(("current_position", "target_position"))
    return all(np.all(np.abs(_get(kw, a, dofs) - _get(kw, b, dofs)) <= FINAL_TOL) for a, b in pairs)


def starts_outside(kw: dict) -> bool:
    """True when some DoF starts outside its limits or will inevitably leave them."""
    dofs = len(kw["current_position"])
    amax = _get(kw, "max_acceleration", dofs)
    amin = -amax if kw.get("min_acceleration") is None else _get(kw, "min_acceleration", dofs)
    vmax, vmin = np.full(dofs, np.inf), np.full(dofs, -np.inf)
    if kw.get("control_interface", "position") == "position":
        vmax = _get(kw, "max_velocity", dofs)
        vmin = -vmax if kw.get("min_velocity") is None else _get(kw, "min_velocity", dofs)
    v, a = _get(kw, "current_velocity", dofs), _get(kw, "current_acceleration", dofs)
    return not bool(np.all(in_safe_set(v, a, vmin, vmax, amin, amax, _get(kw, "max_jerk", dofs))))


def run_batch(batch: Batch, tally: Tally) -> None:
    tally.drawn += batch.m
    cycle = batch.cycle_s if batch.cycle_s is not None else 0.001
    solver = ruckig.Ruckig(batch.dofs, cycle)
    keep = np.ones(batch.m, dtype=bool)
    results: list[tuple[float | None, ruckig.Trajectory, ruckig.InputParameter]] = []
    t0 = time.perf_counter()
    for i in range(batch.m):
        inp = ruckig_input(batch, i)
        try:
            solver.validate_input(inp, False, True)
        except Exception:  # noqa: BLE001 - RuckigError: the target is invalid, skip as Ruckig's tests do
            keep[i] = False
            continue
        traj = ruckig.Trajectory(batch.dofs)
        try:
            result = solver.calculate(inp, traj)
            duration = traj.duration if result in (ruckig.Result.Working, ruckig.Result.Finished) else None
        except Exception:  # noqa: BLE001 - RuckigError (-110/-111) or ValueError (-101)
            duration = None
        results.append((duration, traj, inp))
    tally.ruckig_s += time.perf_counter() - t0
    tally.skipped += int(np.count_nonzero(~keep))
    b = batch.select(keep)
    if b.m == 0:
        return

    t0 = time.perf_counter()
    durations, codes, trajectories = b.plan_batch()
    tally.ours_s += time.perf_counter() - t0

    for i, (ruckig_duration, ruckig_traj, _) in enumerate(results):
        ours_ok = codes[i] == 0
        if ruckig_duration is None:
            tally.ruckig_failed += 1
            if ours_ok:
                tally.ruckig_failed_we_succeeded += 1
            else:
                tally.both_failed += 1
        elif not ours_ok:
            tally.we_failed += 1
            tally.fail(f"we failed with code {codes[i]} where Ruckig found {ruckig_duration} s", b, i)
            continue
        if not ours_ok:
            continue
        kw = b.row(i)
        trajectory = trajectories[i]
        assert trajectory is not None
        if i % PLAN_CHECK_EVERY == 0 and otg.plan(otg.Problem(**kw)).duration_s != durations[i]:
            tally.invalid += 1
            tally.fail(f"plan {trajectory.duration_s} != plan_batch {durations[i]}", b, i)
            continue
        check = check_trajectory(kw, trajectory, SAMPLES)
        tally.max_final_error = max(tally.max_final_error, check.final_error)
        tally.max_limit_excess = max(tally.max_limit_excess, check.limit_excess, check.jerk_excess)
        if not check.ok():
            tally.invalid += 1
            tally.fail(f"invalid trajectory: {check}", b, i)
            continue
        if ruckig_duration is None:
            continue
        ours = trajectory.duration_s
        if below_tolerance(kw):
            # Already within FINAL_TOL of the target: a zero-length trajectory is valid too, so
            # durations say nothing about optimality.
            tally.sub_tolerance += 1
            continue
        tol = DURATION_REL_TOL * ruckig_duration + 1e-15
        tally.max_rel_dt = max(tally.max_rel_dt, abs(ours - ruckig_duration) / max(ruckig_duration, 1e-9))
        if abs(ours - ruckig_duration) <= tol:
            tally.equal += 1
        elif ours < ruckig_duration:
            tally.shorter_valid += 1
        else:
            theirs = check_trajectory(kw, RuckigView(ruckig_traj, b.dofs, b.synchronization), SAMPLES)
            if not theirs.ok():
                tally.ruckig_imprecise += 1
            elif starts_outside(kw):
                tally.longer_braking += 1
                tally.max_braking_excess = max(tally.max_braking_excess, ours / ruckig_duration - 1.0)
                tally.fail(
                    f"ours {ours!r} s is longer than Ruckig's valid {ruckig_duration!r} s "
                    "(start outside limits)",
                    b,
                    i,
                )
            else:
                tally.longer += 1
                tally.fail(f"ours {ours!r} s is longer than Ruckig's valid {ruckig_duration!r} s", b, i)
        tmin = np.asarray(ruckig_traj.independent_min_durations)
        mine = trajectory.independent_min_durations_s
        enabled = np.asarray(kw.get("enabled", np.ones(b.dofs, bool)), dtype=bool)
        if np.any(enabled & (np.abs(mine - tmin) > DURATION_REL_TOL * tmin + 1e-15)):
            tally.tmin_differs += 1


# Known gaps, each a real failure of ours that these tests keep showing (strict: a fix makes
# the test report XPASS and fail until the mark is removed).
KNOWN_GAPS: dict[str, str] = {}
"""Families with a known failure of ours (strict xfail: a fix must remove the entry)."""


@pytest.mark.parametrize(
    "family",
    [
        pytest.param(f, marks=pytest.mark.xfail(reason=KNOWN_GAPS[f], strict=True)) if f in KNOWN_GAPS else f
        for f in FAMILIES
    ],
)
def test_against_ruckig(family: str, report) -> None:
    share = FAMILIES[family][1]
    tally = Tally()
    for batch in draw(family, SEED, max(1, round(TRIALS * share))):
        run_batch(batch, tally)
    n = max(tally.compared, 1)
    report(
        "lissom OTG vs Ruckig",
        f"{family:23s} n={tally.compared:7d} skip={tally.skipped:5d} | plan_batch "
        f"{1e6 * tally.ours_s / n:6.2f} us/problem, ruckig {1e6 * tally.ruckig_s / n:6.2f} | "
        f"ruckig failed {tally.ruckig_failed} (we succeeded {tally.ruckig_failed_we_succeeded}) | "
        f"we failed {tally.we_failed}, invalid {tally.invalid} | equal {tally.equal}, "
        f"shorter+valid {tally.shorter_valid}, longer {tally.longer} (+{tally.longer_braking} from "
        f"outside the limits), sub-tolerance {tally.sub_tolerance}, ruckig imprecise "
        f"{tally.ruckig_imprecise}, t_min differs {tally.tmin_differs}, max |dT|/T "
        f"{tally.max_rel_dt:.1e} | max final err (range-scaled) "
        f"{tally.max_final_error:.1e}, max limit excess {tally.max_limit_excess:.1e}",
    )
    report(
        "lissom OTG vs Ruckig",
        f"{'':23s} brake: {tally.longer_braking} longer from outside the limits, by at most "
        f"{100 * tally.max_braking_excess:.2f} %",
    )
    # A start outside the limits is braked back into them first, by one of three brakes (the
    # one that synchronizes soonest); counted apart to say where a longer duration came from,
    # but it fails like any other.
    problems = tally.we_failed + tally.invalid + tally.longer + tally.longer_braking
    assert problems == 0, f"{family}: {problems} failures; first ones:\n" + "\n".join(tally.reproducers)
    assert tally.max_final_error <= FINAL_TOL


REGRESSIONS = json.loads((Path(__file__).parent / "data" / "otg_brake_regressions.json").read_text())
"""Problems from 1e6-problem runs of the ``ruckig_random`` and ``asymmetric`` families where a
start outside the limits once made ours up to 86 % longer than Ruckig's (the brake with the
least own minimum kept although another brake synchronized sooner), and one where we failed
with -111 (the common duration minus the brake missed the DoF's feasible edge by one ulp)."""


def ruckig_of(kw: dict) -> ruckig.Trajectory:
    """Ruckig's trajectory for one problem given as ``otg.Problem`` keyword arguments (continuous
    durations, no minimum duration); it must succeed."""
    dofs = len(kw["current_position"])
    inp = ruckig.InputParameter(dofs)
    for name in ("current_position", "current_velocity", "current_acceleration", "target_position"):
        setattr(inp, name, kw[name])
    for name in ("target_velocity", "target_acceleration", "max_velocity", "max_acceleration", "max_jerk"):
        setattr(inp, name, kw[name])
    for name in ("min_velocity", "min_acceleration"):
        if kw.get(name) is not None:
            setattr(inp, name, kw[name])
    inp.synchronization = _SYNC[kw.get("synchronization", "time")]
    assert (
        kw.get("duration_discretization", "continuous") == "continuous"
        and kw.get("minimum_duration_s") is None
    )
    theirs = ruckig.Trajectory(dofs)
    assert ruckig.Ruckig(dofs).calculate(inp, theirs) == ruckig.Result.Working
    return theirs


@pytest.mark.parametrize("k", range(len(REGRESSIONS)))
def test_braked_starts_are_never_longer_than_ruckig(k: int) -> None:
    kw = REGRESSIONS[k]
    trajectory = otg.plan(otg.Problem(**kw))
    assert check_trajectory(kw, trajectory, SAMPLES).ok()
    assert starts_outside(kw)
    theirs = ruckig_of(kw)
    assert trajectory.duration_s <= theirs.duration * (1 + DURATION_REL_TOL), (
        trajectory.duration_s,
        theirs.duration,
    )


WINDOW_REGRESSIONS = json.loads((Path(__file__).parent / "data" / "otg_window_regressions.json").read_text())
"""Problems of the 1e7 run (sync "none") where a DoF's shortest duration is a window in a scan
interval that ends where the durations with any profile end, both ends missing the goal: the
scan found only the durations after the gap, 1.5 to 9 times Ruckig's."""


@pytest.mark.parametrize("k", range(len(WINDOW_REGRESSIONS)))
def test_a_window_right_after_the_earliest_duration_is_found(k: int) -> None:
    kw = WINDOW_REGRESSIONS[k]
    trajectory = otg.plan(otg.Problem(**kw))
    assert check_trajectory(kw, trajectory, SAMPLES).ok()
    theirs = ruckig_of(kw)
    mine = trajectory.independent_min_durations_s
    assert np.all(mine <= np.asarray(theirs.independent_min_durations) * (1 + DURATION_REL_TOL)), mine
    assert trajectory.duration_s <= theirs.duration * (1 + DURATION_REL_TOL)


HIDDEN_WINDOW_REGRESSIONS = json.loads(
    (Path(__file__).parent / "data" / "otg_hidden_window_regressions.json").read_text()
)
"""The three problems of the 1e7 run on db29fce that were longer than Ruckig's (sync "time",
"none", and "time" with discrete durations). In each, one DoF's feasible durations begin with a
window strictly between two scan samples (the first: [7.089, 7.48] s, then from 10.145 s on,
samples at 6.73 and 8.19 s): the lower end of the reach comes closer to the goal, passes it,
recedes and comes back, and neither sample nor any three of them show the maximum."""


@pytest.mark.parametrize("k", range(len(HIDDEN_WINDOW_REGRESSIONS)))
def test_a_window_between_two_scan_samples_is_found(k: int) -> None:
    kw = HIDDEN_WINDOW_REGRESSIONS[k]
    ours = otg.plan(otg.Problem(**kw))
    assert check_trajectory(kw, ours, SAMPLES).ok()
    # Ruckig has no discrete durations in its open version: compare each DoF's own minimum
    # with its continuous plan, and the duration with that plan rounded up to whole cycles.
    continuous = dict(kw, duration_discretization="continuous", cycle_s=None)
    theirs = ruckig_of(continuous)
    mine = ours.independent_min_durations_s
    assert np.all(mine <= np.asarray(theirs.independent_min_durations) * (1 + DURATION_REL_TOL)), mine
    expected = theirs.duration
    if kw["duration_discretization"] == "discrete":
        expected = np.ceil(theirs.duration / kw["cycle_s"] - 1e-9) * kw["cycle_s"]
    assert ours.duration_s <= expected * (1 + DURATION_REL_TOL), (ours.duration_s, expected)
