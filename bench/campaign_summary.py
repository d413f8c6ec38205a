# ruff: noqa: E501  (the Markdown templates read better unwrapped)
"""The summary of a campaign for ``bench/runs``: classes with the success rate and its interval,
the tail (hand-over time percentiles, closest approach, limit ratios), outcome by hand motion,
speed, intrusion and dropout, and the reproducers of the failing runs.

    .venv/bin/lissom campaign --n 1000 --seed 7 --out out/campaign
    .venv/bin/python bench/campaign_summary.py out/campaign --to bench/runs/<date>-<what> \\
        --command "lissom campaign --n 1000 --seed 7 --out out/campaign"

Writes ``summary.md`` and ``setup.md`` and copies ``--keep`` reproducers per failing class and
the page's plots into ``--to``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
from pathlib import Path

import numpy as np
from lissom.sim.outcome import CLASSES, FAILURE_CLASSES, wilson_interval

ROOT = Path(__file__).resolve().parent.parent


def _rate(runs: list[dict]) -> str:
    n = len(runs)
    if n == 0:
        return "–"
    ok = sum(r["class"] == "handed_over" for r in runs)
    lo, hi = wilson_interval(ok, n)
    return f"{ok}/{n} ({100 * ok / n:.0f} %, {100 * lo:.0f}-{100 * hi:.0f})"


def _breakdown(title: str, groups: list[tuple[str, list[dict]]]) -> list[str]:
    lines = [
        f"| {title} | runs | handed over (95 % CI) | "
        + " | ".join(c for c in CLASSES if c != "handed_over")
        + " |"
    ]
    lines.append("|---" * (3 + len(CLASSES) - 1) + "|")
    for label, runs in groups:
        counts = [str(sum(r["class"] == c for r in runs)) for c in CLASSES if c != "handed_over"]
        lines.append(f"| {label} | {len(runs)} | {_rate(runs)} | " + " | ".join(counts) + " |")
    return lines


def _percentiles(values: list[float]) -> str:
    if not values:
        return "–"
    v = np.asarray(values)
    return " / ".join(f"{np.percentile(v, p):.2f}" for p in (50, 90, 99)) + f" / {v.max():.2f}"


def _reachable(runs: list[dict]) -> list[str]:
    """The success rate over the runs whose object was within reach (every class but
    ``aborted_unreachable``), the issue's measure."""
    reachable = [r for r in runs if r["class"] != "aborted_unreachable"]
    return ["", "## Runs with the object within reach", "", f"Handed over: {_rate(reachable)}."]


def _median(values: list[float]) -> str:
    return f"{np.median(values):.2f}" if values else "–"


def _against_baselines(runs: list[dict]) -> list[str]:
    """lissom and each baseline on the same draws: classes, and medians over the runs where
    every driver handed over (paired) and over each driver's own hand-overs."""
    drivers = ["lissom"] + sorted(runs[0].get("baselines", {}))

    def record(r: dict, d: str) -> dict:
        if d == "lissom":
            return {"class": r["class"], **r.get("metrics", {})}
        return r.get("baselines", {}).get(d, {"class": "crash"})

    classes = ["handed_over", "contact_moving", "contact_still", "limit_breach", "fault", "crash", "timeout"]
    lines = [
        "",
        "## Against the baselines, on the same draws",
        "",
        "| driver | "
        + " | ".join(classes)
        + " | hand-over time p50 [s] (own / all handed over) | joint jerk RMS p50 [rad/s³] | tool tracking error p50 [m] |",
        "|---" * (len(classes) + 4) + "|",
    ]
    both = [r for r in runs if all(record(r, d)["class"] == "handed_over" for d in drivers)]
    for d in drivers:
        recs = [record(r, d) for r in runs]
        counts = [str(sum(x["class"] == c for x in recs)) for c in classes]
        own = [x["handover_time_s"] for x in recs if x["class"] == "handed_over"]
        paired = [record(r, d)["handover_time_s"] for r in both]
        jerk = [x["joint_jerk_rms_rad_s3"] for x in recs if x["class"] == "handed_over"]
        tool = [
            x["tool_tracking_error_m"]["rms"]
            for x in recs
            if x["class"] == "handed_over" and x.get("tool_tracking_error_m", {}).get("rms") is not None
        ]
        lines.append(
            f"| {d} | "
            + " | ".join(counts)
            + f" | {_median(own)} / {_median(paired)} | {_median(jerk)} | "
            + (f"{np.median(tool):.4f}" if tool else "–")
            + " |"
        )
    lines += ["", f"{len(both)} runs handed over with every driver (the paired medians)."]
    return lines


def summarize(campaign: dict, timing: dict) -> str:
    runs = campaign["runs"]
    n = len(runs)
    counts = campaign["classes"]
    lo, hi = campaign["success_rate"]["ci95"]
    lines = [
        f"# Campaign: {n} runs of `{campaign['distribution']['name']}`, seed {campaign['seed']}",
        "",
        f"Handed over **{counts['handed_over']} of {n}** ({100 * campaign['success_rate']['value']:.1f} %, 95 % Wilson interval {100 * lo:.1f} to {100 * hi:.1f} %). "
        f"Executor {timing['executor']}, {timing['wall_s']:.0f} s ({timing['runs_per_s']:.2f} runs/s).",
        "",
        "| class | runs | share |",
        "|---|---|---|",
    ]
    lines += [f"| {c} | {counts[c]} | {100 * counts[c] / n:.1f} % |" for c in CLASSES]
    handed = [r for r in runs if r["class"] == "handed_over"]
    times = [r["metrics"]["handover_time_s"] for r in handed]
    dist = [
        r["metrics"]["min_human_distance_m"]
        for r in runs
        if r.get("metrics") and r["metrics"]["min_human_distance_m"] is not None
    ]
    ratios = {
        k: max(r["evidence"]["limit_ratio"][k] for r in runs if "evidence" in r)
        for k in ("position", "velocity", "acceleration", "jerk")
    }
    slowest = max(handed, key=lambda r: r["metrics"]["handover_time_s"]) if handed else None
    lines += [
        "",
        "## The tail",
        "",
        f"- hand-over time [s], p50 / p90 / p99 / max: {_percentiles(times)}"
        + (f" (slowest: run {slowest['index']})" if slowest else ""),
        "- closest approach of the arm to the body (offering hand and forearm excluded) [m], min / p1 / p50: "
        + (
            f"{min(dist):.3f} / {np.percentile(dist, 1):.3f} / {np.percentile(dist, 50):.3f}" if dist else "–"
        ),
        "- largest commanded / limit over all runs: " + ", ".join(f"{k} {v:.12f}" for k, v in ratios.items()),
        "",
        "## By hand motion",
        "",
    ]
    motions = sorted({r["scenario"]["human"]["hand_motion"] for r in runs})
    lines += _breakdown(
        "motion", [(m, [r for r in runs if r["scenario"]["human"]["hand_motion"] == m]) for m in motions]
    )
    bins = [(0.0, 0.1), (0.1, 0.2), (0.2, 0.3), (0.3, 0.4), (0.4, 10.0)]
    lines += ["", "## By hand speed [m/s]", ""]
    lines += _breakdown(
        "speed",
        [
            (
                f"{a:g}-{b:g}" if b < 10 else f">= {a:g}",
                [r for r in runs if a <= r["scenario"]["human"]["hand_speed_m_s"] < b],
            )
            for a, b in bins
        ],
    )

    def intrusion_s(r: dict) -> float:
        return sum(e - s for s, e in r["scenario"]["human"]["intrusions"])

    def dropout_s(r: dict) -> float:
        return sum(e - s for s, e in r["scenario"]["vision"]["dropouts"])

    lines += ["", "## By intrusion and dropout", ""]
    lines += _breakdown(
        "condition",
        [
            ("no intrusion", [r for r in runs if intrusion_s(r) == 0]),
            ("intrusion < 2.5 s", [r for r in runs if 0 < intrusion_s(r) < 2.5]),
            ("intrusion >= 2.5 s", [r for r in runs if intrusion_s(r) >= 2.5]),
            ("dropouts < 0.5 s in all", [r for r in runs if dropout_s(r) < 0.5]),
            ("dropouts >= 1 s in all", [r for r in runs if dropout_s(r) >= 1.0]),
        ],
    )
    lines += _reachable(runs)
    if campaign.get("baselines"):
        lines += _against_baselines(runs)
    failing = [r for r in runs if r["class"] in FAILURE_CLASSES]
    lines += [
        "",
        f"## Failing runs ({len(failing)})",
        "",
        "Each reproduces alone: `lissom handover --scenario failures/<file>`.",
        "",
    ]
    for c in FAILURE_CLASSES:
        of_class = [r for r in failing if r["class"] == c]
        if of_class:
            names = ", ".join(f"`{r['index']:05d}-{c}.toml`" for r in of_class[:12])
            more = f" and {len(of_class) - 12} more" if len(of_class) > 12 else ""
            lines.append(f"- {c} ({len(of_class)}): {names}{more}")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign_dir", type=Path)
    ap.add_argument("--to", type=Path, required=True)
    ap.add_argument("--command", required=True, help="the command that made the campaign (for setup.md)")
    ap.add_argument("--keep", type=int, default=10, help="reproducers kept per failing class")
    args = ap.parse_args()
    campaign = json.loads((args.campaign_dir / "campaign.json").read_text())
    timing = json.loads((args.campaign_dir / "timing.json").read_text())
    args.to.mkdir(parents=True, exist_ok=True)
    (args.to / "summary.md").write_text(summarize(campaign, timing), encoding="utf-8")
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    (args.to / "setup.md").write_text(
        f"# Setup\n\n- command: `{args.command}`\n- summary: `.venv/bin/python bench/campaign_summary.py {args.campaign_dir} --to {args.to} --command ...`\n"
        f"- commit: {commit}, lissom {campaign['lissom_version']}\n- machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}\n"
        f"- `campaign.json` ({(args.campaign_dir / 'campaign.json').stat().st_size // 1024} KB) is not committed: the command regenerates it exactly.\n\n"
        f"## Distribution\n\n```toml\n{campaign['distribution']['source']}```\n",
        encoding="utf-8",
    )
    # A few reproducers per class (the command regenerates them all).
    failures = args.to / "failures"
    if failures.exists():
        shutil.rmtree(failures)
    failures.mkdir()
    for c in FAILURE_CLASSES:
        for f in sorted((args.campaign_dir / "failures").glob(f"*-{c}.toml"))[: args.keep]:
            shutil.copy(f, failures / f.name)
    for png in args.campaign_dir.glob("campaign_*.png"):
        shutil.copy(png, args.to / png.name)
    print((args.to / "summary.md").read_text())


if __name__ == "__main__":
    main()
