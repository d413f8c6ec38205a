"""Joint-space motion planning around obstacles and a person, and jerk-limited timing.

>>> import numpy as np
>>> from lissom import collision, planner, robot
>>> world = collision.World(robot.lwr4())
>>> world.add_box(center=[0.5, 0.0, 0.57], half_extents_m=[0.08, 0.15, 0.1])
0
>>> start = np.array([-1.2, -0.9, 0.0, 0.6, 0.0, -0.5, 0.0])
>>> goal = np.array([1.2, -0.9, 0.0, 0.6, 0.0, -0.5, 0.0])
>>> path = planner.plan_path(world, start, goal, seed=1)     # (n, 7) waypoints
>>> traj = planner.time_parameterize(world, path)             # jerk-limited, through them
>>> q, qd, qdd = traj.sample(np.linspace(0.0, traj.duration_s, 100))

:func:`plan_path` runs RRT-Connect with shortcutting in joint space. Every edge is proven clear
by the swept check (not only sampled), so every point of the returned path keeps the margins
and the joint limits. The seed makes it reproducible; the budget is an iteration count.

:func:`time_parameterize` makes one lissom.otg segment per path segment, continuous in
position, velocity and acceleration. ``timing="pass_through"`` passes interior waypoints with a
velocity along the path where the bent segment is proven clear (else it stops there);
``"stop_at_each"`` rests at every waypoint and follows the straight segments exactly.

Errors: :class:`StartInCollisionError`, :class:`GoalInCollisionError` (attribute
``violation``) and :class:`NoPathFoundError` (``iterations``, ``nodes``), all
:class:`PathPlanningError`; bad numbers and configurations outside the joint limits raise
:class:`lissom.InvalidInputError`.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import numpy.typing as npt

from lissom import _native
from lissom._native import GoalInCollisionError, NoPathFoundError, PathPlanningError, StartInCollisionError
from lissom.collision import Margins, World

__all__ = [
    "GoalInCollisionError",
    "JointTrajectory",
    "NoPathFoundError",
    "PathPlanningError",
    "StartInCollisionError",
    "plan_path",
    "time_parameterize",
]

_F64 = npt.NDArray[np.float64]


def plan_path(
    world: World,
    start: npt.ArrayLike,
    goal: npt.ArrayLike,
    *,
    seed: int,
    max_iterations: int = 5000,
    step_rad: float = 0.3,
    shortcut_iterations: int = 200,
    margins: Margins | None = None,
) -> _F64:
    """Waypoints (n, dofs) from ``start`` to ``goal`` (first and last rows exactly those)."""
    m = margins or Margins()
    return _native.plan_path(
        world._native,
        np.asarray(start, dtype=np.float64),
        np.asarray(goal, dtype=np.float64),
        seed=seed,
        max_iterations=max_iterations,
        step_rad=step_rad,
        shortcut_iterations=shortcut_iterations,
        human_margin_m=m.human_m,
        obstacle_margin_m=m.obstacle_m,
        self_margin_m=m.self_m,
        max_bisections=m.max_bisections,
    )


class JointTrajectory:
    """A jerk-limited trajectory through waypoints."""

    def __init__(self, native: _native.WaypointTrajectory) -> None:
        self._native = native

    def __repr__(self) -> str:
        return repr(self._native)

    @property
    def duration_s(self) -> float:
        return self._native.duration_s

    @property
    def dofs(self) -> int:
        return self._native.dofs

    @property
    def waypoint_times_s(self) -> _F64:
        """When each waypoint is passed [s], (n,)."""
        return self._native.waypoint_times_s

    @property
    def waypoint_velocities(self) -> _F64:
        """Velocity at each waypoint [rad/s], (n, dofs); zero rows are stops."""
        return self._native.waypoint_velocities

    @property
    def stops(self) -> int:
        """Waypoints where the trajectory is at rest (both ends included)."""
        return self._native.stops

    def sample(self, t_s: npt.ArrayLike) -> tuple[_F64, _F64, _F64]:
        """Positions, velocities, accelerations at the times ``t_s``: three (m, dofs)."""
        return self._native.sample(np.atleast_1d(np.asarray(t_s, dtype=np.float64)))


def time_parameterize(
    world: World,
    path: npt.ArrayLike,
    *,
    timing: Literal["pass_through", "stop_at_each"] = "pass_through",
    speed_scale: float = 1.0,
    check_step_s: float = 0.05,
    margins: Margins | None = None,
) -> JointTrajectory:
    """One trajectory through every waypoint of ``path`` (n, dofs), at rest at both ends.

    ``speed_scale`` in (0, 1] scales the velocity limits (accelerations by its square, jerks by
    its cube); ``margins`` are those pass-through segments must keep (use the planner's).
    """
    if timing not in ("pass_through", "stop_at_each"):
        raise _native.InvalidInputError(f"timing must be 'pass_through' or 'stop_at_each', got {timing!r}")
    m = margins or Margins()
    native = _native.time_parameterize(
        world._native,
        np.asarray(path, dtype=np.float64),
        pass_through=timing == "pass_through",
        speed_scale=speed_scale,
        check_step_s=check_step_s,
        human_margin_m=m.human_m,
        obstacle_margin_m=m.obstacle_m,
        self_margin_m=m.self_m,
        max_bisections=m.max_bisections,
    )
    return JointTrajectory(native)
