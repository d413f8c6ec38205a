"""Position tracker accuracy over a sweep of hand motions: RMSE relative to the measurement noise.

Usage: .venv/bin/python bench/tracking_accuracy_sweep.py [--seeds N] [--out DIR]

Prints (and with --out writes DIR/{setup.md,raw.csv,summary.md}) the RMSE / noise of the
position estimate for sinusoids over a grid of frequencies and amplitudes and for
minimum-jerk reaches, with the vision of python/tests/test_tracking.py: 20 Hz +-5 ms, 10 %
dropouts, 3 % outliers 15-30 cm off, 5 mm per axis. The error is measured two ways:

* ``capture``: the filtered estimate at each measurement's capture time, right after it is
  used (what python/tests/test_tracking.py reports);
* ``control``: what the controller gets. Each measurement arrives 40-70 ms after its capture
  (stereo matching and transport; so some arrive out of order), the 100 Hz control loop hands
  every arrived measurement to the tracker (with its capture time) and predicts to the
  control time. This includes the extrapolation across the latency.

Filters: the constant-velocity and constant-acceleration models with the process noise that is
best for that cell out of a grid (an oracle tuning no real tracker has), and the IMM with its
default bank (one configuration for everything). ``bound`` is the constant-acceleration
filter's own steady-state position standard deviation at 20 Hz for the best process noise of
the cell, relative to the noise: what a filter matched to motions of that jerk can claim. The
NEES columns are the IMM's mean normalized squared position error (3 degrees of freedom, so 3
when its covariance is honest; far above 3 it is over-confident). The ``sway`` columns are the
IMM with ``tracking.SWAYING_IMM_MODES`` (the default bank plus a harmonic-oscillator mode that
learns the frequency online), its capture and control errors and NEES.

Why the sweep: how fast does a hand move during a hand-over? Point-to-point arm movements of
intermediate speed last about 0.5 s (Nagasaki 1989, Exp Brain Res 74:319-326) with a
bell-shaped, minimum-jerk-like speed profile (Atkeson and Hollerbach 1985, J Neurosci
5(9):2318-2330); a 0.3 m reach in 0.5 s peaks at 1.1 m/s, 6.9 m/s^2, 144 m/s^3. Such a reach is
half a period of a ~1 Hz oscillation; voluntary closed-loop hand control is limited to about
1 Hz (Controzzi et al. 2018, Exp Brain Res 236:3363-3377). A person holding an object out and
waiting sways far more gently: the 0.25 Hz, 10 cm sinusoid of the tests (0.22 m/s).
"""

from __future__ import annotations

import argparse
import datetime as dt
import platform
import subprocess
from pathlib import Path

import numpy as np
from lissom import tracking

SIGMA_M = 0.005
ORIGIN = np.array([0.5, 0.1, 1.0])
AXIS_SHAPE = np.array([1.0, 0.5, 0.8])  # per-axis amplitude share, as the tests' sinusoid
FREQUENCIES_HZ = [0.1, 0.25, 0.5, 1.0, 2.0]
AMPLITUDES_M = [0.02, 0.05, 0.1, 0.2]
CV_Q = [1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0]
CA_Q = [1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0, 1000.0]
DURATION_S = 10.0
WARMUP_S = 1.0


def sinusoid(f_hz: float, amplitude_m: float):
    w = 2 * np.pi * f_hz
    a = amplitude_m * AXIS_SHAPE
    return lambda t: ORIGIN + a * np.sin(w * t)


def reaches(distance_m: float, duration_s: float):
    """Minimum-jerk reaches back and forth along (1, 0.5, 0.8), resting 0.5 s between."""
    direction = AXIS_SHAPE / np.linalg.norm(AXIS_SHAPE)
    period = 2 * (duration_s + 0.5)

    def s(u: float) -> float:
        u = min(max(u, 0.0), 1.0)
        return 10 * u**3 - 15 * u**4 + 6 * u**5

    def truth(t: float) -> np.ndarray:
        phase = t % period
        half = duration_s + 0.5
        if phase < half:
            x = s(phase / duration_s)
        else:
            x = 1.0 - s((phase - half) / duration_s)
        return ORIGIN + direction * distance_m * x

    return truth


def measurements(truth, seed: int):
    rng = np.random.default_rng(seed)
    out = []
    t = 0.0
    while t < DURATION_S:
        if not out or rng.random() > 0.10:
            p = truth(t)
            if len(out) > 10 and rng.random() < 0.03:
                d = rng.normal(size=3)
                z = p + d / np.linalg.norm(d) * rng.uniform(0.15, 0.30)
                outlier = True
            else:
                z = p + rng.normal(0.0, SIGMA_M, 3)
                outlier = False
            arrival = t + rng.uniform(0.040, 0.070)
            out.append((t, arrival, z, outlier))
        t += 0.05 + rng.uniform(-0.005, 0.005)
    return out


def run(config: dict, truth, seed: int) -> tuple[float, float, float, float]:
    """(capture RMSE / noise, control RMSE / noise, mean position NEES at capture and control)."""
    ms = measurements(truth, seed)
    arrivals = sorted(ms, key=lambda m: m[1])
    tracker = tracking.PositionTracker(measurement_noise_m=SIGMA_M, initial_velocity_std_m_s=0.5, **config)
    capture_err, control_err, capture_nees, control_nees = [], [], [], []

    def error_and_nees(t: float) -> tuple[np.ndarray, float]:
        e = tracker.predict(t)[0] - truth(t)
        return e, float(e @ np.linalg.solve(tracker.covariance(t)[:3, :3], e))

    k = 0
    for t_c in np.arange(0.0, DURATION_S, 0.01):
        while k < len(arrivals) and arrivals[k][1] <= t_c:
            t_m, _, z, outlier = arrivals[k]
            tracker.update(t_m, z)
            k += 1
            if t_m > WARMUP_S and not outlier and tracker.last_accepted_s == t_m:
                e, nees = error_and_nees(t_m)
                capture_err.append(e)
                capture_nees.append(nees)
        if t_c > WARMUP_S:
            e, nees = error_and_nees(t_c)
            control_err.append(e)
            control_nees.append(nees)

    def ratio(e):
        return float(np.sqrt(np.mean(np.square(e)))) / SIGMA_M

    return ratio(capture_err), ratio(control_err), float(np.mean(capture_nees)), float(np.mean(control_nees))


def mean_over_seeds(config: dict, truth, seeds: int) -> tuple[float, float, float, float]:
    r = np.array([run(config, truth, s) for s in range(seeds)])
    return tuple(float(x) for x in r.mean(axis=0))  # type: ignore[return-value]


def steady_state_std_ratio(q: float, dt_s: float = 0.05) -> float:
    """Steady-state posterior position std / noise of the constant-acceleration filter (per axis)."""
    f = np.array([[1, dt_s, dt_s**2 / 2], [0, 1, dt_s], [0, 0, 1]])
    qm = q * np.array(
        [
            [dt_s**5 / 20, dt_s**4 / 8, dt_s**3 / 6],
            [dt_s**4 / 8, dt_s**3 / 3, dt_s**2 / 2],
            [dt_s**3 / 6, dt_s**2 / 2, dt_s],
        ]
    )
    p = np.eye(3)
    for _ in range(5000):
        p = f @ p @ f.T + qm
        k = p[:, 0] / (p[0, 0] + SIGMA_M**2)
        p = p - np.outer(k, p[0, :])
    return float(np.sqrt(p[0, 0])) / SIGMA_M


def best(configs: list[dict], truth, seeds: int):
    """The configuration best at capture times, with its (capture, control) ratios."""
    scored = [(mean_over_seeds(c, truth, seeds), c) for c in configs]
    (cap, _, _, _), c = min(scored, key=lambda s: s[0][0])
    ctl_best = min(s[0][1] for s in scored)
    return cap, ctl_best, c


def cells():
    for f in FREQUENCIES_HZ:
        for a in AMPLITUDES_M:
            w = 2 * np.pi * f
            yield f"sin {f:g} Hz {100 * a:g} cm", sinusoid(f, a), a * w, a * w**3
    for d, t in [(0.3, 1.0), (0.3, 0.5)]:
        yield f"reach {100 * d:g} cm {t:g} s", reaches(d, t), 1.875 * d / t, 60 * d / t**3


def commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
        return out.stdout.strip() or "unknown"
    except OSError:
        return "unknown"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    cv = [dict(model="constant_velocity", process_noise=q) for q in CV_Q]
    ca = [dict(model="constant_acceleration", process_noise=q) for q in CA_Q]
    header = (
        "| motion | peak speed m/s | peak jerk m/s^3 | CV capture | CV control | CA capture | "
        "CA control | CA q | bound | IMM capture | IMM control | IMM NEES capture | IMM NEES control | "
        "sway capture | sway control | sway NEES capture | sway NEES control |"
    )
    lines = [header, "|" + "---|" * 17]
    raw = [
        "motion,peak_speed,peak_jerk,cv_capture,cv_control,ca_capture,ca_control,ca_q,bound,"
        "imm_capture,imm_control,imm_nees_capture,imm_nees_control,"
        "sway_capture,sway_control,sway_nees_capture,sway_nees_control"
    ]
    sway = dict(model="imm", imm_modes=tracking.SWAYING_IMM_MODES)
    print(header, flush=True)
    for name, truth, v_peak, j_peak in cells():
        cv_cap, cv_ctl, _ = best(cv, truth, args.seeds)
        ca_cap, ca_ctl, ca_c = best(ca, truth, args.seeds)
        imm_cap, imm_ctl, imm_nees_cap, imm_nees_ctl = mean_over_seeds(dict(model="imm"), truth, args.seeds)
        sw_cap, sw_ctl, sw_nees_cap, sw_nees_ctl = mean_over_seeds(sway, truth, args.seeds)
        bound = steady_state_std_ratio(ca_c["process_noise"])
        row = (
            f"| {name} | {v_peak:.2f} | {j_peak:.3g} | {cv_cap:.2f} | {cv_ctl:.2f} | {ca_cap:.2f} | "
            f"{ca_ctl:.2f} | {ca_c['process_noise']:g} | {bound:.2f} | {imm_cap:.2f} | {imm_ctl:.2f} | "
            f"{imm_nees_cap:.1f} | {imm_nees_ctl:.1f} | {sw_cap:.2f} | {sw_ctl:.2f} | {sw_nees_cap:.1f} | "
            f"{sw_nees_ctl:.1f} |"
        )
        print(row, flush=True)
        lines.append(row)
        raw.append(
            f"{name},{v_peak:.4f},{j_peak:.4g},{cv_cap:.4f},{cv_ctl:.4f},{ca_cap:.4f},{ca_ctl:.4f},"
            f"{ca_c['process_noise']:g},{bound:.4f},{imm_cap:.4f},{imm_ctl:.4f},{imm_nees_cap:.3f},"
            f"{imm_nees_ctl:.3f},{sw_cap:.4f},{sw_ctl:.4f},{sw_nees_cap:.3f},{sw_nees_ctl:.3f}"
        )
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "raw.csv").write_text("\n".join(raw) + "\n")
        (args.out / "summary.md").write_text("\n".join(lines) + "\n")
        (args.out / "setup.md").write_text(
            f"Run {dt.datetime.now(dt.UTC).isoformat(timespec='seconds')} on "
            f"{platform.platform()}, Python {platform.python_version()}, lissom at commit "
            f"{commit()}.\n\n"
            f"Command: .venv/bin/python bench/tracking_accuracy_sweep.py --seeds {args.seeds} "
            f"--out {args.out}\n\nScenario and columns: see the docstring of "
            "bench/tracking_accuracy_sweep.py.\n"
        )


if __name__ == "__main__":
    main()
