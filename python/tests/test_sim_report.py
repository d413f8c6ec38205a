"""The hand-over report: files written, plots with the expected series, frames not blank."""

from __future__ import annotations

import json
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("MPLBACKEND", "Agg")

import mujoco  # noqa: E402, F401  (a broken install must fail, not skip)
import numpy as np
import pytest
from lissom.cli import main  # noqa: E402
from lissom.report import plots  # noqa: E402
from lissom.report.video import render_frames  # noqa: E402
from lissom.sim.run import simulate  # noqa: E402
from lissom.sim.scenario import parse_scenario, shipped_scenario  # noqa: E402

METRIC_KEYS = {
    "outcome",
    "handover_time_s",
    "suspend_count",
    "resume_count",
    "stop_count",
    "robot_human_contacts",
    "max_limit_ratio",
    "cycle_us",
    "tracking_error_m",
    "realtime_factor",
    "events",
}


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("handover")
    assert (
        main(
            [
                "handover",
                "--scenario",
                "nominal",
                "--out",
                str(out),
                "--no-video",
                "--quiet",
                "--duration",
                "8",
            ]
        )
        == 0
    )
    return out


def test_report_files_exist(report_dir: Path) -> None:
    for name in (
        "metrics.json",
        "log.csv",
        "joints.png",
        "timeline.png",
        "target.png",
        "distance.png",
        "baselines.png",
        "report.html",
    ):
        assert (report_dir / name).stat().st_size > 1000, name
    html = (report_dir / "report.html").read_text()
    for name in ("joints.png", "timeline.png", "raw_vision", "servo"):
        assert name in html


def test_metrics_have_the_issue_keys_and_baselines(report_dir: Path) -> None:
    m = json.loads((report_dir / "metrics.json").read_text())
    assert METRIC_KEYS <= set(m)
    assert set(m["max_limit_ratio"]) == {"position", "velocity", "acceleration", "jerk"}
    assert set(m["cycle_us"]) == {"p50", "p99", "p999", "max"}
    assert set(m["tracking_error_m"]) == {"rms", "max"}
    assert all(set(e) == {"t_s", "kind", "detail"} for e in m["events"])
    assert set(m["baselines"]) == {"raw_vision", "servo"}
    assert [row[0] for row in m["comparison"]["rows"]] == [m["driver"], "raw_vision", "servo"]


def test_metrics_report_the_rust_step_beside_the_whole_driver_step(report_dir: Path) -> None:
    m = json.loads((report_dir / "metrics.json").read_text())
    assert m["driver"] == "lissom"
    step, cycle = m["controller_step_us"], m["cycle_us"]
    assert set(step) == set(cycle) == {"p50", "p99", "p999", "max"}
    assert 0 < step["p50"] <= step["p99"] <= step["max"]
    # The Rust step is a part of the driver's step: below it at the median.
    assert step["p50"] < cycle["p50"]
    # A Python driver has no Rust step to report.
    assert all(b.get("controller_step_us") is None for b in m["baselines"].values())


def test_log_csv_has_the_columns(report_dir: Path) -> None:
    header = (report_dir / "log.csv").read_text().splitlines()[0].split(",")
    for col in (
        "t_s",
        "state",
        "mode",
        "primitive",
        "q_cmd_1",
        "qd_cmd_7",
        "qdd_cmd_1",
        "jerk_cmd_1",
        "q_meas_1",
        "qd_meas_1",
        "qdd_meas_1",
        "jerk_meas_1",
        "target_truth_x_m",
        "target_estimate_x_m",
        "target_measurement_z_m",
        "min_human_distance_m",
        "contact",
        "events",
    ):
        assert col in header, col


@pytest.fixture(scope="module")
def short_run():
    return simulate(
        parse_scenario({"run": {"duration_s": 1.0}, "vision": {"dropouts": []}}), record_video=True
    )


def _labels(fig) -> set[str]:
    return {line.get_label() for ax in fig.axes for line in ax.get_lines()}


def test_plots_have_the_expected_series(short_run) -> None:
    joints = _labels(plots.joint_figure(short_run))
    for j in range(1, 8):
        assert {
            f"joint {j} commanded",
            f"joint {j} measured",
            f"joint {j} velocity_max",
            f"joint {j} jerk_max",
        } <= joints
    assert {"truth", "measurement", "estimate"} <= _labels(plots.target_figure(short_run))
    assert {"tool x", "tool y", "tool z", "object x"} <= _labels(plots.timeline_figure(short_run))
    assert {"to the body (all but the offering arm)", "contact"} <= _labels(plots.distance_figure(short_run))


def test_rendered_frames_are_not_blank(short_run) -> None:
    frames = render_frames(short_run, [0, len(short_run.video.t_s) - 1])
    assert len(frames) == 2
    for f in frames:
        assert f.shape == (480, 640, 3) and f.dtype == np.uint8
        # A real picture: many distinct colours and both dark and bright areas.
        assert len(np.unique(f.reshape(-1, 3), axis=0)) > 200
        assert f.min() < 60 and f.max() > 180
    # The arm moved between the first and the last frame.
    assert np.abs(frames[0].astype(int) - frames[1].astype(int)).mean() > 0.5


def test_cli_bad_scenario_names_the_key(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "bad.toml"
    f.write_text("[human]\nhand_speed = 1\n")
    assert (
        main(["handover", "--scenario", str(f), "--out", str(tmp_path / "o"), "--no-video", "--quiet"]) == 2
    )
    assert "human.hand_speed: unknown key" in capsys.readouterr().err


def test_shipped_scenarios_load() -> None:
    assert shipped_scenario("slow_cycle").run.control_cycle_s == 0.04
