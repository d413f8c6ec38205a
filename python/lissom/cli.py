"""The ``lissom`` command.

    lissom handover [--scenario FILE] [--out DIR] [--seed N] [--no-video] [--no-baselines]
                    [--driver {auto,reactive,lissom,controller}] [--duration S] [--quiet]

    lissom campaign [--distribution FILE] [--n N] [--seed S] [--workers K | --ray ADDRESS]
                    [--out DIR] [--baselines] [--quiet]

``handover`` runs a simulated human-to-robot hand-over (the built-in default scenario unless
``--scenario`` names a TOML file or a shipped scenario such as ``nominal``), writes the report
into ``DIR`` and ends with a one-line summary. Exit status: 0 when the run ended (any
outcome), 2 for a bad scenario or arguments.

``campaign`` runs ``N`` scenarios drawn from a distribution (``docs/campaign.md``) and writes
``campaign.json``, ``campaign.html`` and a reproducer per failing run into ``DIR``. Exit
status: 0, or 1 when a run touched the person while moving, breached a limit or crashed, 2 for
a bad distribution or arguments.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

__all__ = ["main"]


def _handover(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("MPLBACKEND", "Agg")
    from lissom.sim.handover import run_handover, summary_line
    from lissom.sim.scenario import (
        Scenario,
        ScenarioError,
        load_scenario,
        shipped_scenario,
        shipped_scenarios,
    )

    try:
        if args.scenario is None:
            scenario = Scenario()
        elif Path(args.scenario).exists() or args.scenario.endswith(".toml"):
            scenario = load_scenario(args.scenario)
        elif args.scenario in shipped_scenarios():
            scenario = shipped_scenario(args.scenario)
        else:
            raise ScenarioError(
                "", f"no scenario file {args.scenario!r} (shipped: {', '.join(shipped_scenarios())})"
            )
        scenario = scenario.with_overrides(seed=args.seed, duration_s=args.duration)
    except ScenarioError as e:
        print(f"lissom handover: bad scenario: {e}", file=sys.stderr)
        return 2
    m = run_handover(
        scenario,
        args.out,
        video=not args.no_video,
        baselines=False if args.no_baselines else None,
        driver=args.driver,
        progress=not args.quiet and sys.stderr.isatty() or args.progress,
    )
    print(f"wrote {Path(args.out) / 'report.html'}")
    print(summary_line(m))
    return 0


def _campaign(args: argparse.Namespace) -> int:
    os.environ.setdefault("MPLBACKEND", "Agg")
    from lissom.report.progress import ProgressBar
    from lissom.sim.campaign import run_campaign, summary_line
    from lissom.sim.distribution import DistributionError, load_distribution, shipped_distribution

    try:
        if args.distribution is None:
            distribution = shipped_distribution("default")
        elif Path(args.distribution).exists() or args.distribution.endswith(".toml"):
            distribution = load_distribution(args.distribution)
        else:
            distribution = shipped_distribution(args.distribution)
    except DistributionError as e:
        print(f"lissom campaign: bad distribution: {e}", file=sys.stderr)
        return 2
    if args.n < 1 or (args.workers is not None and args.workers < 1):
        print("lissom campaign: --n and --workers must be at least 1", file=sys.stderr)
        return 2
    summary = run_campaign(
        distribution,
        n=args.n,
        seed=args.seed,
        out_dir=args.out,
        workers=args.workers,
        ray_address=args.ray,
        baselines=args.baselines,
        progress=ProgressBar("campaign", enabled=not args.quiet and sys.stderr.isatty() or args.progress),
    )
    print(summary_line(summary))
    return 0 if summary.safe else 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="lissom", description="lissom: reactive jerk-limited control.")
    sub = parser.add_subparsers(dest="command", required=True)
    h = sub.add_parser("handover", help="simulate a human-to-robot hand-over and write a report")
    h.add_argument("--scenario", help="scenario TOML file, or the name of a shipped one (default: built-in)")
    h.add_argument("--out", default="out/handover", help="output directory (default: out/handover)")
    h.add_argument("--seed", type=int, help="override run.seed")
    h.add_argument("--duration", type=float, help="override run.duration_s")
    h.add_argument("--no-video", action="store_true", help="do not render the MP4")
    h.add_argument("--no-baselines", action="store_true", help="do not run the baselines")
    h.add_argument(
        "--driver",
        default="auto",
        choices=["auto", "reactive", "lissom", "controller"],
        help="what drives the arm (auto: lissom.Controller if available, else reactive)",
    )
    h.add_argument("--quiet", action="store_true", help="no progress bar")
    h.add_argument("--progress", action="store_true", help="show the progress bar even when not a terminal")
    c = sub.add_parser("campaign", help="run many scenarios drawn from a distribution and report")
    c.add_argument(
        "--distribution", help="distribution TOML file, or a shipped one's name (default: default)"
    )
    c.add_argument("--n", type=int, default=100, help="number of scenarios (default: 100)")
    c.add_argument("--seed", type=int, default=0, help="campaign seed: scenario i depends on (seed, i) alone")
    where = c.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    where.add_argument("--ray", metavar="ADDRESS", help="run on a Ray cluster ('auto': a local one)")
    c.add_argument("--out", default="out/campaign", help="output directory (default: out/campaign)")
    c.add_argument("--baselines", action="store_true", help="also run the baselines on every draw")
    c.add_argument("--quiet", action="store_true", help="no progress bar")
    c.add_argument("--progress", action="store_true", help="show the progress bar even when not a terminal")
    args = parser.parse_args(argv)
    if args.command == "handover":
        return _handover(args)
    if args.command == "campaign":
        return _campaign(args)
    parser.error(f"unknown command {args.command}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
