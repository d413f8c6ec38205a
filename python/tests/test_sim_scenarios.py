"""Shipped hand-over scenarios run headless (no video, no baselines) and end as expected."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402, F401  (a broken install must fail, not skip)
import pytest
from lissom.sim.metrics import metrics  # noqa: E402
from lissom.sim.outcome import LIMIT_TOLERANCE  # noqa: E402
from lissom.sim.run import simulate  # noqa: E402
from lissom.sim.scenario import shipped_scenario, shipped_scenarios  # noqa: E402

HANDED_OVER = [
    "nominal",
    "distracted",
    "dropouts_outliers",
    "fast_hand",
    "intrusion",
    "slow_cycle",
    "head_follow",
]

_cache: dict[str, dict] = {}


def run(name: str) -> dict:
    if name not in _cache:
        _cache[name] = metrics(simulate(shipped_scenario(name)))
    return _cache[name]


def test_every_expected_scenario_is_shipped() -> None:
    assert set(HANDED_OVER) | {"unreachable"} == set(shipped_scenarios())


@pytest.mark.parametrize("name", HANDED_OVER)
def test_handed_over_without_contact_within_limits(name: str) -> None:
    m = run(name)
    assert m["outcome"] == "handed_over", m["events"]
    assert m["handover_time_s"] is not None and 0.0 < m["handover_time_s"] < 30.0
    assert m["robot_human_contacts"] == 0
    for kind, ratio in m["max_limit_ratio"].items():
        assert 0.0 < ratio <= 1.0 + LIMIT_TOLERANCE, (kind, ratio)


def test_distracted_suspends_and_resumes() -> None:
    m = run("distracted")
    assert m["suspend_count"] >= 1 and m["resume_count"] >= 1
    suspend = next(e for e in m["events"] if e["kind"] == "suspend")
    assert suspend["detail"] == "person not looking"
    # The suspend comes after the person starts turning away (1.2 s) and within the turn.
    assert 1.2 <= suspend["t_s"] <= 1.8


def test_dropout_suspends_until_vision_is_back_and_outliers_are_rejected() -> None:
    m = run("dropouts_outliers")
    assert m["vision"]["outlier"] >= 10  # the scenario does throw outliers at the tracker
    suspend = next(e for e in m["events"] if e["kind"] == "suspend")
    resume = next(e for e in m["events"] if e["kind"] == "resume")
    assert suspend["detail"] == "target lost by vision"
    # Lost within the dropout (1.5-2.3 s, lost after 0.4 s without a measurement), back after it.
    assert 1.5 < suspend["t_s"] < 2.3 < resume["t_s"] < 2.6
    # The outliers (0.25 m off, 11 of them) do not pull the estimate: its error stays that of
    # the noise (1.7 cm RMS with the outliers turned off).
    assert m["tracking_error_m"]["rms"] < 0.025


def test_intrusion_stops_before_contact() -> None:
    m = run("intrusion")
    assert m["stop_count"] >= 1
    stop = next(e for e in m["events"] if e["kind"] == "stop")
    assert stop["detail"].startswith("collision predicted")
    assert 0.8 <= stop["t_s"] <= 3.0
    assert m["robot_human_contacts"] == 0


def test_unreachable_gives_up_cleanly() -> None:
    m = run("unreachable")
    assert m["outcome"] == "aborted"
    kinds = [e["kind"] for e in m["events"]]
    assert "unreachable" in kinds and "abort" in kinds
    assert m["robot_human_contacts"] == 0
    for ratio in m["max_limit_ratio"].values():
        assert ratio <= 1.0 + LIMIT_TOLERANCE
