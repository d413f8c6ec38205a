"""Jerk-limited trajectories on a full tool pose toward a moving target pose.

>>> import numpy as np
>>> from lissom import cartesian
>>> limits = cartesian.Limits(max_linear_velocity_m_s=0.5, max_linear_acceleration_m_s2=2.0,
...                           max_linear_jerk_m_s3=20.0, max_angular_velocity_rad_s=1.5,
...                           max_angular_acceleration_rad_s2=4.0, max_angular_jerk_rad_s3=40.0)
>>> generator = cartesian.Generator(limits=limits)
>>> current = cartesian.State.at_rest(np.eye(4))
>>> target = cartesian.State(base_from_tool=np.eye(4), twist_in_base=[0.1, 0, 0, 0, 0, 0.2])
>>> update = generator.update(current=current, target=target, cycle_s=0.01)
>>> current = update.state          # pass it back as `current` next cycle

Poses are 4x4 ``base_from_tool`` matrices; twists ``[v (m/s); w (rad/s)]`` and accelerations
``[dv/dt; dw/dt]`` are numpy (6,) of the tool origin in the base frame. A target may move (give
its twist and acceleration): it is planned relative to the target's predicted motion, so the
tool meets a target at constant velocity with zero lag instead of stopping and going like a
servo that treats the target as at rest each cycle. The linear and angular limits are
Euclidean norms, held by every commanded state and between cycles (``Generator.sample``).

Bad input raises :class:`lissom.InvalidInputError` naming the field (``err.field``); a valid
problem the OTG cannot plan raises :class:`lissom.PlanningError`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from lissom import _native

__all__ = ["Generator", "Limits", "State", "Trajectory", "Update", "plan"]

_F64 = npt.NDArray[np.float64]


def _zeros6() -> _F64:
    return np.zeros(6)


@dataclass(frozen=True)
class Limits:
    """Euclidean-norm limits of the tool (all finite and > 0)."""

    max_linear_velocity_m_s: float
    max_linear_acceleration_m_s2: float
    max_linear_jerk_m_s3: float
    max_angular_velocity_rad_s: float
    max_angular_acceleration_rad_s2: float
    max_angular_jerk_rad_s3: float

    def as_kwargs(self) -> dict[str, float]:
        return {
            "max_linear_velocity_m_s": float(self.max_linear_velocity_m_s),
            "max_linear_acceleration_m_s2": float(self.max_linear_acceleration_m_s2),
            "max_linear_jerk_m_s3": float(self.max_linear_jerk_m_s3),
            "max_angular_velocity_rad_s": float(self.max_angular_velocity_rad_s),
            "max_angular_acceleration_rad_s2": float(self.max_angular_acceleration_rad_s2),
            "max_angular_jerk_rad_s3": float(self.max_angular_jerk_rad_s3),
        }


@dataclass(frozen=True)
class State:
    """Pose (4, 4), twist (6,) and acceleration (6,) of the tool or the target, base frame.

    Arrays are converted to float64 as given; shapes and values are checked by the generator
    (errors name ``current.twist_in_base`` etc.).
    """

    base_from_tool: _F64
    twist_in_base: _F64 = field(default_factory=_zeros6)
    acceleration_in_base: _F64 = field(default_factory=_zeros6)

    def __post_init__(self) -> None:
        for name in ("base_from_tool", "twist_in_base", "acceleration_in_base"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=np.float64))

    @classmethod
    def at_rest(cls, base_from_tool: npt.ArrayLike) -> State:
        return cls(base_from_tool=np.asarray(base_from_tool, dtype=np.float64))

    def _kwargs(self, prefix: str) -> dict[str, _F64]:
        return {
            f"{prefix}_base_from_tool": self.base_from_tool,
            f"{prefix}_twist_in_base": self.twist_in_base,
            f"{prefix}_acceleration_in_base": self.acceleration_in_base,
        }


def _state(parts: tuple[_F64, _F64, _F64]) -> State:
    pose, twist, acceleration = parts
    return State(base_from_tool=pose, twist_in_base=twist, acceleration_in_base=acceleration)


@dataclass(frozen=True)
class Update:
    """What one :meth:`Generator.update` produced."""

    state: State
    """The state to command this cycle (pass it back as ``current`` next cycle)."""
    duration_s: float
    """Time from the start of this cycle until the tool meets the target's motion."""
    finished: bool
    """Whether the tool has met the target's motion by the end of this cycle."""
    target_limited: bool
    """Whether the target's velocity or acceleration was clipped to fit the limits this cycle."""


class Trajectory:
    """An offline Cartesian trajectory (from :func:`plan`)."""

    __slots__ = ("_inner",)

    def __init__(self, inner: _native.CartesianTrajectory) -> None:
        self._inner = inner

    @property
    def duration_s(self) -> float:
        """Time at which the tool meets the target's predicted motion [s]."""
        return self._inner.duration_s

    def at(self, t_s: float) -> State:
        """The state ``t_s`` after the start (clamped to >= 0)."""
        return _state(self._inner.at(float(t_s)))


class Generator:
    """Online Cartesian trajectory generator: call :meth:`update` once per control cycle."""

    __slots__ = ("_inner", "_limits")

    def __init__(self, *, limits: Limits) -> None:
        self._limits = limits
        self._inner = _native.CartesianGenerator(**limits.as_kwargs())

    @property
    def limits(self) -> Limits:
        return self._limits

    def update(self, *, current: State, target: State, cycle_s: float) -> Update:
        """Plan from ``current`` toward ``target`` (same instant) and step ``cycle_s``."""
        pose, twist, acceleration, duration_s, finished, limited = self._inner.update(
            **current._kwargs("current"), **target._kwargs("target"), cycle_s=float(cycle_s)
        )
        return Update(
            state=State(base_from_tool=pose, twist_in_base=twist, acceleration_in_base=acceleration),
            duration_s=duration_s,
            finished=finished,
            target_limited=limited,
        )

    def sample(self, t_s: float) -> State:
        """The last plan ``t_s`` after the last ``current`` (for checks between cycles)."""
        return _state(self._inner.sample(float(t_s)))

    def reset(self) -> None:
        """Forget the way chosen around a half turn (e.g. for a new task)."""
        self._inner.reset()


def plan(*, current: State, target: State, limits: Limits) -> Trajectory:
    """An offline trajectory from ``current`` to ``target`` (which may be moving).

    A target moving or accelerating faster than the limits raises
    :class:`lissom.InvalidInputError` (field ``target.twist_in_base[linear]`` etc.).
    """
    return Trajectory(
        _native.cartesian_plan(**current._kwargs("current"), **target._kwargs("target"), **limits.as_kwargs())
    )
