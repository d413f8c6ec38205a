"""The Kalman trackers on seeded synthetic 20 Hz vision: accuracy, consistency, gating, lost.

Measurements come at a nominal 20 Hz with +-5 ms jitter, 10 % dropouts, 3 % outliers
(15-30 cm off), 5 mm Gaussian noise per axis, and every fourth one delivered late (after the
next one). RMSE is of the filtered position at the capture times after a 1 s warm-up,
relative to the per-axis noise. Runs per scenario come from LISSOM_TRACKING_TRIALS.

The trajectories (10 s each, from (0.5, 0.1, 1.0) m):

* still;
* constant velocity (0.2, -0.1, 0.05) m/s (0.23 m/s);
* sinusoidal: amplitude (0.1, 0.05, 0.08) m at 0.25 Hz, all axes in phase (peak speed
  0.22 m/s, peak acceleration 0.34 m/s^2, peak jerk 0.53 m/s^3): a person swaying an object;
* abrupt stop: (0.3, 0, -0.1) m/s (0.32 m/s), at rest from 3 s on.

Measured RMSE / noise (10 runs each): one filter tuned per trajectory (``SCENARIOS``) 0.27,
0.43, 0.74, 0.79; the IMM with its default bank for all four 0.37, 0.37, 0.73, 0.46. The
sinusoid is at the limit of polynomial motion models: the best single constant-velocity or
constant-acceleration filter over its process noise reaches 0.73 (constant acceleration,
0.03 m^2/s^5), a constant-jerk prototype 0.70; at 20 Hz and 5 mm a filter that follows
0.34 m/s^2 of varying acceleration averages over too few measurements to do better.

Where the error is measured, and what bound holds. These RMSEs are of the estimate at each
measurement's capture time right after it is used, not of what the controller gets: with
40-70 ms between capture and arrival and the 100 Hz control loop predicting to its own time,
the error is larger (sinusoid: 0.65 at capture, 1.05 at the control times;
bench/tracking_accuracy_sweep.py, run in bench/runs/2026-12-14-tracking-accuracy-sweep). At
capture time the constant-acceleration filter's own steady-state position std, for the process
noise that suits the motion, is the floor every tuning reaches but none beats: 0.51 for the
sweep's slowest motions (0.1 Hz), 0.69 for this sinusoid, 0.79 to 0.94 for 0.5 to 1 Hz. It
grows slowly with the process noise (a hundred times more jerk power, 0.69 to 0.87), so "well
below the noise" (under 0.5) holds only for motions gentler than about 0.1 Hz at a few cm: at
20 Hz and 5 mm, a filter that must follow a changing acceleration has too few measurements
within the time the motion stays predictable to average the noise further.
``test_sinusoid_error_is_the_filters_own_accuracy`` pins this for the sinusoid.

That floor is the polynomial models'. A model that predicts the changing acceleration gets
under it: the IMM bank ``tracking.SWAYING_IMM_MODES``, the default bank plus a harmonic
oscillator whose frequency it learns online, reaches 0.35, 0.35, 0.45, 0.45 on the four
trajectories here, 0.3-0.5 at capture for 0.25-1 Hz sways of 2-20 cm and 0.4-0.6 at the control
times (python/tests/test_tracking_oscillator.py; the sweep rerun in
bench/runs/2026-12-14-tracking-oscillator). It is not the default bank: on minimum-jerk reaches
back and forth it is as accurate but about three times as over-confident.

How fast a hand moves. Point-to-point arm movements of intermediate speed last about 0.5 s
(Nagasaki 1989, "Asymmetric velocity and acceleration profiles of human arm movements", Exp
Brain Res 74:319-326) with a bell-shaped, minimum-jerk-like speed profile (Atkeson and
Hollerbach 1985, "Kinematic features of unrestrained vertical arm movements", J Neurosci
5(9):2318-2330): a 0.3 m reach in 0.5 s peaks at 1.1 m/s, 6.9 m/s^2 and 144 m/s^3, half a period
of a ~1 Hz oscillation, and voluntary closed-loop hand control is limited to about 1 Hz
(Controzzi et al. 2018, Exp Brain Res 236:3363-3377). The 0.25 Hz, 10 cm sinusoid here is a
person holding an object out and swaying; a reach is four times faster, where the bound above is
0.8 to 0.95 at capture and the control-time error 2 to 5 times the noise (the sweep).
"""

from __future__ import annotations

import os
from statistics import NormalDist

import lissom
import numpy as np
import pytest
from lissom import frames, tracking

SIGMA_M = 0.005
N_TRIALS = int(os.environ.get("LISSOM_TRACKING_TRIALS", "10"))


def chi2_bounds(dof: int, n_runs: int, probability: float = 0.99) -> tuple[float, float]:
    """Two-sided bounds of the average of n_runs chi-square(dof) values (Wilson-Hilferty)."""
    k = dof * n_runs
    z = NormalDist().inv_cdf(0.5 + probability / 2)
    c = 2.0 / (9.0 * k)
    lo = k * (1 - c - z * np.sqrt(c)) ** 3
    hi = k * (1 - c + z * np.sqrt(c)) ** 3
    return lo / n_runs, hi / n_runs


ORIGIN = np.array([0.5, 0.1, 1.0])


def truth(kind: str, t: float) -> tuple[np.ndarray, np.ndarray]:
    if kind == "still":
        return ORIGIN.copy(), np.zeros(3)
    if kind == "constant_velocity":
        v = np.array([0.2, -0.1, 0.05])
        return ORIGIN + v * t, v
    if kind == "sinusoidal":
        w = 2 * np.pi * 0.25
        a = np.array([0.1, 0.05, 0.08])
        return ORIGIN + a * np.sin(w * t), a * w * np.cos(w * t)
    if kind == "slow_sway":
        w = 2 * np.pi * 0.1
        a = np.array([0.05, 0.025, 0.04])
        return ORIGIN + a * np.sin(w * t), a * w * np.cos(w * t)
    if kind == "abrupt_stop":
        v = np.array([0.3, 0.0, -0.1])
        t_stop = 3.0
        if t < t_stop:
            return ORIGIN + v * t, v
        return ORIGIN + v * t_stop, np.zeros(3)
    raise ValueError(kind)


def truth_at(kind, t: float) -> tuple[np.ndarray, np.ndarray]:
    """``truth(kind, t)`` for a named trajectory, ``kind(t)`` for a callable one."""
    return kind(t) if callable(kind) else truth(kind, t)


# One configuration per scenario, matched to how much the motion departs from the model.
SCENARIOS = {
    "still": dict(model="constant_velocity", process_noise=1e-6),
    "constant_velocity": dict(model="constant_velocity", process_noise=1e-4),
    "sinusoidal": dict(model="constant_acceleration", process_noise=0.1),
    "abrupt_stop": dict(model="constant_velocity", process_noise=1e-2),
}
RMSE_LIMIT = {"still": 0.3, "constant_velocity": 0.5, "sinusoidal": 0.8, "abrupt_stop": 0.85}
# The IMM, one configuration (the default bank) for all four; measured 0.37, 0.37, 0.73, 0.46.
IMM = dict(model="imm")
IMM_RMSE_LIMIT = {"still": 0.42, "constant_velocity": 0.42, "sinusoidal": 0.78, "abrupt_stop": 0.52}
# The abrupt stop's velocity jumps at 3 s: no causal filter that is sure of the motion before
# it can be consistent at the jump, so the NEES skips the 0.2 s after it (the RMSE does not).
STOP_S = 3.0


def measurements(kind, seed: int, duration_s: float = 10.0):
    """(t_s, z, is_outlier) in delivery order; ``kind`` is a name of ``truth`` or a callable."""
    rng = np.random.default_rng(seed)
    out = []
    t = 0.0
    while t < duration_s:
        if not out or rng.random() > 0.10:
            p, _ = truth_at(kind, t)
            outlier = len(out) > 10 and rng.random() < 0.03
            if outlier:
                d = rng.normal(size=3)
                z = p + d / np.linalg.norm(d) * rng.uniform(0.15, 0.30)
            else:
                z = p + rng.normal(0.0, SIGMA_M, 3)
            out.append((t, z, outlier))
        t += 0.05 + rng.uniform(-0.005, 0.005)
    # Every fourth measurement arrives after the next one (latency jitter).
    for i in range(4, len(out) - 1, 4):
        out[i], out[i + 1] = out[i + 1], out[i]
    return out


def run_scenario(kind, seed: int, config: dict | None = None):
    tracker = tracking.PositionTracker(
        measurement_noise_m=SIGMA_M, initial_velocity_std_m_s=0.5, **(config or SCENARIOS[kind])
    )
    errors, nees, n_outliers, n_outliers_rejected, n_good_rejected = [], [], 0, 0, 0
    t_newest = -1.0
    for t, z, outlier in measurements(kind, seed):
        accepted = tracker.update(t, z)
        late = t < t_newest
        t_newest = max(t, t_newest)
        if outlier:
            n_outliers += 1
            n_outliers_rejected += not accepted
        else:
            n_good_rejected += not accepted
        if t > 1.0 and not late:
            p_true, v_true = truth_at(kind, t)
            p, v = tracker.predict(t)
            errors.append(p - p_true)
            if kind == "abrupt_stop" and STOP_S <= t < STOP_S + 0.2:
                continue
            cov = tracker.covariance(t)[:6, :6]
            e = np.concatenate([p - p_true, v - v_true])
            nees.append(float(e @ np.linalg.solve(cov, e)))
    rmse_ratio = float(np.sqrt(np.mean(np.square(errors)))) / SIGMA_M
    return rmse_ratio, float(np.mean(nees)), n_outliers, n_outliers_rejected, n_good_rejected


def check_scenario(kind: str, config: dict | None, limit: float) -> float:
    results = [run_scenario(kind, seed, config) for seed in range(N_TRIALS)]
    rmse = np.mean([r[0] for r in results])
    mean_nees = np.mean([r[1] for r in results])
    n_out = sum(r[2] for r in results)
    n_rej = sum(r[3] for r in results)
    n_good_rej = sum(r[4] for r in results)
    print(
        f"\n{kind} ({(config or SCENARIOS[kind])['model']}): RMSE/noise {rmse:.3f}, mean NEES "
        f"{mean_nees:.2f} (dof 6), outliers rejected {n_rej}/{n_out}, good measurements "
        f"rejected {n_good_rej}"
    )
    assert rmse < limit
    assert n_rej == n_out
    # Deterministic motions are not draws from the model: the filter must not be
    # over-confident (NEES far above dof), though it may be conservative.
    assert mean_nees < 2.0 * 6
    assert n_good_rej <= 0.01 * N_TRIALS * 200
    return float(rmse)


@pytest.mark.parametrize("kind", list(SCENARIOS))
def test_scenario_accuracy_and_gating(kind: str) -> None:
    check_scenario(kind, None, RMSE_LIMIT[kind])


@pytest.mark.parametrize("kind", list(SCENARIOS))
def test_imm_one_configuration_for_every_scenario(kind: str) -> None:
    rmse = check_scenario(kind, IMM, IMM_RMSE_LIMIT[kind])
    if kind == "abrupt_stop":
        # The point of the bank: the stop costs far less than with the best single filter.
        single = np.mean([run_scenario(kind, seed)[0] for seed in range(N_TRIALS)])
        assert rmse < 0.7 * single


def steady_state_position_std_ratio(q: float, dt_s: float = 0.05) -> float:
    """The constant-acceleration filter's steady-state posterior position std / noise at 20 Hz.

    Written out here from the textbook model (white jerk of density q, exact discretization,
    Riccati recursion), not taken from the tracker.
    """
    f = np.array([[1.0, dt_s, dt_s**2 / 2], [0.0, 1.0, dt_s], [0.0, 0.0, 1.0]])
    qm = q * np.array(
        [
            [dt_s**5 / 20, dt_s**4 / 8, dt_s**3 / 6],
            [dt_s**4 / 8, dt_s**3 / 3, dt_s**2 / 2],
            [dt_s**3 / 6, dt_s**2 / 2, dt_s],
        ]
    )
    p = np.eye(3)
    for _ in range(2000):
        p = f @ p @ f.T + qm
        gain = p[:, 0] / (p[0, 0] + SIGMA_M**2)
        p = p - np.outer(gain, p[0, :])
    return float(np.sqrt(p[0, 0])) / SIGMA_M


def test_sinusoid_error_is_the_filters_own_accuracy() -> None:
    """The sinusoid's RMSE is what a filter of its smoothness can know at 20 Hz, no more.

    With dropouts, outliers and late measurements the sinusoid's RMSE sits within 15 % of the
    constant-acceleration filter's own steady-state std (0.69 at 0.1 m^2/s^5; measured 0.74).
    Over the process noise, the error is above that std everywhere (lower noise: a smaller std
    but a lag behind the swing; measured 1.07 to 1.9 times it) and never below 0.6 (measured
    best 0.73 at 0.03 m^2/s^5).
    """
    q = SCENARIOS["sinusoidal"]["process_noise"]
    bound = steady_state_position_std_ratio(q)
    rmse = np.mean([run_scenario("sinusoidal", seed)[0] for seed in range(N_TRIALS)])
    print(f"\nsinusoid: RMSE/noise {rmse:.3f}, the filter's own steady-state std {bound:.3f}")
    assert rmse < 1.15 * bound
    for q_other in (0.003, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0):
        config = dict(model="constant_acceleration", process_noise=q_other)
        other = np.mean([run_scenario("sinusoidal", seed, config)[0] for seed in range(N_TRIALS)])
        own = steady_state_position_std_ratio(q_other)
        print(f"  q {q_other:g}: RMSE/noise {other:.3f}, own steady-state std {own:.3f}")
        assert other > own and other > 0.6, (q_other, other, own)


def imm_bank_with_quiet_sojourn(mean_sojourn_s: float) -> dict:
    """The default bank (python/lissom/tracking.py) with another mean time in the quiet mode."""
    return dict(
        model="imm",
        imm_modes=[
            ("constant_velocity", 1e-5, mean_sojourn_s),
            ("constant_acceleration", 0.03, 20.0),
            ("constant_velocity", 0.3, 0.3),
        ],
    )


def test_imm_still_error_is_the_price_of_following_slow_motion() -> None:
    """Why the IMM's still target costs 0.37 where a filter tuned for rest gets 0.27.

    Two parts (measured): 0.27 -> 0.33 is the quiet mode's own process noise (1e-5 m^2/s^3, what
    lets it follow a slow sway; a constant velocity filter with it alone gets 0.33), and
    0.33 -> 0.37 is the mixing: every cycle the quiet mode takes in the other modes' wider
    estimates with the chance of switching to them, which acts as extra process noise. A longer
    quiet sojourn (fewer switches) removes the mixing share (0.33 at 1500 s) but makes the bank
    slower to leave the quiet mode when the target sways (0.1 Hz, 5 cm: 0.57 -> 0.63). No bank
    gets both; the default keeps 60 s.
    """

    def rmse(kind: str, config: dict) -> float:
        return float(np.mean([run_scenario(kind, seed, config)[0] for seed in range(N_TRIALS)]))

    default_bank = tracking.PositionTracker(model="imm").imm_modes
    assert [tuple(m) for m in default_bank] == imm_bank_with_quiet_sojourn(60.0)["imm_modes"]
    quiet_alone = rmse("still", dict(model="constant_velocity", process_noise=1e-5))
    default = rmse("still", imm_bank_with_quiet_sojourn(60.0))
    long_rest = rmse("still", imm_bank_with_quiet_sojourn(1500.0))
    sway_default = rmse("slow_sway", imm_bank_with_quiet_sojourn(60.0))
    sway_long_rest = rmse("slow_sway", imm_bank_with_quiet_sojourn(1500.0))
    print(
        f"\nstill: CV 1e-5 alone {quiet_alone:.3f}, IMM quiet 60 s {default:.3f}, 1500 s "
        f"{long_rest:.3f}; slow sway: 60 s {sway_default:.3f}, 1500 s {sway_long_rest:.3f}"
    )
    assert quiet_alone < long_rest < default
    assert default - long_rest > 0.5 * (default - quiet_alone)
    assert sway_long_rest > sway_default


def test_imm_mode_probabilities_follow_the_motion() -> None:
    tracker = tracking.PositionTracker(measurement_noise_m=SIGMA_M, **IMM)
    assert [m[0] for m in tracker.imm_modes] == [
        "constant_velocity",
        "constant_acceleration",
        "constant_velocity",
    ]
    rng = np.random.default_rng(3)
    quiet, jolt = [], []
    for k in range(121):
        t = 0.05 * k
        p, _ = truth("abrupt_stop", t)
        tracker.update(t, p + rng.normal(0.0, SIGMA_M, 3))
        mu = tracker.mode_probabilities(t)
        assert mu.shape == (3,) and abs(mu.sum() - 1.0) < 1e-12
        quiet.append(mu[0])
        jolt.append(mu[2])
    # Gliding (2-3 s) and resting (5-6 s): the quiet mode; right after the stop: the jolt mode.
    assert min(quiet[40:60]) > 0.8 and min(quiet[100:]) > 0.8
    assert max(jolt[60:66]) > 0.5


def sample_model_run(
    model: str, q: float, rng: np.random.Generator, times: np.ndarray, v_std: float, a_std: float
):
    """Truth drawn exactly from the tracker's own model at the given times."""
    order = 2 if model == "constant_velocity" else 3
    x = np.zeros((order, 3))
    x[0] = rng.normal(0.0, 0.1, 3)
    x[1] = rng.normal(0.0, v_std, 3)
    if order == 3:
        x[2] = rng.normal(0.0, a_std, 3)
    states = []
    t_prev = times[0]
    for t in times:
        dt = t - t_prev
        t_prev = t
        if dt > 0:
            f = np.zeros((order, order))
            qm = np.zeros((order, order))
            for i in range(order):
                for j in range(order):
                    if j >= i:
                        f[i, j] = dt ** (j - i) / _fact(j - i)
                    p = 2 * order - 1 - i - j
                    qm[i, j] = q * dt**p / (p * _fact(order - 1 - i) * _fact(order - 1 - j))
            chol = np.linalg.cholesky(qm + 1e-30 * np.eye(order))
            x = f @ x + chol @ rng.normal(size=(order, 3))
        states.append(x.copy())
    return states


def _fact(n: int) -> float:
    out = 1.0
    for k in range(2, n + 1):
        out *= k
    return out


@pytest.mark.parametrize(("model", "q"), [("constant_velocity", 0.05), ("constant_acceleration", 0.5)])
def test_nees_inside_chi_square_bounds(model: str, q: float) -> None:
    n_runs = max(50, 10 * N_TRIALS)
    rng = np.random.default_rng(11)
    order = 2 if model == "constant_velocity" else 3
    dof = 3 * order
    n_steps = 60
    sums = np.zeros(n_steps)
    for _ in range(n_runs):
        steps = 0.05 + rng.uniform(-0.005, 0.005, n_steps) + 0.05 * (rng.random(n_steps) < 0.2)
        times = np.concatenate([[0.0], np.cumsum(steps[:-1])])
        states = sample_model_run(model, q, rng, times, 0.3, 1.0)
        tracker = tracking.PositionTracker(
            measurement_noise_m=SIGMA_M,
            process_noise=q,
            model=model,
            initial_velocity_std_m_s=0.3,
            initial_acceleration_std_m_s2=1.0,
            gate_probability=1.0,
            lost_after_s=100.0,
        )
        for k, (t, x) in enumerate(zip(times, states, strict=True)):
            assert tracker.update(t, x[0] + rng.normal(0.0, SIGMA_M, 3))
            p, v, a = tracker.predict_state(t)
            est = np.stack([p, v, a])[:order]
            e = (x - est).reshape(-1)  # [p, v, (a)] each xyz, the tracker's ordering
            sums[k] += e @ np.linalg.solve(tracker.covariance(t), e)
    per_step = sums / n_runs
    lo, hi = chi2_bounds(dof, n_runs)
    inside = np.mean((per_step >= lo) & (per_step <= hi))
    print(
        f"\n{model}: mean NEES {per_step.mean():.3f} (dof {dof}), {inside:.0%} of steps in 99% bounds "
        f"[{lo:.2f}, {hi:.2f}] over {n_runs} runs"
    )
    assert inside >= 0.9
    assert abs(per_step.mean() / dof - 1.0) < 0.1


def test_outlier_is_rejected_and_reported() -> None:
    tracker = tracking.PositionTracker(measurement_noise_m=SIGMA_M, process_noise=1e-3)
    for k in range(20):
        assert tracker.update(0.05 * k, ORIGIN)
    assert tracker.update(1.0, ORIGIN + [0.2, 0.0, 0.0]) is False
    assert tracker.last_outcome == "outlier"
    assert tracker.last_mahalanobis2 > tracker.gate_threshold
    assert tracker.counts == {"accepted": 20, "outliers": 1, "too_old": 0}
    p, _ = tracker.predict(1.0)
    assert np.linalg.norm(p - ORIGIN) < 1e-3


def test_lost_after_timeout_and_restart() -> None:
    tracker = tracking.PositionTracker(measurement_noise_m=SIGMA_M, process_noise=1e-3, lost_after_s=0.3)
    assert tracker.status(0.0) == "uninitialized"
    with pytest.raises(tracking.TrackingError) as info:
        tracker.predict(0.0)
    assert info.value.kind == "not_initialized"
    for k in range(10):
        tracker.update(0.05 * k, ORIGIN)
    assert tracker.status(0.45 + 0.29) == "tracking"
    assert tracker.status(0.45 + 0.31) == "lost"
    # Outliers do not keep a track alive.
    assert tracker.update(0.6, ORIGIN + 1.0) is False
    assert tracker.status(0.8) == "lost"
    assert tracker.update(1.0, ORIGIN + 1.0)
    assert tracker.last_outcome == "initialized"
    assert tracker.status(1.0) == "tracking"
    p, v = tracker.predict(1.0)
    np.testing.assert_allclose(p, ORIGIN + 1.0)
    np.testing.assert_allclose(v, 0.0)


def test_late_measurement_equals_in_order_and_too_old_is_rejected() -> None:
    rng = np.random.default_rng(5)
    ms = [(0.05 * k, ORIGIN + [0.1 * 0.05 * k, 0, 0] + rng.normal(0, SIGMA_M, 3)) for k in range(40)]
    a = tracking.PositionTracker(process_noise=0.01)
    b = tracking.PositionTracker(process_noise=0.01)
    for t, z in ms:
        a.update(t, z)
    order = list(range(40))
    for i in range(1, 39, 3):
        order[i], order[i + 1] = order[i + 1], order[i]
    for i in order:
        assert b.update(*ms[i])
    for t in (1.9, 1.95, 2.3):
        np.testing.assert_allclose(a.predict(t)[0], b.predict(t)[0], atol=1e-12)
        np.testing.assert_allclose(a.covariance(t), b.covariance(t), atol=1e-15)
    assert b.update(0.1, ORIGIN) is False
    assert b.last_outcome == "too_old"
    with pytest.raises(tracking.TrackingError):
        b.predict(0.1)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(measurement_noise_m=-0.005), "measurement_noise_m"),
        (dict(measurement_noise_m=float("nan")), "measurement_noise_m"),
        (dict(process_noise=-1.0), "process_noise"),
        (dict(process_noise=float("inf")), "process_noise"),
        (dict(lost_after_s=0.0), "lost_after_s"),
        (dict(gate_probability=1.5), "gate_probability"),
        (dict(model="constant_jerk"), "model"),
        (dict(model="imm", imm_modes=[("constant_velocity", 1e-3, 1.0)]), "imm_modes"),
        (dict(imm_modes=[("constant_velocity", 1e-3, 1.0)] * 2), "imm_modes"),
        (dict(model="imm", imm_modes=[("constant_velocity", 1e-3, 0.0)] * 2), "imm_modes.mean_sojourn_s"),
        (dict(model="imm", imm_modes=[("constant_velocity", -1.0, 1.0)] * 2), "imm_modes.process_noise"),
    ],
)
def test_bad_configuration_names_the_argument(kwargs: dict, field: str) -> None:
    with pytest.raises(lissom.InvalidInputError) as info:
        tracking.PositionTracker(**kwargs)
    assert info.value.field == field
    assert field in str(info.value)
    assert isinstance(info.value, ValueError)


def test_pose_tracker_has_no_imm() -> None:
    with pytest.raises(lissom.InvalidInputError) as info:
        tracking.PoseTracker(model="imm")
    assert info.value.field == "model"


def test_bad_measurements_name_the_argument() -> None:
    tracker = tracking.PositionTracker()
    with pytest.raises(lissom.InvalidInputError, match="t_s"):
        tracker.update(float("nan"), ORIGIN)
    with pytest.raises(lissom.InvalidInputError, match=r"position\[1\] = inf"):
        tracker.update(0.0, [0.0, float("inf"), 0.0])
    with pytest.raises(lissom.InvalidInputError, match="shape"):
        tracker.update(0.0, [0.0, 1.0])
    with pytest.raises(lissom.InvalidInputError, match="covariance"):
        tracker.update(0.0, ORIGIN, covariance=-np.eye(3))
    with pytest.raises(lissom.InvalidInputError, match="covariance"):
        tracker.update(0.0, ORIGIN, covariance=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]])
    assert tracker.status(0.0) == "uninitialized"


def test_constant_acceleration_model_recovers_acceleration() -> None:
    rng = np.random.default_rng(9)
    acc = np.array([0.4, -0.2, 0.1])
    tracker = tracking.PositionTracker(model="constant_acceleration", process_noise=1e-3)
    assert tracker.state_dim == 9
    for k in range(200):
        t = 0.05 * k
        tracker.update(t, ORIGIN + 0.5 * acc * t * t + rng.normal(0, SIGMA_M, 3))
    p, v, a = tracker.predict_state(10.0)
    np.testing.assert_allclose(a, acc, atol=0.05)
    np.testing.assert_allclose(v, acc * 10.0, atol=0.05)


def rotation_about(axis, angle):
    return frames.so3_exp(np.asarray(axis, float) / np.linalg.norm(axis) * angle)


def test_pose_tracker_orientation_nees_and_flip_rejection() -> None:
    rng = np.random.default_rng(21)
    sigma_rad = 0.02
    q_rot = 0.2
    n_runs = max(50, 10 * N_TRIALS)
    n_steps = 40
    sums = np.zeros(n_steps)
    for _ in range(n_runs):
        tracker = tracking.PoseTracker(
            measurement_noise_rad=sigma_rad,
            angular_process_noise=q_rot,
            process_noise=0.05,
            initial_angular_velocity_std_rad_s=0.5,
            gate_probability=1.0,
        )
        r = frames.so3_exp(rng.normal(0, 2.0, 3))
        w = rng.normal(0, 0.5, 3)
        t = 0.0
        for k in range(n_steps):
            t_next = 0.05 * k
            while t < t_next - 1e-12:
                h = min(1e-3, t_next - t)
                w = w + rng.normal(0, np.sqrt(q_rot * h), 3)
                r = frames.so3_exp(w * h) @ r
                t += h
            pose = np.eye(4)
            pose[:3, :3] = frames.so3_exp(rng.normal(0, sigma_rad, 3)) @ r
            pose[:3, 3] = ORIGIN
            assert tracker.update(t_next, pose)
            est, _, w_est = tracker.predict(t_next)
            e = np.concatenate([frames.so3_log(r @ est[:3, :3].T), w - w_est])
            _, cov_rot = tracker.covariance(t_next)
            sums[k] += e @ np.linalg.solve(cov_rot, e)
    per_step = sums / n_runs
    lo, hi = chi2_bounds(6, n_runs)
    inside = np.mean((per_step >= lo) & (per_step <= hi))
    print(
        f"\norientation: mean NEES {per_step.mean():.3f} (dof 6), "
        f"{inside:.0%} of steps in [{lo:.2f}, {hi:.2f}]"
    )
    assert inside >= 0.9
    assert abs(per_step.mean() / 6 - 1) < 0.1

    # A marker seen upside down (position fine, rotation off by ~180 deg) is gated out.
    tracker = tracking.PoseTracker(
        measurement_noise_rad=sigma_rad, angular_process_noise=1e-3, process_noise=1e-3
    )
    pose = np.eye(4)
    pose[:3, 3] = ORIGIN
    for k in range(20):
        assert tracker.update(0.05 * k, pose)
    flipped = pose.copy()
    flipped[:3, :3] = rotation_about([1, 0, 0], np.pi * 0.99)
    assert tracker.update(1.0, flipped) is False
    assert tracker.last_outcome == "outlier"
    with pytest.raises(lissom.InvalidInputError, match="parent_from_object"):
        tracker.update(1.05, np.diag([1.0, 1.0, -1.0, 1.0]))


def test_pose_tracker_feeds_moving_frame_composition() -> None:
    """Mode 2: a grasp point fixed in a turning object, through the tracker's frame motion."""
    w = np.array([0.0, 0.0, 0.5])
    v = np.array([0.1, 0.0, 0.0])
    tracker = tracking.PoseTracker(process_noise=1e-4, angular_process_noise=1e-4, measurement_noise_rad=0.01)
    for k in range(100):
        t = 0.05 * k
        pose = np.eye(4)
        pose[:3, :3] = frames.so3_exp(w * t)
        pose[:3, 3] = ORIGIN + v * t
        tracker.update(t, pose)
    motion = tracker.frame_motion(5.0)
    pose_m, v_m, w_m, a_m, alpha_m = motion
    p, pv, pa = frames.point_in_parent(
        pose_m,
        linear_velocity=v_m,
        angular_velocity=w_m,
        linear_acceleration=a_m,
        angular_acceleration=alpha_m,
        point_position=[0.1, 0.0, 0.0],
    )
    r = pose_m[:3, :3] @ [0.1, 0.0, 0.0]
    np.testing.assert_allclose(pv, v + np.cross(w, r), atol=2e-3)
    np.testing.assert_allclose(pa, np.cross(w, np.cross(w, r)), atol=2e-3)
