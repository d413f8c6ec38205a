"""The Cartesian OTG through Python: exact arrival at a static pose, the limits at dense
sampling of the commanded motion, zero-lag tracking of a moving target against a rest-target
servo, and bad input as InvalidInputError naming the field.

Trials: LISSOM_CARTESIAN_TRIALS (default 8), seeded.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import lissom
import numpy as np
import numpy.typing as npt
import pytest
from lissom import cartesian, frames

N_TRIALS = int(os.environ.get("LISSOM_CARTESIAN_TRIALS", "8"))
CYCLE_S = 0.01
SUBSAMPLES = 10
LIMITS = cartesian.Limits(
    max_linear_velocity_m_s=0.5,
    max_linear_acceleration_m_s2=2.0,
    max_linear_jerk_m_s3=20.0,
    max_angular_velocity_rad_s=1.5,
    max_angular_acceleration_rad_s2=4.0,
    max_angular_jerk_rad_s3=40.0,
)

F64 = npt.NDArray[np.float64]


def pose(position: npt.ArrayLike, rotation_vector: npt.ArrayLike) -> F64:
    m = np.eye(4)
    m[:3, :3] = frames.so3_exp(np.asarray(rotation_vector, dtype=float))
    m[:3, 3] = position
    return m


def random_pose(rng: np.random.Generator) -> F64:
    axis = rng.normal(size=3)
    return pose(rng.uniform(-0.5, 0.5, 3), axis / np.linalg.norm(axis) * rng.uniform(0.0, 3.0))


def random_moving(rng: np.random.Generator) -> cartesian.State:
    """A state moving at up to 80 % and accelerating at up to 50 % of the limits."""

    def vec(limit: float, share: float) -> F64:
        d = rng.normal(size=3)
        return d / np.linalg.norm(d) * limit * share * rng.uniform()

    twist = np.concatenate([vec(0.5, 0.8), vec(1.5, 0.8)])
    acceleration = np.concatenate([vec(2.0, 0.5), vec(4.0, 0.5)])
    return cartesian.State(
        base_from_tool=random_pose(rng), twist_in_base=twist, acceleration_in_base=acceleration
    )


def pose_error(a: F64, b: F64) -> tuple[float, float]:
    dp = float(np.linalg.norm(a[:3, 3] - b[:3, 3]))
    da = float(np.linalg.norm(frames.so3_log(a[:3, :3].T @ b[:3, :3])))
    return dp, da


class Peaks:
    """Largest ratio to its limit of each limited quantity, over all samples recorded."""

    def __init__(self) -> None:
        self.ratios = np.zeros(6)  # v, a, j, w, alpha, zeta

    def record(self, s: cartesian.State, previous: cartesian.State, dt: float) -> None:
        jerk = (s.acceleration_in_base - previous.acceleration_in_base) / dt
        values = [
            np.linalg.norm(s.twist_in_base[:3]) / LIMITS.max_linear_velocity_m_s,
            np.linalg.norm(s.acceleration_in_base[:3]) / LIMITS.max_linear_acceleration_m_s2,
            np.linalg.norm(jerk[:3]) / LIMITS.max_linear_jerk_m_s3,
            np.linalg.norm(s.twist_in_base[3:]) / LIMITS.max_angular_velocity_rad_s,
            np.linalg.norm(s.acceleration_in_base[3:]) / LIMITS.max_angular_acceleration_rad_s2,
            np.linalg.norm(jerk[3:]) / LIMITS.max_angular_jerk_rad_s3,
        ]
        self.ratios = np.maximum(self.ratios, values)

    def record_cycle(self, generator: cartesian.Generator, current: cartesian.State) -> None:
        """The plan followed over the last cycle, at SUBSAMPLES points from its start."""
        dt = CYCLE_S / SUBSAMPLES
        previous = current
        for k in range(1, SUBSAMPLES + 1):
            s = generator.sample(k * dt)
            self.record(s, previous, dt)
            previous = s


def test_static_target_is_reached_exactly_within_the_limits(report: Callable[[str, str], None]) -> None:
    rng = np.random.default_rng(11)
    peaks = Peaks()
    worst_p = worst_a = worst_v = 0.0
    cycles_used = []
    for _ in range(N_TRIALS):
        generator = cartesian.Generator(limits=LIMITS)
        current = cartesian.State.at_rest(random_pose(rng))
        target = cartesian.State.at_rest(random_pose(rng))
        finished_for = cycles = 0
        while finished_for <= 3 and cycles < 2000:
            cycles += 1
            update = generator.update(current=current, target=target, cycle_s=CYCLE_S)
            peaks.record_cycle(generator, current)
            current = update.state
            finished_for = finished_for + 1 if update.finished else 0
        assert finished_for > 3, "did not finish"
        cycles_used.append(cycles)
        dp, da = pose_error(current.base_from_tool, target.base_from_tool)
        worst_p, worst_a = max(worst_p, dp), max(worst_a, da)
        worst_v = max(worst_v, float(np.linalg.norm(current.twist_in_base)))
        # The offline plan ends on the target too.
        trajectory = cartesian.plan(
            current=cartesian.State.at_rest(random_pose(rng)), target=target, limits=LIMITS
        )
        dp, da = pose_error(trajectory.at(trajectory.duration_s).base_from_tool, target.base_from_tool)
        assert dp < 1e-9 and da < 1e-9
    report(
        "cartesian",
        f"static targets ({N_TRIALS} trials, up to {max(cycles_used)} cycles): worst error "
        f"{worst_p:.1e} m, {worst_a:.1e} rad, residual twist {worst_v:.1e}; "
        f"peak/limit at {SUBSAMPLES} samples per cycle {np.round(peaks.ratios, 6).tolist()}",
    )
    assert worst_p < 1e-9 and worst_a < 1e-9 and worst_v < 1e-9
    assert peaks.ratios.max() <= 1.0 + 1e-9, peaks.ratios


def test_limits_hold_at_dense_sampling_toward_moving_jumping_targets(
    report: Callable[[str, str], None],
) -> None:
    rng = np.random.default_rng(12)
    peaks = Peaks()
    for _ in range(N_TRIALS):
        generator = cartesian.Generator(limits=LIMITS)
        current = cartesian.State.at_rest(random_pose(rng))
        target = random_moving(rng)
        for cycle in range(200):
            if cycle % 40 == 0:
                target = random_moving(rng)  # jumps: a new pose, twist and acceleration
            update = generator.update(current=current, target=target, cycle_s=CYCLE_S)
            peaks.record_cycle(generator, current)
            np.testing.assert_array_equal(generator.sample(CYCLE_S).twist_in_base, update.state.twist_in_base)
            current = update.state
    report(
        "cartesian",
        f"moving/jumping targets ({N_TRIALS} x 200 cycles): peak/limit {np.round(peaks.ratios, 6).tolist()}",
    )
    assert peaks.ratios.max() <= 1.0 + 1e-9, peaks.ratios
    # The limits are used, not merely respected.
    assert peaks.ratios[0] > 0.95 and peaks.ratios[3] > 0.95, peaks.ratios


def track(rest_servo: bool) -> tuple[float, float]:
    """Worst position and angle lag over the last second of 5 s behind a target moving at
    constant linear velocity and turning at a constant rate about a fixed axis."""
    v = np.array([0.12, -0.05, 0.08])
    w = np.array([0.1, 0.25, -0.2])
    start = np.array([0.4, 0.1, -0.2])
    base_rotation = frames.so3_exp(np.array([0.0, 1.0, 0.0]))

    def target_at(t: float) -> cartesian.State:
        m = np.eye(4)
        m[:3, :3] = frames.so3_exp(w * t) @ base_rotation
        m[:3, 3] = start + v * t
        return cartesian.State(base_from_tool=m, twist_in_base=np.concatenate([v, w]))

    generator = cartesian.Generator(limits=LIMITS)
    current = cartesian.State.at_rest(np.eye(4))
    lag_p = lag_a = 0.0
    n = 500
    for k in range(n):
        target = target_at(k * CYCLE_S)
        if rest_servo:
            target = cartesian.State.at_rest(target.base_from_tool)
        current = generator.update(current=current, target=target, cycle_s=CYCLE_S).state
        if k >= n - 100:
            dp, da = pose_error(current.base_from_tool, target_at((k + 1) * CYCLE_S).base_from_tool)
            lag_p, lag_a = max(lag_p, dp), max(lag_a, da)
    return lag_p, lag_a


def test_moving_target_is_followed_with_zero_lag_where_a_rest_servo_lags(
    report: Callable[[str, str], None],
) -> None:
    moving = track(rest_servo=False)
    rest = track(rest_servo=True)
    report(
        "cartesian",
        f"constant-velocity target, last second of 5 s: moving-target OTG lag {moving[0]:.1e} m, "
        f"{moving[1]:.1e} rad; rest-target servo lag {rest[0]:.2e} m, {rest[1]:.2e} rad",
    )
    assert moving[0] < 1e-9 and moving[1] < 1e-9, moving
    assert rest[0] > 1e-3 and rest[1] > 1e-3, rest


def error_from(call: Callable[[], object]) -> lissom.InvalidInputError:
    with pytest.raises(lissom.InvalidInputError) as info:
        call()
    assert isinstance(info.value, ValueError)
    return info.value


def test_bad_input_raises_invalid_input_naming_the_field() -> None:
    generator = cartesian.Generator(limits=LIMITS)
    good = cartesian.State.at_rest(np.eye(4))

    twist = np.zeros(6)
    twist[4] = np.nan
    bad = cartesian.State(base_from_tool=np.eye(4), twist_in_base=twist)
    err = error_from(lambda: generator.update(current=bad, target=good, cycle_s=CYCLE_S))
    assert err.field == "current.twist_in_base" and err.dof == 4 and "current.twist_in_base[4]" in str(err)

    short = cartesian.State(base_from_tool=np.eye(4), acceleration_in_base=np.zeros(5))
    err = error_from(lambda: generator.update(current=good, target=short, cycle_s=CYCLE_S))
    assert err.field == "target.acceleration_in_base" and "shape" in str(err)

    sheared = np.eye(4)
    sheared[0, 1] = 0.3
    err = error_from(
        lambda: generator.update(current=good, target=cartesian.State.at_rest(sheared), cycle_s=CYCLE_S)
    )
    assert err.field == "target.base_from_tool"

    err = error_from(lambda: generator.update(current=good, target=good, cycle_s=0.0))
    assert err.field == "cycle_s" and err.value == 0.0

    limits = cartesian.Limits(**{**LIMITS.as_kwargs(), "max_linear_jerk_m_s3": -1.0})
    err = error_from(lambda: cartesian.Generator(limits=limits))
    assert err.field == "max_linear_jerk_m_s3" and err.value == -1.0

    # Offline, a target turning faster than the limit cannot be met; online it is followed.
    fast = cartesian.State(base_from_tool=np.eye(4), twist_in_base=np.array([0, 0, 0, 2.0, 0, 0]))
    err = error_from(lambda: cartesian.plan(current=good, target=fast, limits=LIMITS))
    assert err.field == "target.twist_in_base[angular]" and err.value == pytest.approx(2.0)
    assert generator.update(current=good, target=fast, cycle_s=CYCLE_S).target_limited
