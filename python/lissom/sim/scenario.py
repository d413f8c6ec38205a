"""Hand-over scenarios: TOML files with a default for every key and strict validation.

A scenario file has the tables ``[run]``, ``[vision]``, ``[human]`` and, for a camera on a
pan-tilt head, ``[head]``; every key is optional and documented in ``docs/scenarios.md``.
Unknown tables or keys, values of the wrong type and impossible values raise
:class:`ScenarioError` (a :class:`lissom.InvalidInputError`, so also a ``ValueError``) whose
message starts with the dotted key, e.g. ``vision.rate_hz``.

Positions are in metres in the robot base frame: on the floor under the arm's pedestal, x
forward, z up (see :mod:`lissom.sim.scene`).
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

from lissom import InvalidInputError
from lissom.frames import FRAME_HISTORY_LEN

__all__ = [
    "HAND_MOTIONS",
    "HEAD_MOTIONS",
    "HeadConfig",
    "HumanConfig",
    "RunConfig",
    "Scenario",
    "ScenarioError",
    "VisionConfig",
    "dump_scenario",
    "load_scenario",
    "parse_scenario",
    "read_toml",
    "scenario_tables",
    "shipped_scenario",
    "shipped_scenarios",
]

HAND_MOTIONS = ("still", "sway", "reach", "random")
HEAD_MOTIONS = ("none", "follow", "sinusoid")
# The arm keeps this many head readings per joint (the frame graph's history); a measurement
# must be younger than the oldest of them when it is converted.
HEAD_READINGS_KEPT = FRAME_HISTORY_LEN


class ScenarioError(InvalidInputError):
    """A scenario file is malformed; ``key`` is the dotted key at fault (``""`` for the file)."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(f"{key}: {message}" if key else message)
        self.key = key


Window = tuple[float, float]


@dataclass(frozen=True)
class RunConfig:
    """``[run]``: how long, how random, and the simulator's and controller's clocks."""

    duration_s: float = 30.0
    seed: int = 1
    control_cycle_s: float = 0.01
    physics_step_s: float = 0.002
    video_fps: float = 20.0
    baselines: bool = True


@dataclass(frozen=True)
class VisionConfig:
    """``[vision]``: the simulated stereo camera that measures the object's position."""

    rate_hz: float = 20.0
    position_noise_m: float = 0.005
    latency_s: float = 0.05
    dropouts: tuple[Window, ...] = ((8.0, 9.0),)
    outliers_per_s: float = 0.0
    outlier_magnitude_m: float = 0.2
    occlusion: bool = True
    camera_position: tuple[float, float, float] = (0.2, -0.9, 1.6)


@dataclass(frozen=True)
class HumanConfig:
    """``[human]``: where the person holds the object, how it moves, and what else they do."""

    hand_start: tuple[float, float, float] = (0.6, 0.3, 0.9)
    hand_motion: str = "sway"
    hand_speed_m_s: float = 0.1
    sway_amplitude_m: float = 0.08
    reach_distance_m: float = 0.2
    distractions: tuple[Window, ...] = ((12.0, 15.0),)
    intrusions: tuple[Window, ...] = ()
    release_delay_s: float = 0.3


@dataclass(frozen=True)
class HeadConfig:
    """``[head]``: the pan-tilt head the camera sits on. ``motion = "none"`` (the default) is no
    head: the camera is fixed at ``vision.camera_position`` and measures in the base frame."""

    motion: str = "none"
    latency_s: float = 0.01
    max_speed_rad_s: float = 2.0
    follow_gain_per_s: float = 8.0
    pan_amplitude_rad: float = 0.3
    pan_period_s: float = 4.0
    tilt_amplitude_rad: float = 0.0
    tilt_period_s: float = 4.0
    pan_bias_rad: float = 0.0
    reading_stamp_error_s: float = 0.0

    @property
    def enabled(self) -> bool:
        return self.motion != "none"


@dataclass(frozen=True)
class Scenario:
    """A whole scenario. ``name`` is the file's stem (``"default"`` for the built-in one)."""

    name: str = "default"
    run: RunConfig = field(default_factory=RunConfig)
    vision: VisionConfig = field(default_factory=VisionConfig)
    human: HumanConfig = field(default_factory=HumanConfig)
    head: HeadConfig = field(default_factory=HeadConfig)

    def with_overrides(self, *, seed: int | None = None, duration_s: float | None = None) -> Scenario:
        """A copy with ``run.seed`` and/or ``run.duration_s`` replaced (validated)."""
        run = self.run
        if seed is not None:
            _check_int("run.seed", seed, minimum=0)
            run = _replace(run, seed=seed)
        if duration_s is not None:
            run = _replace(
                run, duration_s=_check_float("run.duration_s", duration_s, 0.0, 3600.0, lo_open=True)
            )
        return Scenario(name=self.name, run=run, vision=self.vision, human=self.human, head=self.head)


def _replace(obj: Any, **changes: Any) -> Any:
    values = {f.name: getattr(obj, f.name) for f in fields(obj)}
    values.update(changes)
    return type(obj)(**values)


# ---- checks: each returns the value converted to its Python type, or raises naming the key ----


def _type_name(value: object) -> str:
    return type(value).__name__


def _check_float(key: str, value: object, lo: float, hi: float, *, lo_open: bool = False) -> float:
    # bool is an int subclass in Python; `true` for a number is a mistake, not 1.0.
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ScenarioError(key, f"must be a number, got {_type_name(value)} {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ScenarioError(key, f"must be finite, got {x!r}")
    if x < lo or (lo_open and x <= lo) or x > hi:
        left = "(" if lo_open else "["
        raise ScenarioError(key, f"must be in {left}{lo}, {hi}], got {x!r}")
    return x


def _check_int(key: str, value: object, *, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ScenarioError(key, f"must be an integer, got {_type_name(value)} {value!r}")
    if value < minimum:
        raise ScenarioError(key, f"must be >= {minimum}, got {value!r}")
    return value


def _check_bool(key: str, value: object) -> bool:
    if not isinstance(value, bool):
        raise ScenarioError(key, f"must be true or false, got {_type_name(value)} {value!r}")
    return value


def _check_point(key: str, value: object, lo: float, hi: float) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise ScenarioError(key, f"must be a list of 3 numbers [x, y, z] in metres, got {value!r}")
    x, y, z = (_check_float(f"{key}[{i}]", v, lo, hi) for i, v in enumerate(value))
    return (x, y, z)


def _check_windows(key: str, value: object) -> tuple[Window, ...]:
    if not isinstance(value, list):
        raise ScenarioError(key, f"must be a list of [start_s, end_s] windows, got {value!r}")
    windows: list[Window] = []
    for i, w in enumerate(value):
        if not isinstance(w, list) or len(w) != 2:
            raise ScenarioError(f"{key}[{i}]", f"must be a [start_s, end_s] pair, got {w!r}")
        start = _check_float(f"{key}[{i}][0]", w[0], 0.0, 1e6)
        end = _check_float(f"{key}[{i}][1]", w[1], 0.0, 1e6)
        if end <= start:
            raise ScenarioError(f"{key}[{i}]", f"end {end} s must be after start {start} s")
        if windows and start < windows[-1][1]:
            raise ScenarioError(f"{key}[{i}]", f"windows must be sorted and not overlap, got {w!r}")
        windows.append((start, end))
    return tuple(windows)


def _parse_table(section: str, table: object, checks: dict[str, Any], defaults: Any) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise ScenarioError(section, f"must be a table, got {_type_name(table)}")
    out: dict[str, Any] = {}
    for key, value in table.items():
        if key not in checks:
            known = ", ".join(sorted(checks))
            raise ScenarioError(f"{section}.{key}", f"unknown key (known keys of [{section}]: {known})")
        out[key] = checks[key](f"{section}.{key}", value)
    return {f.name: out.get(f.name, getattr(defaults, f.name)) for f in fields(defaults)}


def parse_scenario(data: dict[str, Any], *, name: str = "default") -> Scenario:
    """Validate a decoded TOML document and fill in the defaults."""
    known_sections = ("run", "vision", "human", "head")
    for section in data:
        if section not in known_sections:
            raise ScenarioError(section, f"unknown table (known: {', '.join(known_sections)})")
    run = _parse_table(
        "run",
        data.get("run", {}),
        {
            "duration_s": lambda k, v: _check_float(k, v, 0.0, 3600.0, lo_open=True),
            "seed": lambda k, v: _check_int(k, v, minimum=0),
            "control_cycle_s": lambda k, v: _check_float(k, v, 0.001, 0.1),
            "physics_step_s": lambda k, v: _check_float(k, v, 0.0005, 0.005),
            "video_fps": lambda k, v: _check_float(k, v, 1.0, 60.0),
            "baselines": _check_bool,
        },
        RunConfig(),
    )
    ratio = run["control_cycle_s"] / run["physics_step_s"]
    if abs(ratio - round(ratio)) > 1e-6:
        raise ScenarioError(
            "run.control_cycle_s",
            f"must be a whole multiple of run.physics_step_s ({run['physics_step_s']}), "
            f"got {run['control_cycle_s']}",
        )
    vision = _parse_table(
        "vision",
        data.get("vision", {}),
        {
            "rate_hz": lambda k, v: _check_float(k, v, 0.0, 1000.0, lo_open=True),
            "position_noise_m": lambda k, v: _check_float(k, v, 0.0, 0.5),
            "latency_s": lambda k, v: _check_float(k, v, 0.0, 2.0),
            "dropouts": _check_windows,
            "outliers_per_s": lambda k, v: _check_float(k, v, 0.0, 1000.0),
            "outlier_magnitude_m": lambda k, v: _check_float(k, v, 0.0, 5.0, lo_open=True),
            "occlusion": _check_bool,
            "camera_position": lambda k, v: _check_point(k, v, -10.0, 10.0),
        },
        VisionConfig(),
    )
    if vision["outliers_per_s"] > vision["rate_hz"]:
        raise ScenarioError(
            "vision.outliers_per_s",
            f"cannot exceed vision.rate_hz ({vision['rate_hz']}), got {vision['outliers_per_s']}",
        )

    def check_motion(key: str, value: object) -> str:
        if not isinstance(value, str) or value not in HAND_MOTIONS:
            raise ScenarioError(key, f"must be one of {', '.join(map(repr, HAND_MOTIONS))}, got {value!r}")
        return value

    human = _parse_table(
        "human",
        data.get("human", {}),
        {
            "hand_start": lambda k, v: _check_point(k, v, -5.0, 5.0),
            "hand_motion": check_motion,
            "hand_speed_m_s": lambda k, v: _check_float(k, v, 0.0, 3.0),
            "sway_amplitude_m": lambda k, v: _check_float(k, v, 0.0, 0.5),
            "reach_distance_m": lambda k, v: _check_float(k, v, 0.0, 0.6),
            "distractions": _check_windows,
            "intrusions": _check_windows,
            "release_delay_s": lambda k, v: _check_float(k, v, 0.0, 10.0),
        },
        HumanConfig(),
    )
    if not 0.2 <= human["hand_start"][2] <= 2.0:
        raise ScenarioError(
            "human.hand_start[2]",
            f"the hand's height must be in [0.2, 2.0] m above the floor, got {human['hand_start'][2]}",
        )
    if math.hypot(human["hand_start"][0], human["hand_start"][1]) < 0.35:
        raise ScenarioError(
            "human.hand_start",
            "the hand must be at least 0.35 m from the robot's axis (the person would stand inside "
            f"the pedestal), got {list(human['hand_start'])}",
        )
    head = _parse_head(data.get("head", {}), run=run, vision=vision)
    return Scenario(
        name=name,
        run=RunConfig(**run),
        vision=VisionConfig(**vision),
        human=HumanConfig(**human),
        head=HeadConfig(**head),
    )


def _parse_head(table: object, *, run: dict[str, Any], vision: dict[str, Any]) -> dict[str, Any]:
    def check_motion(key: str, value: object) -> str:
        if not isinstance(value, str) or value not in HEAD_MOTIONS:
            raise ScenarioError(key, f"must be one of {', '.join(map(repr, HEAD_MOTIONS))}, got {value!r}")
        return value

    head = _parse_table(
        "head",
        table,
        {
            "motion": check_motion,
            "latency_s": lambda k, v: _check_float(k, v, 0.0, 2.0),
            "max_speed_rad_s": lambda k, v: _check_float(k, v, 0.0, 10.0, lo_open=True),
            "follow_gain_per_s": lambda k, v: _check_float(k, v, 0.0, 1000.0, lo_open=True),
            "pan_amplitude_rad": lambda k, v: _check_float(k, v, 0.0, math.pi),
            "pan_period_s": lambda k, v: _check_float(k, v, 0.0, 3600.0, lo_open=True),
            "tilt_amplitude_rad": lambda k, v: _check_float(k, v, 0.0, 0.5 * math.pi),
            "tilt_period_s": lambda k, v: _check_float(k, v, 0.0, 3600.0, lo_open=True),
            "pan_bias_rad": lambda k, v: _check_float(k, v, -math.pi, math.pi),
            "reading_stamp_error_s": lambda k, v: _check_float(k, v, -1.0, 1.0),
        },
        HeadConfig(),
    )
    if head["motion"] == "none":
        # A head key without a head would be silently ignored: say so instead.
        for key in table if isinstance(table, dict) else ():
            if key != "motion":
                raise ScenarioError(f"head.{key}", 'has no effect without a head (head.motion = "none")')
        return head
    if head["motion"] == "sinusoid":
        for joint in ("pan", "tilt"):
            amplitude, period = head[f"{joint}_amplitude_rad"], head[f"{joint}_period_s"]
            peak_rad_s = amplitude * 2.0 * math.pi / period
            if peak_rad_s > head["max_speed_rad_s"]:
                raise ScenarioError(
                    f"head.{joint}_amplitude_rad",
                    f"peak speed {peak_rad_s:.4g} rad/s (amplitude {amplitude} rad, period {period} s) "
                    f"exceeds head.max_speed_rad_s ({head['max_speed_rad_s']})",
                )
    # The reading a measurement needs must still be among the kept ones when it is converted.
    span_s = vision["latency_s"] - head["latency_s"] + head["reading_stamp_error_s"]
    kept_s = (HEAD_READINGS_KEPT - 2) * run["control_cycle_s"]
    if span_s > kept_s + 1e-12:
        raise ScenarioError(
            "head.latency_s",
            f"vision.latency_s - head.latency_s + head.reading_stamp_error_s must be at most "
            f"{HEAD_READINGS_KEPT - 2} control cycles ({kept_s:g} s: the arm keeps the last "
            f"{HEAD_READINGS_KEPT} head readings), got {span_s:g} s",
        )
    return head


def read_toml(
    path: str | os.PathLike[str], *, what: str = "scenario", error: type[ScenarioError] = ScenarioError
) -> tuple[dict[str, Any], str]:
    """A TOML file's decoded document and its text; ``error`` (a :class:`ScenarioError`) when it
    cannot be read or is not TOML."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise error("", f"cannot read {what} file {str(p)!r}: {e.strerror}") from e
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as e:
        raise error("", f"{p}: not valid TOML: {e}") from e


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read and validate a scenario TOML file; raise :class:`ScenarioError` naming the bad key."""
    data, _ = read_toml(path)
    return parse_scenario(data, name=Path(path).stem)


def scenario_tables(scenario: Scenario) -> dict[str, dict[str, Any]]:
    """The scenario as the tables of its file (tuples as lists): what :func:`parse_scenario` reads."""

    def plain(value: Any) -> Any:
        return [plain(v) for v in value] if isinstance(value, tuple | list) else value

    tables: list[tuple[str, Any]] = [
        ("run", scenario.run),
        ("vision", scenario.vision),
        ("human", scenario.human),
    ]
    # No [head] table without a head: the files of head-less scenarios stay as they were.
    if scenario.head.enabled:
        tables.append(("head", scenario.head))
    return {
        section: {f.name: plain(getattr(table, f.name)) for f in fields(table)} for section, table in tables
    }


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        # repr round-trips exactly, so a written scenario reproduces its run to the bit.
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {type(value).__name__}")


def dump_scenario(scenario: Scenario, *, header: str = "") -> str:
    """The scenario as a complete TOML file (every key written) that :func:`load_scenario` reads
    back to an equal scenario; ``header`` lines go first as comments."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    for section, table in scenario_tables(scenario).items():
        if lines:
            lines.append("")
        lines.append(f"[{section}]")
        lines += [f"{key} = {_toml_value(value)}" for key, value in table.items()]
    return "\n".join(lines) + "\n"


def shipped_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``lissom/sim/scenarios/``."""
    folder = resources.files("lissom.sim") / "scenarios"
    return sorted(f.name.removesuffix(".toml") for f in folder.iterdir() if f.name.endswith(".toml"))


def shipped_scenario(name: str) -> Scenario:
    """A shipped scenario by name (e.g. ``"nominal"``)."""
    folder = resources.files("lissom.sim") / "scenarios"
    entry = folder / f"{name}.toml"
    if not entry.is_file():
        raise ScenarioError("", f"no shipped scenario {name!r} (have: {', '.join(shipped_scenarios())})")
    return parse_scenario(tomllib.loads(entry.read_text(encoding="utf-8")), name=name)
