"""`lissom campaign`: the distribution file, the classes, the executors' determinism, the
reproducers, and the safety floor on a small campaign of the default distribution."""

from __future__ import annotations

import json
import os
import tomllib
from pathlib import Path

import mujoco  # noqa: F401  (a broken install must fail, not skip)
import numpy as np
import pytest
from lissom import robot
from lissom.cli import main
from lissom.sim.campaign import SAFETY_CLASSES, _Task, run_campaign, run_one
from lissom.sim.distribution import (
    DistributionError,
    load_distribution,
    parse_distribution,
    shipped_distribution,
)
from lissom.sim.drivers import Command, Observation
from lissom.sim.outcome import CLASSES, FAILURE_CLASSES, classify, wilson_interval
from lissom.sim.run import simulate
from lissom.sim.scenario import ScenarioError, parse_scenario, scenario_tables

CAMPAIGN_RUNS = int(os.environ.get("LISSOM_CAMPAIGN_RUNS", "20"))
CAMPAIGN_SEED = 20261222
LIMITS = robot.lwr4().joint_limits


# ---- the classes, on runs whose truth the test sets up itself ----


class JointSweep:
    """Starts at ``q_home`` and moves joint 2 at ``speed_rad_s`` (0: holds the pose)."""

    name = "sweep"

    def __init__(self, q_home: tuple[float, ...], speed_rad_s: float) -> None:
        self.q_home = np.array(q_home)
        self.speed_rad_s = speed_rad_s

    def step(self, obs: Observation) -> Command:
        q = self.q_home.copy()
        q[1] += self.speed_rad_s * (obs.t_s + 0.01)
        qd = np.zeros(7)
        qd[1] = self.speed_rad_s
        zero = np.zeros(7)
        return Command(
            q=q,
            qd=qd,
            qdd=zero,
            jerk=zero,
            gripper_closed=False,
            state="executing",
            mode="test",
            primitive="sweep",
        )


def person_in_front(duration_s: float = 2.0) -> object:
    return parse_scenario(
        {
            "run": {"duration_s": duration_s, "baselines": False},
            "vision": {"dropouts": []},
            "human": {"hand_start": [0.45, 0.0, 0.9], "hand_motion": "still", "distractions": []},
        }
    )


def test_an_arm_swept_into_the_person_is_contact_moving() -> None:
    # Joint 2 tilts the arm forward through the hand 0.45 m ahead at 0.9 m.
    result = simulate(person_in_front(), JointSweep((0.0, -0.6, 0.0, 0.0, 0.0, 0.0, 0.0), -0.3))
    cls, evidence = classify(result)
    assert result.contacts >= 1 and result.log["contact"].any()
    assert cls == "contact_moving", evidence
    assert evidence["contact_cycles_moving"] > 0


def test_a_person_touching_an_arm_at_rest_is_contact_still() -> None:
    # The arm held still, stretched through the hand: contact every cycle, never moving.
    result = simulate(person_in_front(), JointSweep((0.0, -1.2, 0.0, 0.0, 0.0, 0.0, 0.0), 0.0))
    cls, evidence = classify(result)
    assert cls == "contact_still", evidence
    assert evidence["contact_cycles_moving"] == 0 and evidence["contact_cycles_still"] > 100


def test_no_contact_when_the_arm_stays_clear() -> None:
    # Upright, the arm stands 0.45 m from the hand.
    result = simulate(person_in_front(), JointSweep((0.0,) * 7, 0.0))
    assert result.contacts == 0
    assert classify(result)[0] == "timeout"


@pytest.mark.parametrize(("over", "expected"), [(1.0 + 1e-6, "limit_breach"), (1.0 - 1e-6, "timeout")])
def test_a_limit_ratio_is_compared_unrounded(over: float, expected: str) -> None:
    # 1e-6 over the limit would round to 1.0 at 4 decimals: the class must still see it.
    vmax = float(LIMITS["velocity_max"][1])
    result = simulate(person_in_front(0.5), JointSweep((0.0,) * 7, over * vmax))
    cls, evidence = classify(result)
    assert evidence["limit_ratio"]["velocity"] == pytest.approx(over, rel=1e-12)
    assert cls == expected


def test_wilson_interval_matches_published_values() -> None:
    # 0 of 10: upper bound z^2 / (n + z^2); 50 of 100: the textbook (0.404, 0.596).
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(1.96**2 / (10 + 1.96**2))
    lo, hi = wilson_interval(50, 100)
    assert lo == pytest.approx(0.4038, abs=1e-4) and hi == pytest.approx(0.5962, abs=1e-4)


# ---- the distribution ----


def test_a_draw_depends_on_seed_and_index_alone() -> None:
    d = shipped_distribution()
    forward = [d.draw(3, i) for i in range(6)]
    backward = [d.draw(3, i) for i in reversed(range(6))][::-1]
    assert forward == backward
    assert len({s.run.seed for s in forward}) == 6
    assert d.draw(4, 0) != d.draw(3, 0)


def test_the_default_distribution_covers_the_variety_of_the_issue() -> None:
    d = shipped_distribution()
    draws = [d.draw(1, i) for i in range(400)]
    motions = {s.human.hand_motion for s in draws}
    assert motions == {"still", "sway", "reach", "random"}
    x = np.array([s.human.hand_start[0] for s in draws])
    y = np.array([s.human.hand_start[1] for s in draws])
    z = np.array([s.human.hand_start[2] for s in draws])
    speed = np.array([s.human.hand_speed_m_s for s in draws])
    assert x.min() < 0.5 and x.max() > 0.72 and y.min() < -0.3 and y.max() > 0.3
    assert z.min() < 0.85 and z.max() > 1.05 and speed.min() < 0.03 and speed.max() > 0.3
    assert any(s.human.intrusions for s in draws) and any(s.vision.dropouts for s in draws)
    assert any(s.vision.outliers_per_s > 0 for s in draws)
    assert any(len(s.human.distractions) == 2 for s in draws)
    rate = np.array([s.vision.rate_hz for s in draws])
    latency = np.array([s.vision.latency_s for s in draws])
    assert rate.min() < 16 and rate.max() > 29 and latency.min() < 0.035 and latency.max() > 0.095


def test_windows_are_drawn_sorted_and_apart() -> None:
    d = parse_distribution(
        {"vision": {"dropouts": {"count": [3, 3], "length_s": [1.0, 2.0], "start_s": [1.0, 1.5]}}}
    )
    for i in range(20):
        windows = d.draw(0, i).vision.dropouts
        assert len(windows) == 3
        for (_, end), (start, _) in zip(windows[:-1], windows[1:], strict=True):
            assert start > end


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("[human]\nhand_speed = { range = [0.1, 0.2] }", "human.hand_speed"),
        ("[humans]\nhand_motion = 'still'", "humans"),
        ("[human]\nhand_speed_m_s = { range = [0.3, 0.1] }", "human.hand_speed_m_s.range"),
        ("[human]\nhand_speed_m_s = { range = [0.1, 9.0] }", "human.hand_speed_m_s"),
        ("[human]\nhand_motion = { choices = ['still', 'dance'] }", "human.hand_motion"),
        ("[human]\nhand_motion = { choices = [] }", "human.hand_motion.choices"),
        ("[human]\nhand_motion = { choices = ['still'], weights = [1, 2] }", "human.hand_motion.weights"),
        ("[vision]\nrate_hz = { uniform = [1, 2] }", "vision.rate_hz"),
        ("[vision]\ndropouts = { count = [0, 2], length_s = [0.1, 1.0] }", "vision.dropouts.start_s"),
        (
            "[vision]\ndropouts = { count = [0.5, 2], length_s = [0.1, 1], start_s = [0, 1] }",
            "vision.dropouts.count",
        ),
        ("[human]\nhand_start = [{ range = [0.4, 0.6] }, 0.0, { range = [0.8, 9.0] }]", "human.hand_start"),
    ],
)
def test_a_bad_distribution_is_rejected_naming_the_key(tmp_path: Path, text: str, key: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(DistributionError) as e:
        load_distribution(path)
    assert e.value.key == key, str(e.value)
    assert isinstance(e.value, ValueError) and isinstance(e.value, ScenarioError)
    assert main(["campaign", "--distribution", str(path), "--n", "1", "--out", str(tmp_path / "out")]) == 2


def test_a_distribution_file_that_is_not_toml_or_missing_is_a_distribution_error(tmp_path: Path) -> None:
    (tmp_path / "broken.toml").write_text("[human\nhand_motion = 1")
    with pytest.raises(DistributionError, match="not valid TOML"):
        load_distribution(tmp_path / "broken.toml")
    with pytest.raises(DistributionError, match="cannot read distribution file"):
        load_distribution(tmp_path / "absent.toml")


# ---- the runner ----


def test_a_run_that_raises_is_recorded_as_a_crash_with_its_traceback() -> None:
    record = run_one(_Task(index=7, tables={"run": {"duration_s": -1.0}}, name="broken", baselines=False))
    assert record["class"] == "crash" and record["index"] == 7
    assert "run.duration_s" in record["error"] and "Traceback" in record["traceback"]


def test_baselines_run_on_the_same_draw() -> None:
    d = parse_distribution({"run": {"duration_s": 2.0, "baselines": False}})
    scenario = d.draw(3, 0)
    record = run_one(_Task(index=0, tables=scenario_tables(scenario), name=scenario.name, baselines=True))
    assert set(record["baselines"]) == {"raw_vision", "servo"}
    for b in record["baselines"].values():
        assert b["class"] in CLASSES and "joint_jerk_rms_rad_s3" in b


def test_ctrl_c_keeps_what_has_finished(tmp_path: Path) -> None:
    d = parse_distribution({"run": {"duration_s": 0.3, "baselines": False}})

    def interrupt_after_two(fraction: float) -> None:
        if fraction >= 2 / 5:
            raise KeyboardInterrupt

    summary = run_campaign(d, n=5, seed=1, out_dir=tmp_path, workers=1, progress=interrupt_after_two)
    campaign = json.loads((tmp_path / "campaign.json").read_text())
    assert summary.interrupted and campaign["interrupted"]
    assert campaign["finished"] == 2 and [r["index"] for r in campaign["runs"]] == [0, 1]


def test_the_same_seed_gives_the_same_campaign_for_any_worker_count(tmp_path: Path) -> None:
    d = shipped_distribution()
    run_campaign(d, n=4, seed=CAMPAIGN_SEED + 1, out_dir=tmp_path / "one", workers=1)
    run_campaign(d, n=4, seed=CAMPAIGN_SEED + 1, out_dir=tmp_path / "two", workers=2)
    one = (tmp_path / "one" / "campaign.json").read_text()
    assert one == (tmp_path / "two" / "campaign.json").read_text()
    assert json.loads(one)["finished"] == 4


def test_a_failing_scenario_file_reproduces_its_class_alone(tmp_path: Path) -> None:
    # Too short to hand over: every run times out, a failure class with a reproducer each.
    d = parse_distribution(
        {"run": {"duration_s": 1.5, "baselines": False}, "human": {"hand_speed_m_s": {"range": [0.05, 0.2]}}}
    )
    run_campaign(d, n=2, seed=5, out_dir=tmp_path / "c", workers=1)
    campaign = json.loads((tmp_path / "c" / "campaign.json").read_text())
    files = sorted((tmp_path / "c" / "failures").glob("*.toml"))
    assert [f.name for f in files] == [f"{r['index']:05d}-{r['class']}.toml" for r in campaign["runs"]]
    for f, record in zip(files, campaign["runs"], strict=True):
        assert tomllib.loads(f.read_text()) == record["scenario"]
        out = tmp_path / f.stem
        assert main(["handover", "--scenario", str(f), "--out", str(out), "--no-video", "--quiet"]) == 0
        m = json.loads((out / "metrics.json").read_text())
        assert m["class"] == record["class"] == "timeout"
        assert m["max_limit_ratio"] == record["metrics"]["max_limit_ratio"]


# ---- the safety floor, on the default distribution ----


@pytest.fixture(scope="module")
def small_campaign(tmp_path_factory: pytest.TempPathFactory) -> dict:
    out = tmp_path_factory.mktemp("campaign")
    assert main(["campaign", "--n", str(CAMPAIGN_RUNS), "--seed", str(CAMPAIGN_SEED), "--workers", "2",
                 "--out", str(out), "--quiet"]) in (0, 1)  # fmt: skip
    campaign = json.loads((out / "campaign.json").read_text())
    campaign["out"] = out
    return campaign


def test_a_small_campaign_never_touches_while_moving_breaches_or_crashes(small_campaign: dict) -> None:
    bad = [
        (r["index"], r["class"], r.get("error"))
        for r in small_campaign["runs"]
        if r["class"] in SAFETY_CLASSES
    ]
    assert small_campaign["finished"] == CAMPAIGN_RUNS
    assert not bad, bad
    for r in small_campaign["runs"]:
        assert all(v <= 1.0 + 1e-9 for v in r["evidence"]["limit_ratio"].values()), r["index"]


def test_the_small_campaign_writes_its_report_and_a_reproducer_per_failure(small_campaign: dict) -> None:
    out: Path = small_campaign["out"]
    page = (out / "campaign.html").read_text()
    assert "Wilson interval" in page and "campaign_outcomes.png" in page
    for png in ("campaign_outcomes.png", "campaign_positions.png", "campaign_distributions.png"):
        assert (out / png).stat().st_size > 10_000
    failing = {
        f"{r['index']:05d}-{r['class']}.toml" for r in small_campaign["runs"] if r["class"] in FAILURE_CLASSES
    }
    assert {f.name for f in (out / "failures").glob("*.toml")} == failing
    counts = small_campaign["classes"]
    assert sum(counts.values()) == CAMPAIGN_RUNS
    assert small_campaign["success_rate"]["value"] == counts["handed_over"] / CAMPAIGN_RUNS


# ---- the safety floor on the wide distribution: pan-tilt heads, longer intrusions ----

WIDE_RUNS = int(os.environ.get("LISSOM_CAMPAIGN_RUNS", "20")) // 2


def test_a_small_wide_campaign_with_heads_keeps_the_safety_floor(tmp_path: Path) -> None:
    out = tmp_path / "wide"
    assert main(["campaign", "--distribution", "wide", "--n", str(WIDE_RUNS), "--seed", str(CAMPAIGN_SEED),
                 "--workers", "2", "--out", str(out), "--quiet"]) in (0, 1)  # fmt: skip
    campaign = json.loads((out / "campaign.json").read_text())
    assert campaign["finished"] == WIDE_RUNS
    bad = [(r["index"], r["class"], r.get("error")) for r in campaign["runs"] if r["class"] in SAFETY_CLASSES]
    assert not bad, bad
    # The draw covers the new scenario keys: some runs carry a head.
    assert any(r["scenario"].get("head", {}).get("motion", "none") != "none" for r in campaign["runs"])
