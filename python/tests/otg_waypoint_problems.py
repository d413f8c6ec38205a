"""Seeded random problems with intermediate waypoints, and the two reference durations.

Shared by ``test_otg_waypoints.py`` and ``bench/otg_waypoints_bench.py``. Two waypoint
families:

* ``along``: waypoints near the straight line from the current to the target position
  (evenly spaced, each coordinate moved by U[-0.5, 0.5]): paths like a planner's, where most
  DoFs keep their direction at most waypoints;
* ``zigzag``: waypoints anywhere in the [-5, 5] box, so DoFs often turn back.

Start and target states are ``otg_families.full_states`` (strictly valid full states) or the
same at rest.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from lissom import otg
from otg_families import full_states


def draw(
    rng: np.random.Generator, dofs: int, k: int, family: str, rest: bool
) -> tuple[dict[str, Any], np.ndarray]:
    """One problem as ``otg.Problem`` keyword arguments (without waypoints) and its ``(k, dofs)``
    waypoints."""
    kw: dict[str, Any] = {name: a[0] for name, a in full_states(rng, 1, dofs).items()}
    if rest:
        for name in ("current_velocity", "current_acceleration", "target_velocity", "target_acceleration"):
            kw[name] = np.zeros(dofs)
    if family == "along":
        s = (np.arange(1, k + 1) / (k + 1))[:, None]
        line = kw["current_position"] + s * (kw["target_position"] - kw["current_position"])
        waypoints = line + rng.uniform(-0.5, 0.5, (k, dofs))
    elif family == "zigzag":
        waypoints = rng.uniform(-5.0, 5.0, (k, dofs))
    else:
        raise ValueError(f"unknown waypoint family {family!r}")
    return kw, waypoints


def stop_at_each_s(kw: dict[str, Any], waypoints: np.ndarray) -> float:
    """Duration of the trajectory that rests at every waypoint, each segment planned by
    ``otg.plan`` with the problem's options (with sync ``none``, segments ending at a waypoint
    use ``time_if_necessary``, as ``plan`` through waypoints does)."""
    dofs = len(kw["current_position"])
    zero = np.zeros(dofs)
    points = [kw["current_position"], *waypoints, kw["target_position"]]
    total = 0.0
    for s in range(len(points) - 1):
        seg = dict(kw)
        seg.pop("minimum_duration_s", None)
        seg["current_position"], seg["target_position"] = points[s], points[s + 1]
        if s > 0:
            seg["current_velocity"], seg["current_acceleration"] = zero, zero
        if s < len(points) - 2:
            seg["target_velocity"], seg["target_acceleration"] = zero, zero
            if seg.get("synchronization") == "none":
                seg["synchronization"] = "time_if_necessary"
        total += otg.plan(otg.Problem(**seg)).duration_s
    return total


def ruckig_input(kw: dict[str, Any], ruckig: Any) -> Any:
    """The straight problem (no waypoints) as a Ruckig input, time synchronization."""
    dofs = len(kw["current_position"])
    inp = ruckig.InputParameter(dofs)
    for name in (
        "current_position",
        "current_velocity",
        "current_acceleration",
        "target_position",
        "target_velocity",
        "target_acceleration",
        "max_velocity",
        "max_acceleration",
        "max_jerk",
    ):
        setattr(inp, name, np.asarray(kw[name], dtype=float).tolist())
    return inp


def ruckig_straight_s(kw: dict[str, Any], ruckig: Any) -> float:
    """Ruckig's time-optimal duration of the straight problem: a lower bound for any trajectory
    through waypoints."""
    dofs = len(kw["current_position"])
    traj = ruckig.Trajectory(dofs)
    ruckig.Ruckig(dofs).calculate(ruckig_input(kw, ruckig), traj)
    return float(traj.duration)
