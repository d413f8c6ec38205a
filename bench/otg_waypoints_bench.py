"""Trajectories through intermediate waypoints: planning time against Ruckig, and durations.

On the same seeded problems (``python/tests/otg_waypoint_problems.py``), in one process:

* time ``lissom.otg.plan(Problem(..., waypoints=W))`` against Ruckig's plain
  ``calculate`` of the straight problem (no waypoints; the open Ruckig has none): the cost
  of the extra constraint. Ruckig is timed ``--repeat`` times per problem (first call and
  fastest); the waypoint plan, milliseconds long, once. Calls alternate problem by problem;
* durations: our trajectory through the waypoints over the one that rests at every waypoint
  (each segment planned by ``otg.plan``), and over Ruckig's straight trajectory (a lower
  bound: every trajectory through the waypoints is a candidate for the straight problem).

Writes ``bench/runs/<date>-<what>/{setup.md,raw.csv,summary.md}`` and prints the summary.

    .venv/bin/python bench/otg_waypoints_bench.py
    .venv/bin/python bench/otg_waypoints_bench.py --n 20 --what quick
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import os
import platform
import sys
import time
from pathlib import Path

import lissom
import numpy as np
import ruckig
from lissom import otg

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "python" / "tests"))
sys.path.insert(0, str(ROOT / "bench"))
from otg_bench import cpu_model, git, run_dir  # noqa: E402
from otg_waypoint_problems import draw, ruckig_input, stop_at_each_s  # noqa: E402

CASES = {
    # id: (description, dofs, waypoints, family, rest)
    "w7a3": ("7-DoF, 3 waypoints along the line, full states", 7, 3, "along", False),
    "w7a3r": ("7-DoF, 3 waypoints along the line, at rest", 7, 3, "along", True),
    "w7z3": ("7-DoF, 3 zigzag waypoints, full states", 7, 3, "zigzag", False),
    "w7a8r": ("7-DoF, 8 waypoints along the line, at rest", 7, 8, "along", True),
    "w3a3": ("3-DoF, 3 waypoints along the line, full states", 3, 3, "along", False),
}


def run_case(case: str, n: int, repeat: int, seed: int) -> list[dict[str, float]]:
    _, dofs, k, family, rest = CASES[case]
    rng = np.random.default_rng([seed, dofs, k, int(rest), len(family)])
    solver = ruckig.Ruckig(dofs)
    traj = ruckig.Trajectory(dofs)
    rows = []
    for i in range(n):
        kw, waypoints = draw(rng, dofs, k, family, rest)
        problem = otg.Problem(**kw, waypoints=waypoints)
        inp = ruckig_input(kw, ruckig)
        ruckig_ns = []
        if i % 2 == 0:
            t0 = time.perf_counter_ns()
            ours = otg.plan(problem)
            ours_ns = time.perf_counter_ns() - t0
        for _ in range(repeat):
            t0 = time.perf_counter_ns()
            solver.calculate(inp, traj)
            ruckig_ns.append(time.perf_counter_ns() - t0)
        if i % 2 == 1:
            t0 = time.perf_counter_ns()
            ours = otg.plan(problem)
            ours_ns = time.perf_counter_ns() - t0
        rows.append(
            {
                "ours_ns": ours_ns,
                "ruckig_first_ns": ruckig_ns[0],
                "ruckig_min_ns": min(ruckig_ns),
                "duration_s": ours.duration_s,
                "stop_at_each_s": stop_at_each_s(kw, waypoints),
                "straight_s": float(traj.duration),
                "stops": int(np.sum(np.all(ours.waypoint_velocities == 0.0, axis=1))),
            }
        )
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200, help="problems per case")
    ap.add_argument("--repeat", type=int, default=3, help="timed Ruckig calculates per problem")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--what", default="otg-waypoints", help="run name suffix")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "runs")
    args = ap.parse_args(argv)

    started = time.time()
    load_before = os.getloadavg()
    results = {}
    for case in CASES:
        results[case] = run_case(case, args.n, args.repeat, args.seed)
        print(f"{case}: done", file=sys.stderr)
    load_after = os.getloadavg()

    d = run_dir(args.out, args.what)
    fields = [
        "ours_ns",
        "ruckig_first_ns",
        "ruckig_min_ns",
        "duration_s",
        "stop_at_each_s",
        "straight_s",
        "stops",
    ]
    with (d / "raw.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "index", *fields])
        for case, rows in results.items():
            for i, r in enumerate(rows):
                w.writerow([case, i, *(repr(r[k]) for k in fields)])

    time_lines = [
        "| case | lissom through waypoints mean / median / p99 [ms] "
        "| ruckig straight (min) mean / median [µs] | ratio mean | ratio median |",
        "|---|---|---|---|---|",
    ]
    duration_lines = [
        "| case | / stop at each: mean | median | max | / straight (ruckig): mean | median | "
        "waypoints stopped at |",
        "|---|---|---|---|---|---|---|",
    ]
    for case, rows in results.items():
        o = np.array([r["ours_ns"] for r in rows]) / 1e6
        rk = np.array([r["ruckig_min_ns"] for r in rows]) / 1e3
        time_lines.append(
            f"| {case}: {CASES[case][0]} | {o.mean():.2f} / {np.median(o):.2f} / {np.percentile(o, 99):.2f} "
            f"| {rk.mean():.2f} / {np.median(rk):.2f} | **{o.mean() * 1e3 / rk.mean():.0f}** "
            f"| **{np.median(o) * 1e3 / np.median(rk):.0f}** |"
        )
        to_stop = np.array([r["duration_s"] / r["stop_at_each_s"] for r in rows])
        to_straight = np.array([r["duration_s"] / r["straight_s"] for r in rows])
        stops = sum(r["stops"] for r in rows)
        duration_lines.append(
            f"| {case} | **{to_stop.mean():.3f}** | {np.median(to_stop):.3f} | {to_stop.max():.3f} "
            f"| **{to_straight.mean():.3f}** | {np.median(to_straight):.3f} "
            f"| {stops} of {len(rows) * CASES[case][2]} |"
        )

    dirty = " (with uncommitted changes)" if git("status", "--porcelain", "--untracked-files=no") else ""
    setup = [
        f"# Setup of {d.name}",
        "",
        f"- date: {dt.datetime.now().isoformat(timespec='seconds')}, wall time {time.time() - started:.0f} s",
        f"- command: `{' '.join([Path(sys.executable).name, *sys.argv])}`",
        f"- lissom {lissom.__version__}, git {git('rev-parse', '--short', 'HEAD')}{dirty}",
        f"- ruckig {getattr(ruckig, '__version__', 'unknown (PyPI 0.19.4 pinned in constraints.txt)')}, "
        f"numpy {np.__version__}, Python {platform.python_version()}",
        f"- machine: {cpu_model()}, {os.cpu_count()} CPUs, {platform.platform()}",
        f"- load average before / after: {load_before[0]:.2f} / {load_after[0]:.2f}",
        "",
        "Problems (`python/tests/otg_waypoint_problems.py`, seeded): start and target from "
        "ruckig-notes section 5's uniform distribution (p ~ U[-5, 5]; vmax, amax, jmax ~ U[0.1, 10]; "
        "full states strictly valid, or at rest); waypoints `along` the straight line (evenly "
        "spaced, each coordinate moved by U[-0.5, 0.5]) or `zigzag` (U[-5, 5]). Time "
        "synchronization, continuous durations, default search settings "
        "(`WaypointSettings::default()`: 3 speed sweeps, 1 per-DoF sweep).",
        f"{args.n} problems per case. Ruckig's straight `calculate` timed {args.repeat} times per "
        "problem (the fastest is compared); our plan through the waypoints once (first call). "
        "Wall-clock per Python call (`time.perf_counter_ns`), binding overhead included.",
        "",
        "raw.csv: one row per problem: times in ns, durations in s, `stops` = waypoints passed at "
        "rest. Case ids: " + "; ".join(f"`{k}` = {v[0]}" for k, v in CASES.items()) + ".",
    ]
    (d / "setup.md").write_text("\n".join(setup) + "\n")
    summary = [
        f"# {d.name}: trajectories through waypoints",
        "",
        "## Planning time: lissom through the waypoints vs Ruckig's plain calculate "
        "(ratio = lissom / ruckig)",
        "",
        *time_lines,
        "",
        "## Durations: ours over resting at every waypoint, and over Ruckig's straight trajectory",
        "",
        *duration_lines,
        "",
        "The straight trajectory ignores the waypoints (a lower bound, not a reachable target). "
        "See setup.md.",
    ]
    (d / "summary.md").write_text("\n".join(summary) + "\n")
    print("\n".join(summary))
    print(f"\nwrote {d.relative_to(ROOT) if d.is_relative_to(ROOT) else d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
