"""Per-cycle time of ``Controller::step`` in a busy scenario against Ruckig's 7-DoF calculate,
in the same process.

Usage: .venv/bin/python bench/controller_bench.py [--cycles N] [--out DIR]

Busy scenario: mode 1 tracking of an object that moves on a circle, a 20 Hz noisy and late
measurement stream, a person with five body capsules (head, torso, upper arm, forearm, hand)
near the arm, so every cycle runs the tracker, the cost maps, the clearance monitor (current
configuration plus a swept check of the stopping horizon), the Cartesian OTG, the velocity IK
and the joint guard's 7-DoF OTG.

Timings:
* ``step``: time inside the Rust ``Controller::step``, measured by the binding with
  ``Instant`` around the call (no Python conversion in it). ``step_py`` is the whole Python call.
* ``ruckig_calculate``: ``Ruckig.calculate`` on random 7-DoF problems (non-zero start and
  target velocities and accelerations, LWR-IV-like limits), timed with perf_counter_ns around
  the Python call, so it includes pybind11's call overhead.
* ``ruckig_update``: Ruckig's own ``calculation_duration`` of an ``update`` that must
  recalculate (new input each call), measured inside C++: the like-for-like number for ``step``.

Writes DIR/{setup.md,raw.csv,summary.md}, DIR defaulting to bench/runs/<date>-controller.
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
import ruckig
from lissom import robot
from lissom.controller import Controller, ControllerConfig, Human, Observation


def object_at(t: float) -> np.ndarray:
    return np.array(
        [-0.55 + 0.1 * np.cos(0.8 * t), -0.1 + 0.15 * np.sin(0.8 * t), 0.5 + 0.05 * np.sin(1.3 * t)]
    )


def person(t: float) -> Human:
    x = -1.25 + 0.05 * np.sin(0.5 * t)
    head, shoulder = [x, 0.0, 1.6], [x, -0.2, 1.4]
    hand = [x + 0.45, -0.25, 1.0]
    elbow = [x + 0.2, -0.25, 1.15]
    return Human(
        t_s=t,
        head=head,
        gaze=[1.0, 0.0, -0.5],
        shoulder=shoulder,
        capsules=[
            (head, head, 0.11),
            ([x, 0.0, 0.9], [x, 0.0, 1.4], 0.17),
            (shoulder, elbow, 0.05),
            (elbow, hand, 0.04),
            (hand, hand, 0.045),
        ],
        looking=True,
    )


def controller_times(n_cycles: int, rng: np.random.Generator) -> tuple[dict[str, np.ndarray], float]:
    arm = robot.lwr4()
    q0 = np.array([0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0])
    ctl = Controller(ControllerConfig(robot=arm, q0=q0, cycle_s=0.01, measurement_noise_m=0.004))
    ctl.track()
    q, qd = q0.copy(), np.zeros(7)
    inner, outer, states = [], [], []
    clock = time.perf_counter_ns
    for k in range(n_cycles):
        t = k * 0.01
        vision = []
        if k % 5 == 0:
            tc = t - 0.04
            vision = [(tc, object_at(tc) + rng.normal(0, 0.004, 3))]
        obs = Observation(t_s=t, q=q, qd=qd, vision=vision, human=person(t))
        t0 = clock()
        cmd = ctl.step(obs)
        t1 = clock()
        q, qd = cmd.q, cmd.qd
        inner.append(cmd.step_ns)
        outer.append(t1 - t0)
        states.append(cmd.state)
    executing = np.array([s == "executing" for s in states])
    times = {"step": np.array(inner)[executing], "step_py": np.array(outer)[executing]}
    return times, float(executing.mean())


def ruckig_times(n_calls: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    vmax = np.radians([110, 110, 128, 128, 204, 184, 184])
    amax, jmax = vmax / 0.4, vmax / 0.04
    otg = ruckig.Ruckig(7, 0.01)
    traj = ruckig.Trajectory(7)
    out = ruckig.OutputParameter(7)
    calc, upd = [], []
    clock = time.perf_counter_ns
    for _ in range(n_calls):
        inp = ruckig.InputParameter(7)
        inp.current_position = rng.uniform(-1.5, 1.5, 7).tolist()
        inp.current_velocity = (rng.uniform(-0.5, 0.5, 7) * vmax).tolist()
        inp.current_acceleration = (rng.uniform(-0.5, 0.5, 7) * amax).tolist()
        inp.target_position = rng.uniform(-1.5, 1.5, 7).tolist()
        inp.target_velocity = (rng.uniform(-0.3, 0.3, 7) * vmax).tolist()
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = vmax.tolist(), amax.tolist(), jmax.tolist()
        t0 = clock()
        result = otg.calculate(inp, traj)
        t1 = clock()
        if result not in (ruckig.Result.Working, ruckig.Result.Finished):
            continue
        calc.append(t1 - t0)
        otg.reset()
        otg.update(inp, out)
        upd.append(out.calculation_duration * 1e3)
    return {"ruckig_calculate": np.array(calc), "ruckig_update": np.array(upd)}


def quantiles(ns: np.ndarray) -> tuple[float, float, float, float]:
    return tuple(float(x) / 1e3 for x in (*np.percentile(ns, [50, 99, 99.9]), ns.max()))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--cycles", type=int, default=int(os.environ.get("LISSOM_BENCH_CALLS", "20000")))
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    out = args.out or Path(__file__).parent / "runs" / f"{dt.date.today().isoformat()}-controller"
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    controller_times(500, rng)  # warm-up
    ruckig_times(500, rng)
    # Interleave the two in chunks so that load from other processes hits both alike.
    series: dict[str, list[np.ndarray]] = {}
    executing_share = []
    chunk = 2000
    for _ in range(max(1, args.cycles // chunk)):
        c, share = controller_times(chunk, rng)
        executing_share.append(share)
        for name, ns in {**c, **ruckig_times(chunk, rng)}.items():
            series.setdefault(name, []).append(ns)
    data = {k: np.concatenate(v) for k, v in series.items()}
    with open(out / "raw.csv", "w") as f:
        f.write("series,ns\n")
        for name, ns in data.items():
            f.writelines(f"{name},{int(v)}\n" for v in ns)
    q = {name: quantiles(ns) for name, ns in data.items()}
    ratio_calc = q["step"][1] / q["ruckig_calculate"][1]
    ratio_upd = q["step"][1] / q["ruckig_update"][1]
    lines = [
        "# Controller::step vs Ruckig 7-DoF calculate (same process)",
        "",
        f"{len(data['step'])} executing cycles of the busy scenario (share of cycles executing: "
        f"{np.mean(executing_share):.3f}); {len(data['ruckig_calculate'])} random 7-DoF Ruckig problems.",
        "",
        "| series | calls | p50 (us) | p99 (us) | p99.9 (us) | max (us) |",
        "|---|---|---|---|---|---|",
    ]
    for name in ["step", "step_py", "ruckig_calculate", "ruckig_update"]:
        p50, p99, p999, mx = q[name]
        lines.append(f"| {name} | {len(data[name])} | {p50:.2f} | {p99:.2f} | {p999:.2f} | {mx:.1f} |")
    lines += [
        "",
        f"step p99 / ruckig_calculate p99 = {ratio_calc:.2f} (requirement: <= 4)",
        f"step p99 / ruckig_update (C++-timed calculation) p99 = {ratio_upd:.2f}",
        "",
        "Max values are dominated by the shared 2-core machine (other engineers compiling).",
    ]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    rev = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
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
        f"- python {platform.python_version()}, numpy {np.__version__}, lissom {lissom.__version__}, "
        f"ruckig {getattr(ruckig, '__version__', '0.19.4')}",
        f"- git HEAD {rev or 'unknown'} plus the uncommitted working tree",
        "- build: `maturin develop --release` (lto thin, codegen-units 1)",
        f"- command: `.venv/bin/python bench/controller_bench.py --cycles {args.cycles}`",
    ]
    (out / "setup.md").write_text("\n".join(setup) + "\n")
    print((out / "summary.md").read_text())


if __name__ == "__main__":
    main()
