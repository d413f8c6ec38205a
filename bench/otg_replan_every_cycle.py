"""Replanning every cycle from the commanded state: lissom's OTG against Ruckig, same problems.

A controller tracking a target replans every cycle from the state it commanded in the last
one. With a fixed target, each replan should then give the rest of the first plan: the
remaining duration one cycle shorter each time, to the end. Round-off makes each replan start
a little off the old trajectory, and near the end of a time-synchronized plan into a moving
target every DoF sits on an extremal profile (its window of durations is a single point), so
a planner can lose the common duration and jump to a plan seconds longer.

For each problem (7 DoF, full states from the differential test's uniform distribution, time
synchronization, 10 ms cycle) both libraries run the loop: plan, step one cycle along the
plan, feed the state back, plan again. A problem "leaves its plan" at the first replan whose
duration differs from the first plan's remaining time by more than 1e-9 s (or that fails).

Writes ``bench/runs/<date>-<what>/{setup.md,raw.csv,summary.md}`` and prints the summary.
Not a timing: the counts do not depend on the machine.

    .venv/bin/python bench/otg_replan_every_cycle.py --n 100
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "python" / "tests"))
from otg_families import FIELDS, full_states  # noqa: E402
from otg_replan import CYCLE_S, DURATION_TOL_S, Loop, lissom_loop, ruckig_loop  # noqa: E402


def git(*args: str) -> str:
    try:
        done = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True)
        return done.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def describe(name: str, rows: list[Loop]) -> str:
    left = [(first, k, miss) for first, k, miss in rows if k is not None]
    jumped = sum(1 for _, _, miss in left if miss > CYCLE_S)
    before_end = [first - k * CYCLE_S for first, k, _ in left]
    if before_end:
        where = (
            f"{np.min(before_end):.2f} to {np.max(before_end):.2f} s before the end "
            f"(median {np.median(before_end):.2f} s)"
        )
    else:
        where = "-"
    return f"| {name} | {len(rows)} | {len(rows) - len(left)} | {len(left)} | {jumped} | {where} |"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100, help="problems per seed")
    parser.add_argument("--seeds", type=int, nargs="+", default=[7, 8])
    parser.add_argument("--what", default="otg-replan-every-cycle")
    parser.add_argument("--out", type=Path, default=ROOT / "bench" / "runs")
    args = parser.parse_args(argv)

    rows: list[dict[str, object]] = []
    ours: list[Loop] = []
    theirs: list[Loop] = []
    total = args.n * len(args.seeds)
    for seed in args.seeds:
        arrays = full_states(np.random.default_rng(seed), args.n, 7)
        for i in range(args.n):
            kw = {n: np.asarray(arrays[n][i], dtype=float).tolist() for n in FIELDS if n in arrays}
            mine = lissom_loop(kw)
            other = ruckig_loop(kw)
            ours.append(mine)
            theirs.append(other)
            rows.append(
                {
                    "seed": seed,
                    "problem": i,
                    "lissom_first_s": mine[0],
                    "lissom_left_at_cycle": "" if mine[1] is None else mine[1],
                    "lissom_worst_miss_s": mine[2],
                    "ruckig_first_s": other[0],
                    "ruckig_left_at_cycle": "" if other[1] is None else other[1],
                    "ruckig_worst_miss_s": other[2],
                }
            )
            done = len(rows)
            bar = "#" * (30 * done // total)
            print(f"\r[{bar:<30}] {done}/{total}", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)

    out = args.out / f"{dt.date.today().isoformat()}-{args.what}"
    out.mkdir(parents=True, exist_ok=True)
    with (out / "raw.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (out / "setup.md").write_text(
        f"# Setup\n\n- commit: {git('rev-parse', '--short', 'HEAD')} "
        f"({'dirty' if git('status', '--porcelain') else 'clean'})\n"
        f"- command: `.venv/bin/python bench/otg_replan_every_cycle.py --n {args.n} "
        f"--seeds {' '.join(map(str, args.seeds))}`\n"
        f"- ruckig {metadata.version('ruckig')}, numpy {np.__version__}\n"
        f"- 7 DoF, full states (`otg_families.full_states`), synchronization time, cycle {CYCLE_S} s, "
        "a replan leaves the plan when its duration differs from the remaining time by "
        f"> {DURATION_TOL_S} s\n"
    )
    summary = [
        "# Replanning every cycle from the commanded state",
        "",
        "| planner | problems | followed the first plan to its end "
        "| left it (replan off by > 1e-9 s or failed) "
        "| of which by more than a cycle | where they left |",
        "|---|---|---|---|---|---|",
        describe("lissom", ours),
        describe("Ruckig", theirs),
        "",
    ]
    (out / "summary.md").write_text("\n".join(summary))
    print("\n".join(summary))
    left_ours = sum(1 for r in ours if r[1] is not None)
    left_theirs = sum(1 for r in theirs if r[1] is not None)
    print(
        f"replan every cycle: lissom left its plan in {left_ours} of {total}, "
        f"Ruckig in {left_theirs}; wrote {out}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
