"""The IMM bank with a harmonic-oscillator mode that learns the sway's frequency online.

Same vision as python/tests/test_tracking.py (20 Hz +-5 ms, 10 % dropouts, 3 % outliers 15-30 cm
off, 5 mm per axis, every fourth measurement late; RMSE of the position at the capture times
after 1 s, relative to the noise; runs from LISSOM_TRACKING_TRIALS, default 10).

Measured (10 runs; the default bank ``model="imm"`` in brackets): still 0.35 (0.37), constant
velocity 0.35 (0.37), the 0.25 Hz, 10 cm sinusoid 0.45 (0.73), abrupt stop 0.45 (0.46). At
frequencies and amplitudes the bank was not given (it has no fixed frequency: the oscillator
starts at 0.4 Hz and estimates ``omega^2`` in its state): 0.37 Hz, 6 cm 0.39 (0.84), with the
axes out of phase 0.41 (0.83), 0.8 Hz, 4 cm 0.43 (0.99), 1 Hz, 10 cm 0.36 (1.80), 0.1 Hz, 5 cm
(one period in the run) 0.53 (0.57); the frequency estimate at 10 s is within 1-3 % of the
truth from 0.25 Hz up. A sway whose frequency drifts +-20 % and amplitude +-30 % (not a clean
oscillation): 0.25 Hz, 10 cm 0.64 (0.75), 0.5 Hz, 5 cm 0.74 (1.37); the mode probabilities hand
it to the constant-acceleration mode, so it is no worse than without the oscillator.

Not better: minimum-jerk reaches back and forth (30 cm in 1 s or 0.5 s, resting 0.5 s between).
Same RMSE (1.36 against 1.39, 2.77 against 2.78), but the NEES is about three times the default
bank's (58 against 20, 127 against 65; both far above its 6 degrees of freedom): at rest the
quiet mode takes nearly all the probability (0.99 against 0.5-0.8 with the default bank, whose
constant-acceleration mode keeps a share), so the onset of the next reach is a bigger surprise.
That is why the oscillator bank is an option and not the default.

Why the sinusoid is not lower: the 1 s warm-up is a quarter of its period, and the frequency
takes about half a period to learn; with the true frequency given (an oracle, prototype) the bank
reaches 0.40-0.44, and from 3 s on the error is about 0.35.
"""

from __future__ import annotations

import lissom
import numpy as np
import pytest
from lissom import tracking
from test_tracking import (
    IMM_RMSE_LIMIT,
    N_TRIALS,
    ORIGIN,
    SIGMA_M,
    check_scenario,
    measurements,
    run_scenario,
)

SWAYING = dict(model="imm", imm_modes=tracking.SWAYING_IMM_MODES)
DEFAULT = dict(model="imm")
AXIS_SHAPE = np.array([1.0, 0.5, 0.8])


class Motion:
    """A trajectory ``t -> (p, v)`` with a name for the test output."""

    def __init__(self, name: str, truth) -> None:
        self.name, self.truth = name, truth

    def __call__(self, t: float):
        return self.truth(t)

    def __str__(self) -> str:
        return self.name


def sinusoid(f_hz: float, amplitude_m: float, phase_rad=(0.0, 0.0, 0.0)) -> Motion:
    w = 2 * np.pi * f_hz
    a = amplitude_m * AXIS_SHAPE
    ph = np.asarray(phase_rad)
    return Motion(
        f"sinusoid {f_hz:g} Hz, {100 * amplitude_m:g} cm, phases {tuple(phase_rad)}",
        lambda t: (ORIGIN + a * np.sin(w * t + ph), a * w * np.cos(w * t + ph)),
    )


def drifting_sway(f_hz: float, amplitude_m: float) -> Motion:
    """Frequency +-20 % over 7 s, amplitude +-30 % over 5 s: a person, not a metronome."""
    w0 = 2 * np.pi * f_hz

    def truth(t: float):
        phase = w0 * t - 0.2 * w0 * 7 / (2 * np.pi) * np.cos(2 * np.pi * t / 7)
        rate = w0 * (1 + 0.2 * np.sin(2 * np.pi * t / 7))
        amp = amplitude_m * (1 + 0.3 * np.sin(2 * np.pi * t / 5 + 1.0))
        amp_rate = amplitude_m * 0.3 * 2 * np.pi / 5 * np.cos(2 * np.pi * t / 5 + 1.0)
        return (
            ORIGIN + AXIS_SHAPE * amp * np.sin(phase),
            AXIS_SHAPE * (amp_rate * np.sin(phase) + amp * rate * np.cos(phase)),
        )

    return Motion(f"drifting sway {f_hz:g} Hz, {100 * amplitude_m:g} cm", truth)


def mean_rmse(kind, config: dict) -> float:
    return float(np.mean([run_scenario(kind, seed, config)[0] for seed in range(N_TRIALS)]))


def test_swaying_bank_is_the_default_bank_plus_an_oscillator_before_the_jolt() -> None:
    default = tracking.PositionTracker(model="imm").imm_modes
    assert tracking.SWAYING_IMM_MODES == default[:2] + [("oscillator", 1e-5, 20.0)] + default[2:]


# Still, gliding and the stop must stay within the default bank's limits; the sinusoid must be
# well below the noise (measured 0.45).
SWAYING_RMSE_LIMIT = {**IMM_RMSE_LIMIT, "sinusoidal": 0.5}


@pytest.mark.parametrize("kind", list(SWAYING_RMSE_LIMIT))
def test_swaying_bank_one_configuration_for_every_scenario(kind: str) -> None:
    rmse = check_scenario(kind, SWAYING, SWAYING_RMSE_LIMIT[kind])
    if kind == "sinusoidal":
        # What the oscillator buys: the default bank sits at the polynomial models' floor (0.73).
        assert rmse < 0.7 * mean_rmse(kind, DEFAULT)


@pytest.mark.parametrize(
    ("f_hz", "amplitude_m", "phase_rad"),
    [
        (0.37, 0.06, (0.0, 0.0, 0.0)),
        (0.37, 0.06, (0.0, 1.0, 2.0)),
        (0.8, 0.04, (0.0, 0.0, 0.0)),
        (1.0, 0.10, (0.0, 0.0, 0.0)),
    ],
)
def test_swaying_bank_learns_frequencies_it_was_not_given(f_hz: float, amplitude_m: float, phase_rad) -> None:
    truth = sinusoid(f_hz, amplitude_m, phase_rad)
    rmse = check_scenario(truth, SWAYING, 0.5)
    default = mean_rmse(truth, DEFAULT)
    print(f"  default bank {default:.3f}")
    assert rmse < 0.6 * default
    for seed in range(N_TRIALS):
        tracker = tracking.PositionTracker(
            measurement_noise_m=SIGMA_M, initial_velocity_std_m_s=0.5, **SWAYING
        )
        for t, z, _ in measurements(truth, seed):
            tracker.update(t, z)
        f_est = tracker.oscillator_frequency_hz(tracker.last_accepted_s)
        assert abs(f_est / f_hz - 1) < 0.03, (seed, f_est)


@pytest.mark.parametrize(("f_hz", "amplitude_m"), [(0.25, 0.1), (0.5, 0.05)])
def test_swaying_bank_is_no_worse_on_a_drifting_sway(f_hz: float, amplitude_m: float) -> None:
    # Not a clean oscillation: the bank must hand it to its polynomial modes, honestly (NEES
    # and gating checked by check_scenario).
    truth = drifting_sway(f_hz, amplitude_m)
    rmse = check_scenario(truth, SWAYING, 0.8)
    default = mean_rmse(truth, DEFAULT)
    print(f"  default bank {default:.3f}")
    assert rmse < default


def test_oscillator_frequency_is_none_without_an_oscillator_mode() -> None:
    for config in (DEFAULT, dict(model="constant_velocity")):
        tracker = tracking.PositionTracker(**config)
        tracker.update(0.0, ORIGIN)
        assert tracker.oscillator_frequency_hz(0.0) is None
    tracker = tracking.PositionTracker(**SWAYING)
    with pytest.raises(tracking.TrackingError):
        tracker.oscillator_frequency_hz(0.0)
    tracker.update(0.0, ORIGIN)
    # Before any swing: the prior, 0.4 Hz.
    assert tracker.oscillator_frequency_hz(0.0) == pytest.approx(0.4)


def test_oscillator_is_an_imm_mode_only() -> None:
    with pytest.raises(lissom.InvalidInputError) as info:
        tracking.PositionTracker(model="oscillator")
    assert info.value.field == "model"
    with pytest.raises(lissom.InvalidInputError) as info:
        tracking.PoseTracker(model="oscillator")  # type: ignore[arg-type]
    assert info.value.field == "model"
    too_many = [("constant_velocity", 1e-3, 1.0)] * 2 + [("oscillator", 1e-5, 1.0)] * 3
    with pytest.raises(lissom.InvalidInputError) as info:
        tracking.PositionTracker(model="imm", imm_modes=too_many)
    assert info.value.field == "imm_modes"
