"""Position-limited planning time against Ruckig's plain (unconstrained) calculate.

Same process, same problems (``python/tests/otg_poslim_families.py``, 7 DoF, time
synchronization): ``otg.plan`` with position limits, ``otg.plan`` without them, and Ruckig's
``calculate`` without them (the open Ruckig has no position limits). Reports mean, median,
p99 and max per family, split by whether the limits were active, and writes raw.csv.

    .venv/bin/python bench/otg_position_limits_bench.py --n 2000 --out bench/runs/<date>-otg-position-limits
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "python", "tests"))
import lissom  # noqa: E402
import ruckig  # noqa: E402
from lissom import otg  # noqa: E402
from otg_poslim_families import KINDS, draw  # noqa: E402

FIELDS = (
    "current_position",
    "current_velocity",
    "current_acceleration",
    "target_position",
    "target_velocity",
    "target_acceleration",
    "max_velocity",
    "max_acceleration",
    "max_jerk",
)


def timed(f, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter_ns()
        f()
        best = min(best, (time.perf_counter_ns() - t0) / 1e3)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--dofs", type=int, default=7)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    rng = np.random.default_rng(7)
    rows = []
    for kind in KINDS:
        for _ in range(args.n):
            kw = draw(rng, kind, args.dofs)
            try:
                limited = otg.Problem(**kw)
            except lissom.InvalidInputError:
                continue
            free = otg.Problem(**{k: kw[k] for k in FIELDS})
            inp = ruckig.InputParameter(args.dofs)
            for name in FIELDS:
                setattr(inp, name, kw[name].tolist())
            solver = ruckig.Ruckig(args.dofs)
            rtraj = ruckig.Trajectory(args.dofs)

            def ours_limited(limited: otg.Problem = limited) -> None:
                try:
                    otg.plan(limited)
                except lissom.PlanningError:
                    pass

            status = "inactive"
            try:
                d_lim = otg.plan(limited).duration_s
            except lissom.PlanningError as e:
                status = {-102: "unavoidable", -112: "not_found"}.get(e.code, str(e.code))
                d_lim = float("nan")
            d_free = otg.plan(free).duration_s
            if status == "inactive" and d_lim != d_free:
                status = "active"
            t_lim = timed(ours_limited, args.repeats)
            t_free = timed(lambda free=free: otg.plan(free), args.repeats)
            t_ruckig = timed(lambda s=solver, i=inp, r=rtraj: s.calculate(i, r), args.repeats)
            rows.append((kind, status, t_lim, t_free, t_ruckig, d_lim, d_free))
    lines = [
        f"# OTG position limits vs Ruckig calculate ({args.dofs} DoF, n={args.n} per family, best of "
        f"{args.repeats} per problem, microseconds)",
        "",
        f"python {platform.python_version()}, ruckig {getattr(ruckig, '__version__', '?')}, "
        f"{platform.machine()}",
        "",
        "| family | limits | count | ours limited mean / p99 / max | ours unconstrained mean | "
        "Ruckig mean / p99 | limited / Ruckig (mean, p99) | duration / unconstrained (mean, max) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for kind in KINDS:
        for status in ("inactive", "active", "unavoidable", "not_found"):
            sel = [r for r in rows if r[0] == kind and r[1] == status]
            if not sel:
                continue
            a = np.array([r[2:5] for r in sel])
            ratio = np.array([r[5] / r[6] for r in sel if np.isfinite(r[5])] or [np.nan])
            lines.append(
                f"| {kind} | {status} | {len(sel)} | {a[:, 0].mean():.1f} / "
                f"{np.quantile(a[:, 0], 0.99):.1f} / "
                f"{a[:, 0].max():.1f} | {a[:, 1].mean():.1f} | {a[:, 2].mean():.1f} / "
                f"{np.quantile(a[:, 2], 0.99):.1f} | {a[:, 0].mean() / a[:, 2].mean():.2f}, "
                f"{np.quantile(a[:, 0], 0.99) / np.quantile(a[:, 2], 0.99):.2f} | "
                f"{np.nanmean(ratio):.4f}, {np.nanmax(ratio):.4f} |"
            )
    text = "\n".join(lines)
    print(text)
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "raw.csv"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(
                [
                    "family",
                    "limits",
                    "ours_limited_us",
                    "ours_free_us",
                    "ruckig_us",
                    "duration_limited_s",
                    "duration_free_s",
                ]
            )
            w.writerows(rows)
        with open(os.path.join(args.out, "table.md"), "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
