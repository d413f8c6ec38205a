"""Time-optimal, jerk-limited online trajectory generation (OTG).

Plan one trajectory::

    from lissom import otg

    problem = otg.Problem(
        current_position=[0.0, 0.0], target_position=[1.0, -0.5],
        max_velocity=[1.0, 1.0], max_acceleration=[2.0, 2.0], max_jerk=[10.0, 10.0],
    )
    trajectory = otg.plan(problem)
    p, v, a = trajectory.at(0.5 * trajectory.duration_s)

Pass through intermediate waypoints without stopping (``waypoints`` of shape ``(k, dofs)``,
``k <= 16``; the trajectory has the same interface, plus ``waypoint_times_s``)::

    problem.waypoints = [[0.5, -0.1]]
    trajectory = otg.plan(problem)

Run it in a control loop::

    generator = otg.Generator(dofs=2, cycle_s=0.01)
    while (result := generator.update(problem)).code == otg.ResultCode.WORKING:
        result.pass_to_input(problem)     # or send result.new_position to the robot

Units are SI (s, rad or m and their derivatives); every time is in seconds and says so in its
name (``cycle_s``, ``duration_s``). Arrays are numpy float64 of shape ``(dofs,)``, or
``(n, dofs)`` for many samples or problems. Bad input raises :class:`lissom.InvalidInputError`
(a ``ValueError``) naming the field, DoF and value; :class:`lissom.PlanningError` means no
trajectory was found for a valid problem.

The classes :class:`Problem`, :class:`Trajectory`, :class:`Generator` and
:class:`UpdateResult` and the function :func:`plan` are the native ones (see ``_native.pyi``
for their signatures): wrapping them in Python would add call overhead to the control loop.
"""

from __future__ import annotations

import enum
from typing import Literal, overload

import numpy as np
import numpy.typing as npt

from lissom import _native
from lissom._native import MAX_DOFS, Generator, Problem, Trajectory, UpdateResult, plan

__all__ = [
    "MAX_DOFS",
    "ControlInterface",
    "DurationDiscretization",
    "Generator",
    "Problem",
    "ResultCode",
    "Synchronization",
    "Trajectory",
    "UpdateResult",
    "plan",
    "plan_batch",
    "validate",
]

ControlInterface = Literal["position", "velocity"]
"""``"position"``: reach a target position, velocity and acceleration.
``"velocity"``: reach a target velocity and acceleration; the position is free."""

Synchronization = Literal["time", "time_if_necessary", "phase", "none"]
"""How the DoFs' end times relate: all together (``"time"``); together except DoFs whose
target is at rest (``"time_if_necessary"``); together on a straight line in joint space where
the motion allows it, else like ``"time"`` (``"phase"``); each on its own (``"none"``)."""

DurationDiscretization = Literal["continuous", "discrete"]
"""Any duration, or a whole number of ``cycle_s``."""


class ResultCode(enum.IntEnum):
    """Result of :meth:`Generator.update` and the codes of :func:`plan_batch`.

    Negative values are errors; they equal Ruckig's ``Result`` values where both have one.
    """

    WORKING = 0
    """The trajectory is being followed."""
    FINISHED = 1
    """The target state has been reached."""
    INVALID_INPUT = -100
    """The input is invalid (:func:`validate` names the problem)."""
    DURATION = -101
    """The trajectory would be longer than the supported maximum."""
    POSITION_LIMIT_UNAVOIDABLE = -102
    """A position limit cannot be avoided (moving too fast towards it, or already outside). The
    new state is still valid: it follows a trajectory that brakes as hard as the limits allow,
    returns inside and goes to the target; the code is reported until it is back inside.
    :func:`plan` raises :class:`lissom.PlanningError` with that trajectory as ``.trajectory``."""
    ZERO_LIMITS = -104
    """Zero limits leave a DoF a single feasible duration that the others cannot match."""
    EXTREMAL_PROFILE = -110
    """No time-optimal profile was found for some DoF (a solver bug: please report the input)."""
    SYNCHRONIZATION = -111
    """No common duration was found (a solver bug: please report the input)."""
    POSITION_LIMITS = -112
    """No trajectory within the position limits was found (a gap of the method, see
    ``crates/otg/src/position_limits.rs``)."""


def validate(problem: Problem) -> None:
    """Check ``problem``; raise :class:`lissom.InvalidInputError` naming the field, DoF and value.

    Current states outside the limits are allowed (the trajectory brakes first); targets must
    lie inside them, and inside the position limits in a state that can be reached and left
    without crossing them.
    """
    problem.validate()


_Durations = npt.NDArray[np.float64]
_Codes = npt.NDArray[np.int32]


@overload
def plan_batch(
    *,
    current_position: npt.ArrayLike,
    current_velocity: npt.ArrayLike | None = None,
    current_acceleration: npt.ArrayLike | None = None,
    target_position: npt.ArrayLike | None = None,
    target_velocity: npt.ArrayLike | None = None,
    target_acceleration: npt.ArrayLike | None = None,
    max_velocity: npt.ArrayLike | None = None,
    max_acceleration: npt.ArrayLike,
    max_jerk: npt.ArrayLike,
    min_velocity: npt.ArrayLike | None = None,
    min_acceleration: npt.ArrayLike | None = None,
    enabled: npt.ArrayLike | None = None,
    control_interface: ControlInterface = "position",
    synchronization: Synchronization = "time",
    duration_discretization: DurationDiscretization = "continuous",
    cycle_s: float | None = None,
    minimum_duration_s: float | npt.ArrayLike | None = None,
    threads: int = 1,
    trajectories: Literal[False] = False,
    min_position: npt.ArrayLike | None = None,
    max_position: npt.ArrayLike | None = None,
    waypoints: npt.ArrayLike | None = None,
) -> tuple[_Durations, _Codes]: ...


@overload
def plan_batch(
    *,
    current_position: npt.ArrayLike,
    current_velocity: npt.ArrayLike | None = None,
    current_acceleration: npt.ArrayLike | None = None,
    target_position: npt.ArrayLike | None = None,
    target_velocity: npt.ArrayLike | None = None,
    target_acceleration: npt.ArrayLike | None = None,
    max_velocity: npt.ArrayLike | None = None,
    max_acceleration: npt.ArrayLike,
    max_jerk: npt.ArrayLike,
    min_velocity: npt.ArrayLike | None = None,
    min_acceleration: npt.ArrayLike | None = None,
    enabled: npt.ArrayLike | None = None,
    control_interface: ControlInterface = "position",
    synchronization: Synchronization = "time",
    duration_discretization: DurationDiscretization = "continuous",
    cycle_s: float | None = None,
    minimum_duration_s: float | npt.ArrayLike | None = None,
    threads: int = 1,
    trajectories: Literal[True],
    min_position: npt.ArrayLike | None = None,
    max_position: npt.ArrayLike | None = None,
    waypoints: npt.ArrayLike | None = None,
) -> tuple[_Durations, _Codes, list[Trajectory | None]]: ...


def plan_batch(
    *,
    current_position: npt.ArrayLike,
    current_velocity: npt.ArrayLike | None = None,
    current_acceleration: npt.ArrayLike | None = None,
    target_position: npt.ArrayLike | None = None,
    target_velocity: npt.ArrayLike | None = None,
    target_acceleration: npt.ArrayLike | None = None,
    max_velocity: npt.ArrayLike | None = None,
    max_acceleration: npt.ArrayLike,
    max_jerk: npt.ArrayLike,
    min_velocity: npt.ArrayLike | None = None,
    min_acceleration: npt.ArrayLike | None = None,
    enabled: npt.ArrayLike | None = None,
    control_interface: ControlInterface = "position",
    synchronization: Synchronization = "time",
    duration_discretization: DurationDiscretization = "continuous",
    cycle_s: float | None = None,
    minimum_duration_s: float | npt.ArrayLike | None = None,
    threads: int = 1,
    trajectories: bool = False,
    min_position: npt.ArrayLike | None = None,
    max_position: npt.ArrayLike | None = None,
    waypoints: npt.ArrayLike | None = None,
) -> tuple[_Durations, _Codes] | tuple[_Durations, _Codes, list[Trajectory | None]]:
    """Plan ``n`` problems in one native call and return only their durations.

    Per-DoF fields have shape ``(n, dofs)``, or ``(dofs,)`` to share one row between all
    problems (typical for limits); ``current_position`` must be ``(n, dofs)``.
    ``minimum_duration_s`` is a number or an ``(n,)`` array. The options are shared.

    Returns ``(durations_s, codes)``: float64 ``(n,)`` (NaN where planning failed) and int32
    ``(n,)``, 0 for success or the :class:`ResultCode` of the failure (``INVALID_INPUT`` for a
    row that fails validation; build that row's :class:`Problem` to learn why). The GIL is
    released while planning, and ``threads > 1`` splits the rows over that many threads.

    With ``trajectories=True`` a third element is the list of the ``n`` trajectories (None
    where planning failed), for sampling them afterwards.

    ``min_position`` / ``max_position`` are optional position limits, ``(n, dofs)`` or
    ``(dofs,)`` like the other limits. A row whose current state cannot avoid crossing one
    (``POSITION_LIMIT_UNAVOIDABLE``) keeps its duration and braking trajectory.

    ``waypoints`` are intermediate positions, ``(n, k, dofs)`` (``k`` per problem) or
    ``(k, dofs)`` shared by all, each row planned as :func:`plan` plans a :class:`Problem` with
    those waypoints (to the same bit). A row whose plan through them fails gets the failed
    segment's code, or ``INVALID_INPUT``.
    """
    return _native.plan_batch(
        current_position=current_position,
        current_velocity=current_velocity,
        current_acceleration=current_acceleration,
        target_position=target_position,
        target_velocity=target_velocity,
        target_acceleration=target_acceleration,
        max_velocity=max_velocity,
        max_acceleration=max_acceleration,
        max_jerk=max_jerk,
        min_velocity=min_velocity,
        min_acceleration=min_acceleration,
        enabled=enabled,
        control_interface=control_interface,
        synchronization=synchronization,
        duration_discretization=duration_discretization,
        cycle_s=cycle_s,
        minimum_duration_s=minimum_duration_s,
        threads=threads,
        trajectories=trajectories,
        min_position=min_position,
        max_position=max_position,
        waypoints=waypoints,
    )
