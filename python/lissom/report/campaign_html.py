"""The campaign's page: a table of classes with the success rate, plots of the outcome against
the drawn keys, and the failing runs with their reproducers (``campaign.html``)."""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

import numpy as np

from lissom.sim.outcome import CLASSES, FAILURE_CLASSES

__all__ = ["CLASS_COLORS", "write_campaign_html"]

CLASS_COLORS = {
    "handed_over": "#2a9d3f",
    "contact_moving": "#d62728",
    "contact_still": "#ff9896",
    "limit_breach": "#9467bd",
    "fault": "#8c564b",
    "crash": "#000000",
    "timeout": "#ff7f0e",
    "aborted_reachable": "#e377c2",
    "aborted_unreachable": "#7f7f7f",
}

SPEED_BINS_M_S = (0.0, 0.1, 0.2, 0.3, 0.4, np.inf)


def _stacked(ax: Any, groups: list[str], classes_per_group: list[list[str]], title: str) -> None:
    bottom = np.zeros(len(groups))
    for c in CLASSES:
        counts = np.array([sum(1 for x in g if x == c) for g in classes_per_group], dtype=float)
        if counts.any():
            ax.bar(groups, counts, bottom=bottom, color=CLASS_COLORS[c], label=c)
            bottom += counts
    ax.set_title(title)
    ax.set_ylabel("runs")


def _figures(runs: list[dict[str, Any]], out: Path) -> list[str]:
    import matplotlib.pyplot as plt

    names = []
    classes = [r["class"] for r in runs]
    human = [r["scenario"]["human"] for r in runs]

    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    motions = sorted({h["hand_motion"] for h in human})
    _stacked(
        axes[0],
        motions,
        [[c for c, h in zip(classes, human, strict=True) if h["hand_motion"] == m] for m in motions],
        "outcome by hand motion",
    )
    labels, groups = [], []
    for lo, hi in zip(SPEED_BINS_M_S[:-1], SPEED_BINS_M_S[1:], strict=True):
        labels.append(f"{lo:g}-{hi:g}" if np.isfinite(hi) else f">{lo:g}")
        groups.append([c for c, h in zip(classes, human, strict=True) if lo <= h["hand_speed_m_s"] < hi])
    _stacked(axes[1], labels, groups, "outcome by hand speed [m/s]")
    axes[1].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(out / "campaign_outcomes.png", dpi=80)
    plt.close(fig)
    names.append("campaign_outcomes.png")

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    start = np.array([h["hand_start"] for h in human])
    for c in CLASSES:
        sel = np.array([x == c for x in classes])
        if sel.any():
            axes[0].scatter(start[sel, 0], start[sel, 1], s=10, color=CLASS_COLORS[c], label=c)
            axes[1].scatter(
                np.hypot(start[sel, 0], start[sel, 1]), start[sel, 2], s=10, color=CLASS_COLORS[c]
            )
    axes[0].set_xlabel("hand x (forward) [m]")
    axes[0].set_ylabel("hand y (left) [m]")
    axes[0].set_title("outcome by the hand's start")
    axes[0].legend(fontsize=7)
    axes[1].set_xlabel("hand distance from the robot's axis [m]")
    axes[1].set_ylabel("hand height [m]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "campaign_positions.png", dpi=80)
    plt.close(fig)
    names.append("campaign_positions.png")

    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    times = [r["metrics"]["handover_time_s"] for r in runs if r["class"] == "handed_over"]
    baseline_times = {
        name: [
            r["baselines"][name]["handover_time_s"]
            for r in runs
            if r.get("baselines") and r["baselines"][name]["handover_time_s"] is not None
        ]
        for name in ("raw_vision", "servo")
    }
    time_bins = np.linspace(0.0, max([1.0] + times + sum(baseline_times.values(), [])) + 0.1, 31)
    if times:
        axes[0].hist(times, bins=time_bins, color=CLASS_COLORS["handed_over"], alpha=0.8, label="lissom")
    for name, bt in baseline_times.items():
        if bt:
            axes[0].hist(bt, bins=time_bins, histtype="step", label=name)
    axes[0].set_xlabel("hand-over time [s]")
    axes[0].set_title("hand-over times")
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=7)
    d = [
        r["metrics"]["min_human_distance_m"]
        for r in runs
        if r.get("metrics", {}).get("min_human_distance_m") is not None
    ]
    if d:
        axes[1].hist(d, bins=np.linspace(min(0.0, min(d)), max(d) + 1e-3, 31), color="#1f77b4")
    axes[1].set_xlabel("min distance arm to the body (offering hand excluded) [m]")
    axes[1].set_title("closest approach to the person")
    kinds = ("position", "velocity", "acceleration", "jerk")
    ratios = {k: [r["evidence"]["limit_ratio"][k] for r in runs if "evidence" in r] for k in kinds}
    top = max([1.1] + [max(v) for v in ratios.values() if v])
    for kind, values in ratios.items():
        if values:
            axes[2].hist(values, bins=np.linspace(0.0, top, 45), histtype="step", label=kind)
    axes[2].axvline(1.0, color="k", lw=1)
    axes[2].set_xlabel("max commanded / limit")
    axes[2].set_title("limit ratios (1 = the limit)")
    axes[2].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "campaign_distributions.png", dpi=80)
    plt.close(fig)
    names.append("campaign_distributions.png")
    return names


def _table(rows: list[list[Any]], header: list[str]) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{v}</td>" for v in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def write_campaign_html(out: Path, campaign: dict[str, Any], summary: str) -> Path:
    """Write ``campaign.html`` (and its PNGs) into ``out`` for a ``campaign.json`` document."""
    runs = campaign["runs"]
    n = max(1, len(runs))
    counts = campaign["classes"]
    lo, hi = campaign["success_rate"]["ci95"]
    class_rows = [
        [f'<span style="color:{CLASS_COLORS[c]}">■</span> {c}', counts[c], f"{100 * counts[c] / n:.1f} %"]
        for c in CLASSES
    ]
    failing = [r for r in runs if r["class"] in FAILURE_CLASSES]
    fail_rows = [
        [
            r["index"],
            r["class"],
            html.escape(r["scenario"]["human"]["hand_motion"]),
            f"{r['scenario']['human']['hand_speed_m_s']:.2f}",
            html.escape(str(r.get("error") or r.get("events_by_kind", ""))),
            f'<a href="failures/{r["index"]:05d}-{r["class"]}.toml">{r["index"]:05d}-{r["class"]}.toml</a>',
        ]
        for r in failing[:200]
    ]
    images = (
        "".join(f'<figure><img src="{p}" alt="{p}"></figure>' for p in _figures(runs, out)) if runs else ""
    )
    name = html.escape(campaign["distribution"]["name"])
    page = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>lissom campaign, seed {campaign["seed"]}</title>
<style>
body {{ font-family: sans-serif; max-width: 1250px; margin: 1em auto; color: #222; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }}
th, td {{ border: 1px solid #ccc; padding: 3px 8px; text-align: left; }}
img {{ max-width: 100%; }}
</style></head><body>
<h1>Campaign: {campaign["finished"]} runs of <code>{name}</code>, seed {campaign["seed"]}</h1>
<p>{html.escape(summary)}</p>
<p>Success (handed over): {100 * campaign["success_rate"]["value"]:.1f} %, 95 % Wilson interval
{100 * lo:.1f} to {100 * hi:.1f} %. Classes are defined in <code>lissom.sim.outcome</code> and
<code>docs/campaign.md</code>.</p>
{_table(class_rows, ["class", "runs", "share"])}
{images}
<h2>Failing runs ({len(failing)}{", first 200" if len(failing) > 200 else ""})</h2>
<p>Each file reproduces its run alone: <code>lissom handover --scenario FILE</code>.</p>
{_table(fail_rows, ["run", "class", "motion", "speed [m/s]", "error / events", "scenario"])}
<h2>Distribution</h2><pre>{html.escape(campaign["distribution"]["source"])}</pre>
</body></html>
"""
    path = out / "campaign.html"
    path.write_text(page, encoding="utf-8")
    return path
