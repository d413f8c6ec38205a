"""The whole job: run a scenario with the controller and the baselines, write the report.

``run_handover(scenario, out_dir)`` writes into ``out_dir``:

* ``metrics.json`` -- the main run's metrics (see :mod:`lissom.sim.metrics`), its ``class``
  (:func:`lissom.sim.outcome.classify`) with the ``class_evidence``, plus
  ``baselines`` (the same metrics for each baseline) and ``comparison`` (the table's rows).
* ``log.csv`` -- one row per control cycle of the main run (columns in ``docs/scenarios.md``).
* ``joints.png``, ``timeline.png``, ``target.png``, ``distance.png``, ``baselines.png``.
* ``handover.mp4`` -- the main run rendered offscreen (unless ``video=False``).
* ``report.html`` -- all of it on one page.
"""

from __future__ import annotations

import csv
import json
import os
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from lissom.sim.metrics import metrics as compute_metrics
from lissom.sim.outcome import classify
from lissom.sim.run import RunResult, simulate
from lissom.sim.scenario import Scenario

__all__ = ["BASELINES", "main_driver_name", "run_handover", "summary_line", "write_log_csv"]

BASELINES = ("raw_vision", "servo")


def main_driver_name(requested: str = "auto") -> str:
    """``"lissom"`` when ``lissom.Controller`` exists and ``requested`` is ``"auto"``, else the
    built-in ``"reactive"`` driver (or what was requested)."""
    if requested != "auto":
        return requested
    import lissom
    from lissom.sim.task import ControllerDriver

    auto = hasattr(lissom, "Controller") and ControllerDriver.available() and ControllerDriver.auto_default
    return "lissom" if auto else "reactive"


def write_log_csv(result: RunResult, path: Path) -> Path:
    """The per-cycle log as CSV: scalar columns, then per-joint and per-axis columns."""
    log = result.log
    n = len(log["t_s"])
    columns: list[tuple[str, Any]] = [
        ("t_s", log["t_s"]),
        ("state", log["state"]),
        ("mode", log["mode"]),
        ("primitive", log["primitive"]),
    ]
    for key in (
        "q_cmd",
        "qd_cmd",
        "qdd_cmd",
        "jerk_cmd",
        "q_meas",
        "qd_meas",
        "qdd_meas",
        "jerk_meas",
        "tau_ext",
    ):
        for j in range(log[key].shape[1]):
            columns.append((f"{key}_{j + 1}", log[key][:, j]))
    for key in ("target_truth", "target_measurement", "target_estimate", "tcp_meas"):
        for axis, name in enumerate("xyz"):
            columns.append((f"{key}_{name}_m", log[key][:, axis]))
    columns += [
        ("min_human_distance_m", log["min_human_distance_m"]),
        ("min_hand_distance_m", log["min_hand_distance_m"]),
        ("looking_away", log["looking_away"]),
        ("grasped", log["grasped"].astype(int)),
        ("contact", log["contact"].astype(int)),
        ("events", log["events"]),
    ]
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow([name for name, _ in columns])
        for k in range(n):
            row = []
            for _, values in columns:
                v = values[k]
                if isinstance(v, float | np.floating):
                    row.append("" if np.isnan(v) else f"{float(v):.6g}")
                else:
                    row.append(str(v))
            w.writerow(row)
    return path


def summary_line(m: dict[str, Any]) -> str:
    """One line: the class (outcome when not classified), time to hand-over, events."""
    kinds: dict[str, int] = {}
    for e in m["events"]:
        if e["kind"] in ("suspend", "resume", "stop", "grasp", "release", "contact", "abort", "unreachable"):
            kinds[e["kind"]] = kinds.get(e["kind"], 0) + 1
    events = ", ".join(f"{k} x{v}" for k, v in kinds.items()) or "none"
    t = "-" if m["handover_time_s"] is None else f"{m['handover_time_s']:.2f} s"
    return (
        f"{m['scenario']}: {m.get('class', m['outcome'])} (hand-over at {t}; driver {m['driver']}; "
        f"events: {events}; contacts {m['robot_human_contacts']}; "
        f"{m['realtime_factor']}x real time)"
    )


def _baselines_figure(runs: dict[str, RunResult]) -> Any:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    for name, r in runs.items():
        t = r.log["t_s"]
        err = np.linalg.norm(r.log["tcp_meas"] - r.log["target_truth"], axis=1)
        axes[0].plot(t, err, lw=1.0, label=name)
        jerk = np.linalg.norm(r.log["jerk_cmd"], axis=1)
        axes[1].plot(t, jerk, lw=0.8, label=name)
    axes[0].set_ylabel("tool to object [m]")
    axes[1].set_ylabel("|commanded jerk| [rad/s³]")
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("controller and baselines in the same scenario")
    fig.tight_layout()
    return fig


def run_handover(
    scenario: Scenario,
    out_dir: str | os.PathLike[str],
    *,
    video: bool = True,
    baselines: bool | None = None,
    driver: str = "auto",
    progress: bool = True,
) -> dict[str, Any]:
    """Run ``scenario`` (and its baselines), write the report into ``out_dir``, return the
    main run's metrics (as written to ``metrics.json``)."""
    from lissom.report import plots
    from lissom.report.html import COMPARISON_COLUMNS, comparison_rows, write_html
    from lissom.report.progress import ProgressBar

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    main_name = main_driver_name(driver)
    with_baselines = scenario.run.baselines if baselines is None else baselines
    # Without video the timing is the run's own; with video the states are only recorded
    # (copies), and rendering happens after the timed loop.
    main = simulate(
        scenario,
        main_name,
        record_video=video,
        progress=ProgressBar(f"simulating {main_name}", enabled=progress),
    )
    runs = {main_name: main}
    if with_baselines:
        for name in BASELINES:
            runs[name] = simulate(scenario, name, progress=ProgressBar(f"baseline {name}", enabled=progress))
    all_metrics = {name: compute_metrics(r) for name, r in runs.items()}
    m = dict(all_metrics[main_name])
    m["class"], m["class_evidence"] = classify(main)
    m["scenario_config"] = asdict(scenario)
    m["baselines"] = {
        k: {kk: vv for kk, vv in v.items() if kk != "events"}
        for k, v in all_metrics.items()
        if k != main_name
    }
    m["comparison"] = {
        "columns": ["driver"] + [c for c, _ in COMPARISON_COLUMNS],
        "rows": comparison_rows(all_metrics),
    }
    write_log_csv(main, out / "log.csv")
    import matplotlib.pyplot as plt

    figures = {
        "joints.png": plots.joint_figure(main),
        "timeline.png": plots.timeline_figure(main),
        "target.png": plots.target_figure(main),
        "distance.png": plots.distance_figure(main),
    }
    if with_baselines:
        figures["baselines.png"] = _baselines_figure(runs)
    for name, fig in figures.items():
        fig.savefig(out / name, dpi=90)
        plt.close(fig)
    video_name = None
    if video:
        from lissom.report.video import write_video

        write_video(main, out / "handover.mp4", progress=ProgressBar("rendering video", enabled=progress))
        video_name = "handover.mp4"
    (out / "metrics.json").write_text(json.dumps(m, indent=2, default=_json_default) + "\n", encoding="utf-8")
    write_html(out, m, all_metrics, list(figures), video_name)
    return m


def _json_default(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(f"not JSON serializable: {type(value).__name__}")
