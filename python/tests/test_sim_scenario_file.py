"""Scenario TOML files: defaults, and a clear error naming the key for every kind of mistake."""

from __future__ import annotations

from pathlib import Path

import lissom
import pytest
from lissom.sim.scenario import Scenario, ScenarioError, load_scenario, parse_scenario


def test_defaults_are_the_documented_ones() -> None:
    s = parse_scenario({})
    assert s.run.duration_s == 30.0 and s.run.seed == 1
    assert s.vision.rate_hz == 20.0 and s.vision.position_noise_m == 0.005 and s.vision.latency_s == 0.05
    assert s.vision.dropouts == ((8.0, 9.0),) and s.vision.outliers_per_s == 0.0
    assert s.human.hand_start == (0.6, 0.3, 0.9) and s.human.hand_motion == "sway"
    assert (
        s.human.hand_speed_m_s == 0.1 and s.human.distractions == ((12.0, 15.0),) and s.human.intrusions == ()
    )
    assert s == Scenario()


def test_file_values_override_defaults(tmp_path: Path) -> None:
    f = tmp_path / "mine.toml"
    f.write_text('[vision]\nrate_hz = 30\ndropouts = []\n[human]\nhand_motion = "reach"\n')
    s = load_scenario(f)
    assert (
        s.name == "mine"
        and s.vision.rate_hz == 30.0
        and s.vision.dropouts == ()
        and s.human.hand_motion == "reach"
    )
    assert s.run.duration_s == 30.0


@pytest.mark.parametrize(
    ("text", "key", "words"),
    [
        ("[vision]\nrate = 20\n", "vision.rate", "unknown key"),
        ("[camera]\nrate_hz = 20\n", "camera", "unknown table"),
        ('[vision]\nrate_hz = "fast"\n', "vision.rate_hz", "must be a number"),
        ("[vision]\nrate_hz = true\n", "vision.rate_hz", "must be a number"),
        ("[vision]\nrate_hz = -5.0\n", "vision.rate_hz", "must be in"),
        ("[run]\nseed = 1.5\n", "run.seed", "must be an integer"),
        ("[run]\nduration_s = 0\n", "run.duration_s", "must be in"),
        ("[run]\ncontrol_cycle_s = 0.015\n", "run.control_cycle_s", "whole multiple"),
        ("[vision]\ndropouts = [[9.0, 8.0]]\n", "vision.dropouts[0]", "must be after start"),
        ("[vision]\ndropouts = [[1.0, 3.0], [2.0, 4.0]]\n", "vision.dropouts[1]", "not overlap"),
        ("[vision]\ndropouts = [8.0, 9.0]\n", "vision.dropouts[0]", "pair"),
        ("[vision]\noutliers_per_s = 50.0\n", "vision.outliers_per_s", "cannot exceed"),
        ('[human]\nhand_motion = "wave"\n', "human.hand_motion", "must be one of"),
        ("[human]\nhand_start = [0.6, 0.3]\n", "human.hand_start", "list of 3 numbers"),
        ("[human]\nhand_start = [0.1, 0.1, 0.9]\n", "human.hand_start", "0.35 m"),
        ("[human]\nintrusions = [[1.0, 1.0]]\n", "human.intrusions[0]", "must be after start"),
        ("[run]\nbaselines = 1\n", "run.baselines", "true or false"),
    ],
)
def test_bad_files_name_the_key(tmp_path: Path, text: str, key: str, words: str) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert info.value.key == key
    assert str(info.value).startswith(f"{key}: ")
    assert words in str(info.value)
    assert isinstance(info.value, lissom.InvalidInputError) and isinstance(info.value, ValueError)


def test_not_toml_is_a_scenario_error(tmp_path: Path) -> None:
    f = tmp_path / "broken.toml"
    f.write_text("[run\nduration_s = 3\n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(f)


def test_missing_file_is_a_scenario_error(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="cannot read scenario file"):
        load_scenario(tmp_path / "nope.toml")
