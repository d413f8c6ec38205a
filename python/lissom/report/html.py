# ruff: noqa: E501  (MJCF and HTML templates read better unwrapped)
"""``report.html``: the metrics, the comparison with the baselines, the plots and the video."""

from __future__ import annotations

import html
import json
from pathlib import Path
from typing import Any

__all__ = ["COMPARISON_COLUMNS", "comparison_rows", "write_html"]

# (label, function of a metrics dict)
COMPARISON_COLUMNS: list[tuple[str, Any]] = [
    ("outcome", lambda m: m["outcome"]),
    ("hand-over time [s]", lambda m: m["handover_time_s"]),
    ("tool lag [s]", lambda m: m["tracking_lag_s"]["tool"]),
    ("estimate lag [s]", lambda m: m["tracking_lag_s"]["estimate"]),
    ("estimate error RMS [m]", lambda m: m["tracking_error_m"]["rms"]),
    ("tool tracking error RMS [m]", lambda m: m["tool_tracking_error_m"]["rms"]),
    ("joint jerk RMS [rad/s³]", lambda m: m["joint_jerk_rms_rad_s3"]),
    ("log dimensionless jerk", lambda m: m["log_dimensionless_jerk"]),
    ("max velocity ratio", lambda m: m["max_limit_ratio"]["velocity"]),
    ("max acceleration ratio", lambda m: m["max_limit_ratio"]["acceleration"]),
    ("max jerk ratio", lambda m: m["max_limit_ratio"]["jerk"]),
    ("stops", lambda m: m["stop_count"]),
    ("contacts", lambda m: m["robot_human_contacts"]),
]


def comparison_rows(runs: dict[str, dict[str, Any]]) -> list[list[Any]]:
    """One row per driver: its name, then the columns of :data:`COMPARISON_COLUMNS`."""
    return [[name] + [f(m) for _, f in COMPARISON_COLUMNS] for name, m in runs.items()]


def _cell(v: Any) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


DESCRIPTIONS = {
    "reactive": "the controller under test: Kalman-filtered target, tracked with its velocity",
    "lissom": "lissom.Controller (the project's reactive controller)",
    "raw_vision": "baseline: tracks the raw vision measurements, no Kalman filter",
    "servo": "baseline: replans to the target as if it were at rest every cycle (servo-style smoothing)",
}


def write_html(
    out_dir: Path,
    metrics: dict[str, Any],
    runs: dict[str, dict[str, Any]],
    plots: list[str],
    video: str | None,
) -> Path:
    main = metrics
    rows = comparison_rows(runs)
    header = "".join(f"<th>{html.escape(c)}</th>" for c, _ in COMPARISON_COLUMNS)
    body = "".join(
        "<tr>"
        + f"<td><b>{html.escape(r[0])}</b><br><small>{html.escape(DESCRIPTIONS.get(r[0], ''))}</small></td>"
        + "".join(f"<td>{_cell(v)}</td>" for v in r[1:])
        + "</tr>"
        for r in rows
    )
    key_rows = [
        ("outcome", main["outcome"]),
        ("hand-over time [s]", main["handover_time_s"]),
        (
            "suspend / resume / stop",
            f"{main['suspend_count']} / {main['resume_count']} / {main['stop_count']}",
        ),
        ("robot-human contacts", main["robot_human_contacts"]),
        ("min distance to the body [m]", main["min_human_distance_m"]),
        (
            "max limit ratio v / a / j",
            " / ".join(f"{main['max_limit_ratio'][k]:.4f}" for k in ("velocity", "acceleration", "jerk")),
        ),
        (
            "controller step [µs] p50 / p99 / p99.9 / max",
            " / ".join(str(main["cycle_us"][k]) for k in ("p50", "p99", "p999", "max")),
        ),
        (
            "estimate error [m] RMS / max",
            f"{main['tracking_error_m']['rms']} / {main['tracking_error_m']['max']}",
        ),
        ("real-time factor (no video)", main["realtime_factor"]),
    ]
    keys = "".join(f"<tr><th>{html.escape(k)}</th><td>{_cell(v)}</td></tr>" for k, v in key_rows)
    events = "".join(
        f"<tr><td>{e['t_s']:.2f}</td><td>{html.escape(e['kind'])}</td><td>{html.escape(e['detail'])}</td></tr>"
        for e in main["events"]
    )
    images = "".join(
        f'<figure><img src="{html.escape(p)}" alt="{html.escape(p)}"><figcaption>{html.escape(p)}</figcaption></figure>'
        for p in plots
    )
    video_html = (
        f'<video src="{html.escape(video)}" controls loop muted width="640"></video>'
        if video
        else "<p>(video not rendered: --no-video)</p>"
    )
    page = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>lissom hand-over: {html.escape(main["scenario"])}</title>
<style>
body {{ font-family: sans-serif; max-width: 1200px; margin: 1em auto; color: #222; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }}
th, td {{ border: 1px solid #ccc; padding: 3px 8px; text-align: left; vertical-align: top; }}
img {{ max-width: 100%; }} figure {{ margin: 1em 0; }} small {{ color: #666; }}
</style></head><body>
<h1>Hand-over: scenario <code>{html.escape(main["scenario"])}</code>, driver <code>{html.escape(main["driver"])}</code>, seed {main["seed"]}</h1>
<h2>Result</h2><table>{keys}</table>
<h2>Video</h2>{video_html}
<h2>Compared with what people would use instead</h2>
<p>Same scenario, same seed, same simulated person and camera; only the driver differs.
Lags are the delays that best align the tool (or the estimate) with the object's true motion;
the log dimensionless jerk is of the tool's path up to the hand-over (closer to zero is smoother).</p>
<table><tr><th>driver</th>{header}</tr>{body}</table>
<h2>Plots</h2>{images}
<h2>Events</h2><table><tr><th>t [s]</th><th>kind</th><th>detail</th></tr>{events}</table>
<h2>Scenario</h2><pre>{html.escape(json.dumps(main.get("scenario_config", {}), indent=2))}</pre>
</body></html>
"""
    path = out_dir / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
