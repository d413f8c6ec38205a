"""Side-by-side benchmark: lissom's OTG against Ruckig, in one process, on the same problems.

Times, per call and from Python (both libraries pay their own binding overhead):

* ``lissom.otg.plan(problem)`` against ``ruckig.Ruckig(dofs).calculate(input, trajectory)``
  for 7 DoF (full states and rest-to-rest) and 1, 3 and 6 DoF (full states);
* ``Generator.update(problem)`` against ``Ruckig.update(input, output)``, 7 DoF: steady state
  (input unchanged, sampling only) and replanning every cycle (the target moves by 1e-4 each
  cycle, outside the timed call).

Calls of the two libraries alternate problem by problem, so that machine noise hits both.
Each plan is timed ``--repeat`` times; "first" is the first call on a problem, "min" the
fastest of the repeats (the algorithm without cache and scheduler noise).

Writes ``bench/runs/<date>-<what>/{setup.md,raw.csv,summary.md}`` and prints the summary.

    .venv/bin/python bench/otg_bench.py                 # or: make bench
    .venv/bin/python bench/otg_bench.py --n 500 --what quick
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import lissom
import numpy as np
import ruckig
from lissom import otg

ROOT = Path(__file__).resolve().parent.parent

# ---------------------------------------------------------------------------------------------
# Problems: the uniform distribution of ruckig-notes section 5 (strictly valid full states),
# drawn by the same generator the differential tests use.

sys.path.insert(0, str(ROOT / "python" / "tests"))
from otg_families import full_states  # noqa: E402


def problems(rng: np.random.Generator, n: int, dofs: int, rest: bool) -> list[dict[str, np.ndarray]]:
    arrays = full_states(rng, n, dofs)
    if rest:
        for name in ("current_velocity", "current_acceleration", "target_velocity", "target_acceleration"):
            del arrays[name]
    return [{k: v[i] for k, v in arrays.items()} for i in range(n)]


def ruckig_input(kw: dict[str, np.ndarray]) -> ruckig.InputParameter:
    inp = ruckig.InputParameter(len(kw["current_position"]))
    for name, value in kw.items():
        setattr(inp, name, value.tolist())
    return inp


# ---------------------------------------------------------------------------------------------
# Timing


@dataclass
class Series:
    """Per-call times [ns] of one library in one case."""

    case: str
    impl: str
    first_ns: list[int] = field(default_factory=list)
    min_ns: list[int] = field(default_factory=list)


def timed(f: Callable[[], object]) -> int:
    t0 = time.perf_counter_ns()
    f()
    return time.perf_counter_ns() - t0


def stats_us(ns: list[int]) -> dict[str, float]:
    x = np.asarray(ns, dtype=float) / 1e3
    return {
        "mean": float(x.mean()),
        "median": float(np.median(x)),
        "p99": float(np.percentile(x, 99)),
        "p99.9": float(np.percentile(x, 99.9)),
        "max": float(x.max()),
    }


def bench_plan(
    case: str, dofs: int, rest: bool, n: int, repeat: int, seed: int
) -> tuple[Series, Series, int]:
    rng = np.random.default_rng([seed, dofs, int(rest)])
    kws = problems(rng, n, dofs, rest)
    ours_p = [otg.Problem(**kw) for kw in kws]
    theirs_p = [ruckig_input(kw) for kw in kws]
    solver = ruckig.Ruckig(dofs)
    traj = ruckig.Trajectory(dofs)
    ours, theirs = Series(case, "lissom"), Series(case, "ruckig")
    mismatches = 0
    plan = otg.plan
    for i in range(n):
        p, inp = ours_p[i], theirs_p[i]
        times_o, times_r = [], []
        for r in range(repeat):
            # Alternate which library goes first.
            if (i + r) % 2 == 0:
                times_o.append(timed(lambda p=p: plan(p)))
                times_r.append(timed(lambda inp=inp: solver.calculate(inp, traj)))
            else:
                times_r.append(timed(lambda inp=inp: solver.calculate(inp, traj)))
                times_o.append(timed(lambda p=p: plan(p)))
        ours.first_ns.append(times_o[0])
        ours.min_ns.append(min(times_o))
        theirs.first_ns.append(times_r[0])
        theirs.min_ns.append(min(times_r))
        if abs(plan(p).duration_s - traj.duration) > 1e-9 * max(1.0, traj.duration):
            mismatches += 1
    return ours, theirs, mismatches


def bench_update(case: str, replan: bool, problems_n: int, cycles: int, seed: int) -> tuple[Series, Series]:
    dofs, cycle_s = 7, 0.001
    rng = np.random.default_rng([seed, 99, int(replan)])
    kws = problems(rng, problems_n, dofs, rest=False)
    ours, theirs = Series(case, "lissom"), Series(case, "ruckig")
    for kw in kws:
        problem = otg.Problem(**kw)
        generator = otg.Generator(dofs=dofs, cycle_s=cycle_s)
        inp = ruckig_input(kw)
        solver = ruckig.Ruckig(dofs, cycle_s)
        out = ruckig.OutputParameter(dofs)
        generator.update(problem)
        solver.update(inp, out)
        generator.pass_to_input(problem)
        out.pass_to_input(inp)
        target = kw["target_position"].copy()
        for k in range(cycles):
            if replan:
                target[0] += 1e-4
                problem.target_position = target
                inp.target_position = target.tolist()

            def call_ours(g: otg.Generator = generator, p: otg.Problem = problem) -> object:
                return g.update(p)

            def call_ruckig(
                r: ruckig.Ruckig = solver, i: ruckig.InputParameter = inp, o: ruckig.OutputParameter = out
            ) -> object:
                return r.update(i, o)

            if k % 2 == 0:
                t_o, t_r = timed(call_ours), timed(call_ruckig)
            else:
                t_r, t_o = timed(call_ruckig), timed(call_ours)
            # The loop idiom of both libraries: feed the output back as the current state (not
            # timed). Each keeps its stored input advanced, so steady cycles only sample.
            out.pass_to_input(inp)
            generator.pass_to_input(problem)
            ours.first_ns.append(t_o)
            theirs.first_ns.append(t_r)
    ours.min_ns = ours.first_ns
    theirs.min_ns = theirs.first_ns
    return ours, theirs


# ---------------------------------------------------------------------------------------------
# Output

PLAN_CASES = {
    "plan 7-DoF full state": (7, False),
    "plan 7-DoF rest-to-rest": (7, True),
    "plan 6-DoF full state": (6, False),
    "plan 3-DoF full state": (3, False),
    "plan 1-DoF full state": (1, False),
}
UPDATE_CASES = {"update 7-DoF steady": False, "update 7-DoF replan every cycle": True}
CASE_IDS = dict(
    zip(
        [*PLAN_CASES, *UPDATE_CASES],
        ["plan7", "plan7rest", "plan6", "plan3", "plan1", "steady7", "replan7"],
        strict=True,
    )
)
"""Short case names for raw.csv (listed in setup.md)."""


def git(*args: str) -> str:
    try:
        return subprocess.run(
            ["git", *args], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def run_dir(out: Path, what: str) -> Path:
    base = out / f"{dt.date.today().isoformat()}-{what}"
    d, k = base, 2
    while d.exists():
        d, k = Path(f"{base}-{k}"), k + 1
    d.mkdir(parents=True)
    return d


def table(rows: list[tuple[str, str, Series, Series]]) -> list[str]:
    lines = [
        "| case | timing | lib | mean | median | p99 | p99.9 | max | ratio mean | ratio median | ratio p99 |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for case, timing, ours, theirs in rows:
        get = (lambda s: s.first_ns) if timing == "first" else (lambda s: s.min_ns)
        so, sr = stats_us(get(ours)), stats_us(get(theirs))
        ratio = {k: so[k] / sr[k] for k in ("mean", "median", "p99")}
        for lib, s in (("lissom", so), ("ruckig", sr)):
            cells = " | ".join(f"{s[k]:.2f}" for k in ("mean", "median", "p99", "p99.9", "max"))
            rat = (
                " | ".join(f"**{ratio[k]:.2f}**" for k in ("mean", "median", "p99"))
                if lib == "lissom"
                else "| |"
            )
            lines.append(f"| {case} | {timing} | {lib} | {cells} | {rat} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=5000, help="problems per plan case")
    ap.add_argument("--repeat", type=int, default=3, help="timed plans per problem")
    ap.add_argument("--update-problems", type=int, default=100)
    ap.add_argument("--cycles", type=int, default=50, help="timed update cycles per problem")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--what", default="otg-vs-ruckig", help="run name suffix")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "runs")
    args = ap.parse_args(argv)

    started = time.time()
    load_before = os.getloadavg()
    plan_cases = [(name, PLAN_CASES[name][0], PLAN_CASES[name][1]) for name in PLAN_CASES]
    rows: list[tuple[str, str, Series, Series]] = []
    all_series: list[Series] = []
    mismatch_notes = []
    for case, dofs, rest in plan_cases:
        ours, theirs, mismatches = bench_plan(case, dofs, rest, args.n, args.repeat, args.seed)
        rows += [(case, "first", ours, theirs), (case, "min", ours, theirs)]
        all_series += [ours, theirs]
        mismatch_notes.append(
            f"{case}: {mismatches} of {args.n} durations differ from Ruckig's by > 1e-9 rel"
        )
        print(f"{case}: done", file=sys.stderr)
    for case, replan in UPDATE_CASES.items():
        ours, theirs = bench_update(case, replan, args.update_problems, args.cycles, args.seed)
        rows.append((case, "per call", ours, theirs))
        all_series += [ours, theirs]
        print(f"{case}: done", file=sys.stderr)
    load_after = os.getloadavg()

    d = run_dir(args.out, args.what)
    with (d / "raw.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "impl", "index", "first_ns", "min_ns"])
        for s in all_series:
            for i, (a, b) in enumerate(zip(s.first_ns, s.min_ns, strict=True)):
                w.writerow([CASE_IDS[s.case], s.impl, i, a, b])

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
        "Problems: ruckig-notes section 5's uniform distribution (seeded): p0, pf ~ U[-5, 5]; "
        "vmax, amax, jmax ~ U[0.1, 10]; v0, vf ~ U[-0.9, 0.9] vmax; a0, af of random sign and "
        "magnitude U[0, 0.95] min(amax, sqrt(2 jmax headroom)). Rest-to-rest: v = a = 0.",
        f"Plan: {args.n} problems per case, each timed {args.repeat} times per library, the libraries "
        "alternating. Update: 7 DoF, cycle 1 ms, "
        f"{args.update_problems} problems x {args.cycles} timed cycles; replanning moves "
        "target_position[0] by 1e-4 before every cycle (not timed). Both loops feed the output "
        "back with `pass_to_input` after every cycle (not timed), the idiom under which both "
        "libraries only sample when nothing else changed.",
        "Times are wall-clock per Python call (`time.perf_counter_ns`), so they include each "
        "binding's call overhead. The max column is dominated by preemption on a shared machine.",
        "",
        *[f"- {m}" for m in mismatch_notes],
        "",
        "raw.csv: one row per timed call (update) or per problem (plan: first and fastest of the "
        "repeats), times in ns. Case ids: " + ", ".join(f"`{v}` = {k}" for k, v in CASE_IDS.items()) + ".",
    ]
    (d / "setup.md").write_text("\n".join(setup) + "\n")
    summary = [
        f"# {d.name}: lissom OTG vs Ruckig (µs per call; ratio = lissom / ruckig)",
        "",
        *table(rows),
        "",
        "first: first call on a problem; min: fastest of the repeats. See setup.md.",
    ]
    (d / "summary.md").write_text("\n".join(summary) + "\n")
    print("\n".join(summary))
    print(f"\nwrote {d.relative_to(ROOT) if d.is_relative_to(ROOT) else d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
