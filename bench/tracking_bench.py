"""Per-call time of the trackers (Python API, same process): update and predict.

Usage: .venv/bin/python bench/tracking_bench.py [--calls N] [--repeats R] [--out DIR]

Writes DIR/{setup.md,raw.csv,summary.md}, DIR defaulting to bench/runs/<date>-tracking.
Each case feeds a 20 Hz noisy trajectory and times every call with perf_counter_ns; the
summary reports median, p99 and max per call (worst case matters for a control loop).
The numbers include the Python call overhead and numpy conversions of the public API.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import subprocess
import time
from pathlib import Path

import lissom
import numpy as np
from lissom import tracking


def cases():
    yield "position_cv", lambda: tracking.PositionTracker(process_noise=0.01), "position"
    yield (
        "position_ca",
        lambda: tracking.PositionTracker(process_noise=0.1, model="constant_acceleration"),
        "position",
    )
    yield "position_imm", lambda: tracking.PositionTracker(model="imm"), "position"
    yield (
        "position_imm_swaying",
        lambda: tracking.PositionTracker(model="imm", imm_modes=tracking.SWAYING_IMM_MODES),
        "position",
    )
    yield "pose_cv", lambda: tracking.PoseTracker(process_noise=0.01, angular_process_noise=0.01), "pose"


def measure(make, kind: str, n_calls: int, rng: np.random.Generator):
    tracker = make()
    times = np.arange(n_calls) * 0.05
    p = np.stack([0.1 * np.sin(times), 0.1 * np.cos(times), 1.0 + 0.05 * times], axis=1)
    p += rng.normal(0, 0.005, p.shape)
    poses = None
    if kind == "pose":
        poses = np.repeat(np.eye(4)[None], n_calls, axis=0)
        for k in range(n_calls):
            c, s = np.cos(0.3 * times[k]), np.sin(0.3 * times[k])
            poses[k, :3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
            poses[k, :3, 3] = p[k]
    late = np.zeros(n_calls, bool)
    late[3::10] = True  # every tenth measurement arrives 70 ms late
    update_ns = np.empty(n_calls)
    late_ns = []
    predict_ns = np.empty(n_calls)
    clock = time.perf_counter_ns
    for k in range(n_calls):
        t_meas = times[k] - (0.07 if late[k] else 0.0)
        z = poses[k] if poses is not None else p[k]
        t0 = clock()
        tracker.update(t_meas, z)
        t1 = clock()
        tracker.predict(times[k] + 0.08)
        t2 = clock()
        update_ns[k] = t1 - t0
        predict_ns[k] = t2 - t1
        if late[k]:
            late_ns.append(t1 - t0)
    in_order = update_ns[~late]
    return {"update": in_order, "update_late": np.array(late_ns), "predict": predict_ns}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--calls", type=int, default=int(os.environ.get("LISSOM_BENCH_CALLS", "5000")))
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    out = args.out or Path(__file__).parent / "runs" / f"{dt.date.today().isoformat()}-tracking"
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    rows = []
    for name, make, kind in cases():
        measure(make, kind, 500, rng)  # warm-up
        for repeat in range(args.repeats):
            for op, ns in measure(make, kind, args.calls, rng).items():
                rows.extend((name, op, repeat, int(v)) for v in ns)
    with open(out / "raw.csv", "w") as f:
        f.write("case,operation,repeat,ns\n")
        f.writelines(f"{a},{b},{c},{d}\n" for a, b, c, d in rows)
    lines = [
        "# Tracker per-call time (Python API)",
        "",
        f"{args.calls} calls x {args.repeats} repeats per case; 20 Hz trajectory; every tenth",
        "measurement 70 ms late (re-ordering path, reported separately as `update_late`).",
        "",
        "Max is dominated by the shared 2-core machine (other engineers compiling at the same",
        "time): read median and p99 as the cost, max as an upper bound under load.",
        "",
        "| case | operation | calls | median (us) | p99 (us) | max (us) |",
        "|---|---|---|---|---|---|",
    ]
    keys = sorted({(r[0], r[1]) for r in rows}, key=lambda k: (k[0], k[1]))
    for case, op in keys:
        ns = np.array([r[3] for r in rows if r[0] == case and r[1] == op], float)
        lines.append(
            f"| {case} | {op} | {len(ns)} | {np.median(ns) / 1e3:.2f} | "
            f"{np.percentile(ns, 99) / 1e3:.2f} | {ns.max() / 1e3:.1f} |"
        )

    # The IMM (a bank of three filters) against the single constant-velocity filter, measured
    # in this process: the ratio of the medians per operation.
    def median_ns(case: str, op: str) -> float:
        return float(np.median([r[3] for r in rows if r[0] == case and r[1] == op]))

    lines += [
        "",
        "| operation | position_imm / position_cv (medians) | position_imm_swaying / position_cv |",
        "|---|---|---|",
    ]
    for op in ("update", "update_late", "predict"):
        cv = median_ns("position_cv", op)
        lines.append(
            f"| {op} | {median_ns('position_imm', op) / cv:.2f} | "
            f"{median_ns('position_imm_swaying', op) / cv:.2f} |"
        )
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True
        ).stdout.strip()
    except OSError:
        rev = "unknown"
    cpu = "unknown"
    if Path("/proc/cpuinfo").exists():
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    setup = [
        "# Setup",
        "",
        f"- date: {dt.datetime.now().isoformat(timespec='seconds')}",
        f"- machine: {platform.machine()}, {os.cpu_count()} cores ({cpu}); shared with other builds",
        f"- python {platform.python_version()}, numpy {np.__version__}, lissom {lissom.__version__}",
        f"- git HEAD {rev} plus the uncommitted working tree",
        "- build: `maturin develop --release` (lto thin, codegen-units 1)",
        "- command: `.venv/bin/python bench/tracking_bench.py "
        f"--calls {args.calls} --repeats {args.repeats}`",
        "- timer: time.perf_counter_ns around each call (includes ~0.1 us timer overhead)",
    ]
    (out / "setup.md").write_text("\n".join(setup) + "\n")
    print((out / "summary.md").read_text())


if __name__ == "__main__":
    main()
