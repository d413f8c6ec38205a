"""Distributions of hand-over scenarios: a TOML file that says, for any scenario key, a range, a
set of choices or a fixed value, and a sampler in which scenario ``i`` of seed ``S`` depends on
``(S, i)`` alone.

The file has the scenario file's tables (``[run]``, ``[vision]``, ``[human]``, ``[head]``) and
keys (see ``docs/scenarios.md``); a key left out keeps the scenario default. A draw whose
``head.motion`` is ``"none"`` has no head, and its other ``[head]`` draws are left out. Each value is one of:

* a plain value: fixed (``occlusion = true``);
* ``{ range = [lo, hi] }``: uniform in ``[lo, hi]`` (whole numbers when both ends are integers);
* ``{ choices = [a, b, ...] }``, optionally with ``weights = [...]``: one of them;
* for a point (``hand_start``, ``camera_position``): a list of three such values, one per axis;
* for a list of windows (``dropouts``, ``distractions``, ``intrusions``):
  ``{ count = [lo, hi], length_s = [lo, hi], start_s = [lo, hi] }``: that many windows, each
  starting uniformly in ``start_s`` and lasting uniformly in ``length_s``, sorted, with a window
  that would overlap the one before moved to start ``WINDOW_GAP_S`` after it ends.

Errors are :class:`DistributionError` (a :class:`ScenarioError`, so a ``ValueError``) naming
the dotted key, e.g. ``human.hand_speed_m_s.range``. Every range end and choice is checked by
the scenario's own validation, so a distribution cannot draw a value the scenario refuses;
the two cross-key rules (the hand's height and its distance from the robot's axis) are met
by drawing again, at most ``MAX_REDRAWS`` times, from the same generator.

The default distribution ships as ``lissom/sim/distributions/default.toml``.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from lissom.sim.scenario import (
    HeadConfig,
    HumanConfig,
    RunConfig,
    Scenario,
    ScenarioError,
    VisionConfig,
    parse_scenario,
    read_toml,
    scenario_tables,
)

__all__ = [
    "Distribution",
    "DistributionError",
    "load_distribution",
    "parse_distribution",
    "shipped_distribution",
]

WINDOW_GAP_S = 0.1
MAX_REDRAWS = 100

_TABLES: dict[str, Any] = {
    "run": RunConfig(),
    "vision": VisionConfig(),
    "human": HumanConfig(),
    "head": HeadConfig(),
}
_POINT_KEYS = {"vision.camera_position", "human.hand_start"}
_WINDOW_KEYS = {"vision.dropouts", "human.distractions", "human.intrusions"}


class DistributionError(ScenarioError):
    """A distribution file is malformed; ``key`` is the dotted key at fault."""


# A sampler draws one value from the generator; the whole distribution is a tuple of them in a
# fixed order (the scenario's field order), so the draw sequence never depends on dict order.
@dataclass(frozen=True)
class _Fixed:
    value: Any

    def draw(self, rng: np.random.Generator) -> Any:
        return self.value


@dataclass(frozen=True)
class _Range:
    lo: float
    hi: float
    integer: bool

    def draw(self, rng: np.random.Generator) -> Any:
        if self.integer:
            return int(rng.integers(int(self.lo), int(self.hi), endpoint=True))
        return float(rng.uniform(self.lo, self.hi))


@dataclass(frozen=True)
class _Choices:
    values: tuple[Any, ...]
    weights: tuple[float, ...] | None

    def draw(self, rng: np.random.Generator) -> Any:
        p = None if self.weights is None else np.asarray(self.weights) / sum(self.weights)
        return self.values[int(rng.choice(len(self.values), p=p))]


@dataclass(frozen=True)
class _Point:
    axes: tuple[Any, Any, Any]

    def draw(self, rng: np.random.Generator) -> Any:
        return [float(a.draw(rng)) for a in self.axes]


@dataclass(frozen=True)
class _Windows:
    count: _Range
    length_s: _Range
    start_s: _Range

    def draw(self, rng: np.random.Generator) -> Any:
        n = self.count.draw(rng)
        drawn = sorted((self.start_s.draw(rng), self.length_s.draw(rng)) for _ in range(n))
        windows: list[list[float]] = []
        for start, length in drawn:
            if windows and start < windows[-1][1] + WINDOW_GAP_S:
                start = windows[-1][1] + WINDOW_GAP_S
            windows.append([start, start + length])
        return windows


def _number(key: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise DistributionError(key, f"must be a finite number, got {value!r}")
    return value


def _range(key: str, value: object) -> _Range:
    if not isinstance(value, list) or len(value) != 2:
        raise DistributionError(key, f"must be [lo, hi], got {value!r}")
    lo, hi = _number(f"{key}[0]", value[0]), _number(f"{key}[1]", value[1])
    if hi < lo:
        raise DistributionError(key, f"hi {hi} must not be below lo {lo}")
    return _Range(float(lo), float(hi), isinstance(lo, int) and isinstance(hi, int))


def _value_spec(key: str, value: object) -> Any:
    """A fixed value, a range or choices."""
    if not isinstance(value, dict):
        return _Fixed(value)
    kinds = set(value) & {"range", "choices"}
    if len(kinds) != 1:
        raise DistributionError(
            key, f"must be a value, {{ range = [lo, hi] }} or {{ choices = [...] }}, got {value!r}"
        )
    if "range" in value:
        extra = set(value) - {"range"}
        if extra:
            raise DistributionError(f"{key}.{sorted(extra)[0]}", "unknown key beside range")
        return _range(f"{key}.range", value["range"])
    extra = set(value) - {"choices", "weights"}
    if extra:
        raise DistributionError(f"{key}.{sorted(extra)[0]}", "unknown key beside choices (known: weights)")
    choices = value["choices"]
    if not isinstance(choices, list) or not choices:
        raise DistributionError(f"{key}.choices", f"must be a non-empty list, got {choices!r}")
    weights = value.get("weights")
    if weights is not None:
        if not isinstance(weights, list) or len(weights) != len(choices):
            raise DistributionError(f"{key}.weights", f"must be {len(choices)} numbers, got {weights!r}")
        for i, w in enumerate(weights):
            if _number(f"{key}.weights[{i}]", w) < 0:
                raise DistributionError(f"{key}.weights[{i}]", f"must be >= 0, got {w!r}")
        if sum(weights) <= 0:
            raise DistributionError(f"{key}.weights", "must not all be zero")
        weights = tuple(float(w) for w in weights)
    return _Choices(tuple(choices), weights)


def _spec(key: str, value: object) -> Any:
    if key in _WINDOW_KEYS and isinstance(value, dict):
        known = {"count", "length_s", "start_s"}
        for k in value:
            if k not in known:
                raise DistributionError(f"{key}.{k}", f"unknown key (known: {', '.join(sorted(known))})")
        missing = known - set(value)
        if missing:
            raise DistributionError(f"{key}.{sorted(missing)[0]}", "missing")
        count = _range(f"{key}.count", value["count"])
        if not count.integer or count.lo < 0:
            raise DistributionError(f"{key}.count", f"must be two integers >= 0, got {value['count']!r}")
        length = _range(f"{key}.length_s", value["length_s"])
        if length.lo <= 0:
            raise DistributionError(f"{key}.length_s", f"must be above 0, got {value['length_s']!r}")
        start = _range(f"{key}.start_s", value["start_s"])
        if start.lo < 0:
            raise DistributionError(f"{key}.start_s", f"must be >= 0, got {value['start_s']!r}")
        return _Windows(count, length, start)
    if key in _POINT_KEYS and isinstance(value, list) and any(isinstance(v, dict) for v in value):
        if len(value) != 3:
            raise DistributionError(key, f"must be 3 values [x, y, z], got {value!r}")
        axes = tuple(_value_spec(f"{key}[{i}]", v) for i, v in enumerate(value))
        return _Point((axes[0], axes[1], axes[2]))
    return _value_spec(key, value)


def _ends(spec: Any) -> list[Any]:
    """Values that stand for the whole spec in validation: its extremes and choices."""
    if isinstance(spec, _Fixed):
        return [spec.value]
    if isinstance(spec, _Range):
        return [int(spec.lo), int(spec.hi)] if spec.integer else [spec.lo, spec.hi]
    if isinstance(spec, _Choices):
        return list(spec.values)
    if isinstance(spec, _Point):
        per_axis = [_ends(a) for a in spec.axes]
        return [[axis[0] for axis in per_axis], [axis[-1] for axis in per_axis]]
    if isinstance(spec, _Windows):
        lo, hi = spec.start_s, spec.length_s
        return [[[lo.lo, lo.lo + hi.lo]], [[lo.hi, lo.hi + hi.hi]]]
    raise TypeError(type(spec).__name__)


# Rules that relate several keys (the hand's height and its distance from the robot's axis, a
# head's peak speed and the age of its readings): an extreme may break them where most draws do
# not, so they are met by drawing again.
_CROSS_KEY_RULES = (
    "human.hand_start: ",
    "human.hand_start[2]: the hand's height",
    "head.pan_amplitude_rad: peak speed",
    "head.tilt_amplitude_rad: peak speed",
    "head.latency_s: vision.latency_s - head.latency_s",
)


def _check_by_scenario(key: str, spec: Any) -> None:
    """Every extreme of ``spec`` must pass the scenario's own check of ``key``."""
    section, name = key.split(".")
    for value in _ends(spec):
        table = {name: value}
        if section == "head" and name != "motion":
            table["motion"] = "sinusoid"  # a head key is checked on a head
        try:
            parse_scenario({section: table})
        except ScenarioError as e:
            if str(e).startswith(_CROSS_KEY_RULES):
                continue
            raise DistributionError(key, f"draws a value the scenario refuses: {e}") from None


@dataclass(frozen=True)
class Distribution:
    """A parsed distribution: ``draw(seed, index)`` is scenario ``index`` of the campaign ``seed``.

    ``source`` is the file's text (kept in the campaign's output so a campaign can be rerun)."""

    name: str
    samplers: tuple[tuple[str, Any], ...]
    source: str

    def draw(self, seed: int, index: int) -> Scenario:
        """Scenario ``index`` (>= 0) of campaign ``seed``: a function of ``(seed, index)`` alone.
        ``run.seed`` is drawn too unless the distribution fixes it."""
        rng = np.random.default_rng(np.random.SeedSequence([seed, index]))
        sampled = {key for key, _ in self.samplers}
        for _ in range(MAX_REDRAWS):
            tables: dict[str, dict[str, Any]] = {"run": {}, "vision": {}, "human": {}, "head": {}}
            for key, sampler in self.samplers:
                section, name = key.split(".")
                tables[section][name] = sampler.draw(rng)
            if tables["head"].get("motion", "none") == "none":
                tables["head"] = {}
            if "run.seed" not in sampled:
                tables["run"]["seed"] = int(rng.integers(0, 2**31 - 1))
            try:
                scenario = parse_scenario(tables, name=f"{self.name}-{seed}-{index}")
            except ScenarioError:
                continue
            if person_clear_of_arm_at_rest(scenario):
                return scenario
        raise DistributionError("", f"no valid scenario in {MAX_REDRAWS} draws (seed {seed}, index {index})")


# A drawn person must start at least this far from the arm at rest [m]: a person does not stand
# with a hand inside a robot, and such a draw starts with a contact no controller can avoid.
START_CLEARANCE_M = 0.05


def person_clear_of_arm_at_rest(scenario: Scenario) -> bool:
    """Whether the person at ``t = 0`` keeps ``START_CLEARANCE_M`` from the arm in its home pose."""
    from lissom import robot
    from lissom.sim.drivers import DriverConfig
    from lissom.sim.geometry import RobotCapsules, capsule_distances
    from lissom.sim.person import Person
    from lissom.sim.scene import ARM_MOUNT_HEIGHT_M, TCP_FROM_FLANGE_M

    state = Person(scenario.human, scenario.run.seed).state(0.0)
    a0, a1, radius = RobotCapsules(robot.lwr4(), TCP_FROM_FLANGE_M).at(np.array(DriverConfig().home_q))
    up = np.array([0.0, 0.0, ARM_MOUNT_HEIGHT_M])
    pa = np.array([c.a for c in state.capsules]) - up
    pb = np.array([c.b for c in state.capsules]) - up
    pr = np.array([c.radius_m for c in state.capsules])
    d = capsule_distances(a0[:, None], a1[:, None], radius[:, None], pa[None], pb[None], pr[None])
    return bool(d.min() >= START_CLEARANCE_M)


def parse_distribution(data: dict[str, Any], *, name: str = "distribution", source: str = "") -> Distribution:
    """Validate a decoded distribution TOML document."""
    for section, table in data.items():
        if section not in _TABLES:
            raise DistributionError(section, f"unknown table (known: {', '.join(_TABLES)})")
        if not isinstance(table, dict):
            raise DistributionError(section, f"must be a table, got {type(table).__name__}")
        known = [f.name for f in fields(_TABLES[section])]
        for key in table:
            if key not in known:
                raise DistributionError(
                    f"{section}.{key}", f"unknown key (known keys of [{section}]: {', '.join(known)})"
                )
    head = data.get("head", {})
    motion = head.get("motion", "none")
    if any(key != "motion" for key in head) and motion == "none":
        other = sorted(key for key in head if key != "motion")[0]
        raise DistributionError(f"head.{other}", "has no effect unless head.motion draws a head")
    samplers: list[tuple[str, Any]] = []
    # The scenario's field order, not the file's: the same draws however the file is arranged.
    for section, defaults in _TABLES.items():
        for f in fields(defaults):
            if f.name in data.get(section, {}):
                key = f"{section}.{f.name}"
                spec = _spec(key, data[section][f.name])
                _check_by_scenario(key, spec)
                samplers.append((key, spec))
    return Distribution(name=name, samplers=tuple(samplers), source=source)


def load_distribution(path: str | os.PathLike[str]) -> Distribution:
    """Read and validate a distribution file; :class:`DistributionError` names the bad key."""
    data, text = read_toml(path, what="distribution", error=DistributionError)
    return parse_distribution(data, name=Path(path).stem, source=text)


def shipped_distribution(name: str = "default") -> Distribution:
    """A distribution shipped in ``lissom/sim/distributions/`` (``"default"``)."""
    entry = resources.files("lissom.sim") / "distributions" / f"{name}.toml"
    if not entry.is_file():
        raise DistributionError("", f"no shipped distribution {name!r}")
    text = entry.read_text(encoding="utf-8")
    return parse_distribution(tomllib.loads(text), name=name, source=text)


def scenario_values(scenario: Scenario) -> dict[str, Any]:
    """The scenario's keys as one flat ``{"human.hand_motion": ...}`` dict (for tables and plots)."""
    return {f"{s}.{k}": v for s, table in scenario_tables(scenario).items() for k, v in table.items()}
