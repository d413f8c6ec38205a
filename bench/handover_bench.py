# ruff: noqa: E501  (the Markdown templates read better unwrapped)
"""Benchmark of the simulated hand-over: real-time factor and controller step times.

Runs the shipped ``nominal`` scenario headless (no video, no baselines) ``--runs`` times with
the main driver (``--driver auto``: ``lissom.Controller`` when the build has a working one,
else the built-in stand-in), and records per run:

* the real-time factor: simulated seconds per wall second of :func:`lissom.sim.run.simulate`
  (the loop, physics, person, camera, driver and the per-cycle log, without video);
* the driver's step time per control cycle, wall clock (``time.perf_counter_ns``) and CPU time
  of the simulating thread (``time.thread_time_ns``): on a shared machine the wall clock's
  tail is the time the OS gave to other processes, the CPU time's tail is the step's own.

Writes ``bench/runs/<date>-handover/{setup.md,raw.csv,summary.md}`` and prints the summary,
with the wall and CPU seconds of every run and the machine's load average while it ran.

    MUJOCO_GL=egl .venv/bin/python bench/handover_bench.py
    MUJOCO_GL=egl .venv/bin/python bench/handover_bench.py --runs 3 --what quick
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import os
import platform
import subprocess
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import lissom
import mujoco
import numpy as np
from lissom.sim.handover import main_driver_name
from lissom.sim.metrics import metrics
from lissom.sim.run import simulate
from lissom.sim.scenario import shipped_scenario

ROOT = Path(__file__).resolve().parent.parent


def _git() -> str:
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
        # The run directory being written is not a change to the code measured.
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", ".", ":!bench/runs"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + (" (with uncommitted changes)" if dirty else "")


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _procs_running() -> int:
    """Runnable tasks on the machine right now (from /proc/stat; -1 when unknown): the
    competition for the 2 CPUs at that instant, which a 1-minute load average smooths away."""
    try:
        for line in Path("/proc/stat").read_text().splitlines():
            if line.startswith("procs_running"):
                return int(line.split()[1])
    except (OSError, ValueError):
        pass
    return -1


def _pct(x: np.ndarray) -> dict[str, float]:
    return {
        "p50": float(np.percentile(x, 50)),
        "p99": float(np.percentile(x, 99)),
        "p999": float(np.percentile(x, 99.9)),
        "max": float(x.max()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10, help="simulations of the scenario (default 10)")
    ap.add_argument("--scenario", default="nominal", help="shipped scenario name (default nominal)")
    ap.add_argument("--driver", default="auto", help="auto, reactive, lissom, raw_vision or servo")
    ap.add_argument("--what", default="handover", help="suffix of the run directory")
    ap.add_argument("--out", type=Path, default=None, help="run directory (default bench/runs/<date>-<what>)")
    args = ap.parse_args()

    scenario = shipped_scenario(args.scenario)
    driver = main_driver_name(args.driver)
    date = dt.date.today().isoformat()
    out = args.out or ROOT / "bench" / "runs" / f"{date}-{args.what}"
    out.mkdir(parents=True, exist_ok=True)
    load_before = os.getloadavg()[0]
    started = time.perf_counter()
    simulate(scenario, driver)  # warm-up: imports, first model compile, caches
    rows: list[tuple[int, int, float, float, float]] = []
    runs = []
    for i in range(args.runs):
        running = _procs_running()
        result = simulate(scenario, driver)
        m = metrics(result)
        runs.append(
            {
                "run": i,
                "realtime_factor": result.simulated_s / result.wall_s,
                "cpu_realtime_factor": result.simulated_s / result.cpu_s,
                "outcome": m["outcome"],
                "handover_time_s": m["handover_time_s"],
                "contacts": m["robot_human_contacts"],
                "simulated_s": result.simulated_s,
                "wall_s": result.wall_s,
                "cpu_s": result.cpu_s,
                "load_1min": os.getloadavg()[0],
                "procs_running": running,
            }
        )
        for k, (t, wall_ns, cpu_ns) in enumerate(
            zip(result.log["t_s"], result.cycle_ns, result.cycle_cpu_ns, strict=True)
        ):
            rows.append((i, k, float(t), float(wall_ns), float(cpu_ns)))
    elapsed_s = time.perf_counter() - started
    load_after = os.getloadavg()[0]

    with open(out / "raw.csv", "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["run", "cycle", "t_s", "step_wall_ns", "step_cpu_ns"])
        for r in rows:
            w.writerow([r[0], r[1], f"{r[2]:.3f}", int(r[3]), int(r[4])])
        w.writerow([])
        w.writerow(
            [
                "run",
                "realtime_factor",
                "cpu_realtime_factor",
                "simulated_s",
                "wall_s",
                "cpu_s",
                "load_1min",
                "procs_running",
                "outcome",
                "handover_time_s",
                "contacts",
            ]
        )
        for r in runs:
            w.writerow(
                [
                    r["run"],
                    f"{r['realtime_factor']:.3f}",
                    f"{r['cpu_realtime_factor']:.3f}",
                    f"{r['simulated_s']:.3f}",
                    f"{r['wall_s']:.4f}",
                    f"{r['cpu_s']:.4f}",
                    f"{r['load_1min']:.2f}",
                    r["procs_running"],
                    r["outcome"],
                    r["handover_time_s"],
                    r["contacts"],
                ]
            )

    rtf = np.array([r["realtime_factor"] for r in runs])
    cpu_rtf = np.array([r["cpu_realtime_factor"] for r in runs])
    wall_us = np.array([r[3] for r in rows]) / 1000.0
    cpu_us = np.array([r[4] for r in rows]) / 1000.0
    pw, pc = _pct(wall_us), _pct(cpu_us)
    wall_total = sum(r["wall_s"] for r in runs)
    cpu_total = sum(r["cpu_s"] for r in runs)
    sim_total = sum(r["simulated_s"] for r in runs)
    loads = np.array([r["load_1min"] for r in runs])
    running = np.array([r["procs_running"] for r in runs])
    outcomes = sorted({r["outcome"] for r in runs})
    contacts = sum(r["contacts"] for r in runs)
    (out / "setup.md").write_text(
        f"""# Setup of {out.name}

- date: {dt.datetime.now().isoformat(timespec="seconds")}, wall time {elapsed_s:.0f} s
- command: `MUJOCO_GL=egl .venv/bin/python bench/handover_bench.py --runs {args.runs} --scenario {args.scenario} --driver {args.driver}`
- scenario: shipped `{args.scenario}` (seed {scenario.run.seed}, control cycle {scenario.run.control_cycle_s * 1000:g} ms, physics step {scenario.run.physics_step_s * 1000:g} ms), no video, no baselines; driver `{driver}`
- lissom {getattr(lissom, "__version__", "?")} (built with `maturin develop --release`), git {_git()}
- mujoco {mujoco.__version__}, numpy {np.__version__}, Python {platform.python_version()}
- machine: {_cpu()}, {os.cpu_count()} CPUs, {platform.platform()}
- load average (1 min) before / after: {load_before:.2f} / {load_after:.2f} (the machine is shared with other builds)

One warm-up run, then {args.runs} timed runs. A run ends {0.5:g} s after the driver is done (back home with the object), so its simulated time is the hand-over plus the retreat.
The real-time factor is simulated time over the wall time of `simulate` (physics, person, camera, driver, per-cycle log), without video rendering; the CPU real-time factor divides by the thread's CPU time over the same span instead (what an unloaded core would give).
Step times are those of `driver.step(observation)` in every control cycle: wall clock and the thread's CPU time.
""",
        encoding="utf-8",
    )
    summary = f"""# {out.name}: simulated hand-over, scenario `{args.scenario}`, driver `{driver}`

{args.runs} runs, outcomes: {", ".join(outcomes)}; robot-human contacts: {contacts}.

| real-time factor (no video) | min | median | max |
|---|---|---|---|
| simulated s / wall s | {rtf.min():.1f} | {np.median(rtf):.1f} | {rtf.max():.1f} |
| simulated s / CPU s of the thread | {cpu_rtf.min():.1f} | {np.median(cpu_rtf):.1f} | {cpu_rtf.max():.1f} |

All {args.runs} runs: {sim_total:.2f} simulated s in {wall_total:.3f} wall s and {cpu_total:.3f} CPU s of the simulating thread; load average (1 min) during the runs {loads.min():.2f}-{loads.max():.2f}, runnable tasks at the start of a run {running.min()}-{running.max()} (median {np.median(running):g}, this process included), on {os.cpu_count()} CPUs (other engineers' builds share the machine: wall time is CPU time plus the time the OS gave to them).

| controller step [us] ({len(rows)} cycles) | p50 | p99 | p99.9 | max |
|---|---|---|---|---|
| wall clock | {pw["p50"]:.0f} | {pw["p99"]:.0f} | {pw["p999"]:.0f} | {pw["max"]:.0f} |
| CPU time of the thread | {pc["p50"]:.0f} | {pc["p99"]:.0f} | {pc["p999"]:.0f} | {pc["max"]:.0f} |

The wall-clock tail is preemption on the shared 2-core machine (load average {load_before:.1f}-{load_after:.1f}); the CPU-time column is the step's own cost.
"""
    (out / "summary.md").write_text(summary, encoding="utf-8")
    print(summary)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
