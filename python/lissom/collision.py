"""Collision monitoring: the arm, static obstacles and a person as capsules and boxes.

>>> import numpy as np
>>> from lissom import collision, robot
>>> world = collision.World(robot.lwr4())                   # base at the world origin
>>> world.add_box(center=[0.5, 0.0, 0.3], half_extents_m=[0.2, 0.3, 0.05])
0
>>> world.set_human(collision.HumanJoints.standing(0.9, 0.0))
>>> c = world.clearance(np.zeros(7))
>>> c.human.other, c.human.link                             # closest body part and arm link
('torso', 4)
>>> world.sweep_path(np.array([np.zeros(7), [0.0, -1.5, 0.0, 0.0, 0.0, 0.0, 0.0]])).is_clear
False

Distances are signed (negative: penetration depth) and come with the arm link and what it is
close to (a body part name, an obstacle index, or another link for self-collision).

The swept checks (:meth:`World.sweep_path`, :meth:`World.sweep_trajectory`) sample the motion
and bound how far each link can move between samples, refining where needed, so a clear
answer holds for every configuration in between, not only at the samples. A trajectory must
keep the arm's velocity and acceleration limits (lissom.otg trajectories do). The person may
move at up to ``Margins.human_speed_m_s``: the human margin grows with the elapsed time.

Frames: everything is in the world frame; the arm's base is at ``world_from_base`` (4x4).
Units: m, rad, s. Bad shapes or NaN raise :class:`lissom.InvalidInputError`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from lissom import _native
from lissom.robot import Arm

__all__ = [
    "BODY_PART_NAMES",
    "Clearance",
    "HumanJoints",
    "HumanRadii",
    "Margins",
    "Proximity",
    "SweepReport",
    "Violation",
    "World",
]

BODY_PART_NAMES: tuple[str, ...] = tuple(_native.BODY_PART_NAMES)
"""The body parts, in the order of :meth:`World.human_capsules`."""

_F64 = npt.NDArray[np.float64]


def _vec3(v: npt.ArrayLike) -> _F64:
    return np.asarray(v, dtype=np.float64).reshape(3)


@dataclass(frozen=True)
class HumanJoints:
    """Joint points of a person in the world frame [m], each (3,).

    Body capsules: head = head to neck, torso = neck to pelvis, upper arm = shoulder to elbow,
    forearm = elbow to wrist, hand = wrist to hand tip.
    """

    head: _F64
    neck: _F64
    pelvis: _F64
    shoulder_left: _F64
    shoulder_right: _F64
    elbow_left: _F64
    elbow_right: _F64
    wrist_left: _F64
    wrist_right: _F64
    hand_left: _F64
    hand_right: _F64

    @classmethod
    def standing(cls, x_m: float, y_m: float) -> HumanJoints:
        """A 1.75 m adult standing at ``(x_m, y_m)`` on the floor, facing +x, arms hanging."""

        def p(dx: float, dy: float, z: float) -> _F64:
            return np.array([x_m + dx, y_m + dy, z], dtype=np.float64)

        return cls(
            head=p(0.0, 0.0, 1.63),
            neck=p(0.0, 0.0, 1.45),
            pelvis=p(0.0, 0.0, 0.95),
            shoulder_left=p(0.0, 0.19, 1.42),
            shoulder_right=p(0.0, -0.19, 1.42),
            elbow_left=p(0.0, 0.21, 1.12),
            elbow_right=p(0.0, -0.21, 1.12),
            wrist_left=p(0.0, 0.22, 0.86),
            wrist_right=p(0.0, -0.22, 0.86),
            hand_left=p(0.0, 0.22, 0.68),
            hand_right=p(0.0, -0.22, 0.68),
        )

    def as_array(self) -> _F64:
        """(11, 3), rows in the order of the fields."""
        return np.array([_vec3(getattr(self, name)) for name in _native.HUMAN_JOINT_NAMES])


@dataclass(frozen=True)
class HumanRadii:
    """Capsule radii of the body parts [m] (defaults: adult, rounded up)."""

    head_m: float = _native.DEFAULT_HUMAN_RADII[0]
    torso_m: float = _native.DEFAULT_HUMAN_RADII[1]
    upper_arm_m: float = _native.DEFAULT_HUMAN_RADII[2]
    forearm_m: float = _native.DEFAULT_HUMAN_RADII[3]
    hand_m: float = _native.DEFAULT_HUMAN_RADII[4]

    def as_array(self) -> _F64:
        return np.array([self.head_m, self.torso_m, self.upper_arm_m, self.forearm_m, self.hand_m])


@dataclass(frozen=True)
class Margins:
    """Clearances a motion must keep.

    ``human_m`` from the person, ``obstacle_m`` from the static obstacles, ``self_m`` between
    the arm's own links (``None``: no self check) [m]; ``human_speed_m_s`` bounds how fast the
    person moves (trajectory checks only); ``max_bisections`` (0..12) how far an interval is
    refined before it is reported as a possible violation.
    """

    human_m: float = 0.05
    obstacle_m: float = 0.02
    self_m: float | None = None
    human_speed_m_s: float = 0.0
    max_bisections: int = 6


@dataclass(frozen=True)
class Proximity:
    """The closest pair between the arm and one kind of shape."""

    distance_m: float
    """Signed distance [m]; negative is the penetration depth."""
    link: int
    """Arm link (0 is the base)."""
    other_kind: str
    """``"human"``, ``"obstacle"`` or ``"link"``."""
    other: str | int
    """Body part name, obstacle index, or link index."""
    point_on_arm_in_world: _F64
    point_on_other_in_world: _F64

    @property
    def in_contact(self) -> bool:
        return self.distance_m <= 0.0


@dataclass(frozen=True)
class Clearance:
    """The arm's closest approach to the person, the obstacles and itself (None: nothing)."""

    human: Proximity | None
    obstacles: Proximity | None
    self_collision: Proximity | None

    @property
    def min_distance_m(self) -> float:
        """The smallest distance (inf when there is nothing to hit)."""
        found = [p.distance_m for p in (self.human, self.obstacles, self.self_collision) if p is not None]
        return min(found, default=float("inf"))

    @property
    def in_contact(self) -> bool:
        return self.min_distance_m <= 0.0


@dataclass(frozen=True)
class Violation:
    """Where the clearance first falls, or may fall, below its margin."""

    at: float
    """Time [s] (trajectory) or path parameter (row index + fraction) from which clearance is not proven."""
    certain: bool
    """True: a sampled configuration at ``at + interval`` violates. False: only the bound failed."""
    interval: float
    link: int
    other_kind: str
    other: str | int
    clearance_m: float
    required_m: float


@dataclass(frozen=True)
class SweepReport:
    """The result of a swept check."""

    first_violation: Violation | None
    min_slack_m: float
    """Smallest proven clearance above the margins [m] (negative with a violation)."""
    samples: int
    """Configurations evaluated."""

    @property
    def is_clear(self) -> bool:
        return self.first_violation is None


def _proximity(d: dict[str, Any] | None) -> Proximity | None:
    return None if d is None else Proximity(**d)


def _report(d: dict[str, Any]) -> SweepReport:
    v = d["first_violation"]
    return SweepReport(
        first_violation=None if v is None else Violation(**v),
        min_slack_m=d["min_slack_m"],
        samples=d["samples"],
    )


def _margin_kwargs(margins: Margins) -> dict[str, Any]:
    return {
        "human_margin_m": margins.human_m,
        "obstacle_margin_m": margins.obstacle_m,
        "self_margin_m": margins.self_m,
        "max_bisections": margins.max_bisections,
    }


@dataclass
class World:
    """The arm, static obstacles (boxes, capsules) and optionally a person."""

    arm: Arm
    world_from_base: npt.ArrayLike = field(default_factory=lambda: np.eye(4))

    def __post_init__(self) -> None:
        self._native = _native.CollisionWorld(
            self.arm._native, np.asarray(self.world_from_base, dtype=np.float64)
        )

    @property
    def dofs(self) -> int:
        return self._native.dofs

    @property
    def obstacle_count(self) -> int:
        return self._native.obstacle_count

    @property
    def self_collision_pairs(self) -> list[tuple[int, int]]:
        """Link pairs checked for self-collision (links at least two joints apart)."""
        return self._native.self_collision_pairs

    def add_box(
        self,
        *,
        half_extents_m: npt.ArrayLike,
        center: npt.ArrayLike | None = None,
        world_from_box: npt.ArrayLike | None = None,
    ) -> int:
        """Adds a box (axis-aligned at ``center``, or posed by ``world_from_box``); returns its index."""
        if (center is None) == (world_from_box is None):
            raise _native.InvalidInputError("add_box needs exactly one of center or world_from_box")
        if world_from_box is None:
            pose = np.eye(4)
            pose[:3, 3] = _vec3(center) if center is not None else 0.0
        else:
            pose = np.asarray(world_from_box, dtype=np.float64)
        return self._native.add_box(pose, np.asarray(half_extents_m, dtype=np.float64))

    def add_capsule(self, *, a_in_world: npt.ArrayLike, b_in_world: npt.ArrayLike, radius_m: float) -> int:
        """Adds a capsule (segment a-b, radius); returns its index."""
        return self._native.add_capsule(
            np.asarray(a_in_world, dtype=np.float64),
            np.asarray(b_in_world, dtype=np.float64),
            float(radius_m),
        )

    def clear_obstacles(self) -> None:
        self._native.clear_obstacles()

    def set_human(self, joints: HumanJoints | None, radii: HumanRadii | None = None) -> None:
        """Sets (or with None removes) the person; call it every cycle with the tracked joints."""
        if joints is None:
            self._native.clear_human()
            return
        self._native.set_human(joints.as_array(), (radii or HumanRadii()).as_array())

    def human_capsules(self) -> list[tuple[str, _F64, _F64, float]]:
        """The person's capsules: (part, a, b, radius_m); empty without a person."""
        return self._native.human_capsules()

    def clearance(self, q: npt.ArrayLike, *, check_self: bool = False) -> Clearance:
        """Distances of the arm at ``q`` to the person, the obstacles and (optionally) itself."""
        d = self._native.clearance(np.asarray(q, dtype=np.float64), check_self=check_self)
        return Clearance(
            human=_proximity(d["human"]),
            obstacles=_proximity(d["obstacles"]),
            self_collision=_proximity(d["self_collision"]),
        )

    def sweep_path(self, configurations: npt.ArrayLike, *, margins: Margins | None = None) -> SweepReport:
        """Swept check of waypoints (n, dofs) joined by straight joint-space lines."""
        m = margins or Margins()
        return _report(
            self._native.sweep_path(np.asarray(configurations, dtype=np.float64), **_margin_kwargs(m))
        )

    def sweep_trajectory(
        self,
        trajectory: Callable[[float], npt.ArrayLike],
        *,
        t_start_s: float,
        horizon_s: float,
        step_s: float,
        margins: Margins | None = None,
    ) -> SweepReport:
        """Swept check of ``trajectory(t) -> q`` over ``[t_start_s, t_start_s + horizon_s]``."""
        m = margins or Margins()

        def sample(t: float) -> _F64:
            return np.asarray(trajectory(t), dtype=np.float64)

        return _report(
            self._native.sweep_trajectory(
                sample, t_start_s, horizon_s, step_s, human_speed_m_s=m.human_speed_m_s, **_margin_kwargs(m)
            )
        )
