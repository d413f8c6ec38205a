# ruff: noqa: E501  (the Markdown templates read better unwrapped)
"""How a campaign's throughput grows with workers: the same draws (``--n`` scenarios of the
default distribution, ``--seed``) run inline (1 worker), on 2 local worker processes, and on a
local Ray cluster (``--ray auto``), in one process one after the other. Each executor's
``campaign.json`` must be identical (the draws and results do not depend on the executor).

Writes ``bench/runs/<date>-<what>/{setup.md,summary.md}`` and prints the summary.

    .venv/bin/python bench/campaign_throughput.py --n 40
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import subprocess
import tempfile
import time
from pathlib import Path

import lissom
from lissom.sim.campaign import run_campaign
from lissom.sim.distribution import shipped_distribution

ROOT = Path(__file__).resolve().parent.parent


def _git() -> str:
    try:
        return subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--seed", type=int, default=31)
    ap.add_argument("--what", default="campaign-throughput")
    args = ap.parse_args()
    d = shipped_distribution()
    rows = []
    texts = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, kwargs in (
            ("1 worker (inline)", {"workers": 1}),
            ("2 local workers", {"workers": 2}),
            ("Ray, local cluster", {"ray_address": "auto"}),
        ):
            out = Path(tmp) / label.split()[0]
            start = time.perf_counter()
            summary = run_campaign(d, n=args.n, seed=args.seed, out_dir=out, **kwargs)
            wall = time.perf_counter() - start
            timing = json.loads((out / "timing.json").read_text())
            texts[label] = (out / "campaign.json").read_text()
            rows.append((label, wall, timing["wall_s"], args.n / wall, summary.counts["handed_over"]))
            print(f"{label}: {wall:.1f} s, {args.n / wall:.2f} runs/s")
    same = len(set(texts.values())) == 1
    base = rows[0][3]
    lines = [
        f"# Campaign throughput by executor ({dt.date.today()})",
        "",
        f"{args.n} scenarios of the default distribution, seed {args.seed}, lissom driver, no baselines. Wall time from the call to `run_campaign` to its return (drawing, runs, report); the runs' own part in parentheses.",
        "",
        "| executor | wall [s] | runs only [s] | runs/s | speed-up |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {label} | {wall:.1f} | {runs:.1f} | {rate:.2f} | {rate / base:.2f} |"
        for label, wall, runs, rate, _ in rows
    ]
    lines += ["", f"`campaign.json` identical across the three: **{same}**."]
    summary_md = "\n".join(lines) + "\n"
    setup = f"""# Setup

- command: `.venv/bin/python bench/campaign_throughput.py --n {args.n} --seed {args.seed}`
- commit: {_git()}, lissom {lissom.__version__}
- machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; load average at the end {os.getloadavg()}
- Ray starts its local cluster inside the timed part (about 5 s here); a long-lived cluster would not pay it per campaign.
"""
    folder = ROOT / "bench" / "runs" / f"{dt.date.today()}-{args.what}"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "setup.md").write_text(setup, encoding="utf-8")
    (folder / "summary.md").write_text(summary_md, encoding="utf-8")
    print(summary_md)
    if not same:
        raise SystemExit("campaign.json differs between executors")


if __name__ == "__main__":
    main()
