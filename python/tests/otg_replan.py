"""Replanning every cycle from the commanded state, for lissom and for Ruckig: the loop a
controller tracking a target runs. Shared by ``test_otg_invariants.py`` and
``bench/otg_replan_every_cycle.py``.

Each loop plans, steps one cycle along the plan, feeds the state back and plans again. It
leaves its plan at the first replan whose duration differs from the first plan's remaining
time by more than ``DURATION_TOL_S``, or that fails.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from lissom import otg

CYCLE_S = 0.01
DURATION_TOL_S = 1e-9


class Loop(NamedTuple):
    first_s: float
    """The first plan's duration (NaN when even it failed)."""
    left_at: int | None
    """The first cycle whose plan left the first one, or None."""
    worst_miss_s: float
    """The largest difference of a replan's duration from the remaining time, up to then
    (infinite when a replan failed)."""


def _cycles(first_s: float) -> int:
    return int(np.ceil(first_s / CYCLE_S - 1e-9))


def lissom_loop(kw: dict[str, list[float]]) -> Loop:
    problem = otg.Problem(**kw, synchronization="time")
    first = otg.plan(problem).duration_s
    generator = otg.Generator(dofs=len(kw["current_position"]), cycle_s=CYCLE_S)
    worst = 0.0
    for k in range(1, _cycles(first) + 1):
        generator.reset()
        result = generator.update(problem)
        if not result.ok:
            return Loop(first, k, float("inf"))
        miss = abs(generator.trajectory.duration_s - (first - (k - 1) * CYCLE_S))
        worst = max(worst, miss)
        if miss > DURATION_TOL_S:
            return Loop(first, k, worst)
        result.pass_to_input(problem)
    return Loop(first, None, worst)


def ruckig_loop(kw: dict[str, list[float]]) -> Loop:
    import ruckig

    dofs = len(kw["current_position"])
    inp = ruckig.InputParameter(dofs)
    for name, value in kw.items():
        setattr(inp, name, value)
    planner = ruckig.Ruckig(dofs)

    def calculate() -> ruckig.Trajectory | None:
        trajectory = ruckig.Trajectory(dofs)
        try:
            working = planner.calculate(inp, trajectory) == ruckig.Result.Working
        except ruckig.RuckigError:
            return None
        return trajectory if working else None

    initial = calculate()
    if initial is None:
        return Loop(float("nan"), 0, float("inf"))
    first = initial.duration
    worst = 0.0
    for k in range(1, _cycles(first) + 1):
        trajectory = calculate()
        if trajectory is None:
            return Loop(first, k, float("inf"))
        miss = abs(trajectory.duration - (first - (k - 1) * CYCLE_S))
        worst = max(worst, miss)
        if miss > DURATION_TOL_S:
            return Loop(first, k, worst)
        p, v, a = trajectory.at_time(min(CYCLE_S, trajectory.duration))
        inp.current_position, inp.current_velocity, inp.current_acceleration = p, v, a
    return Loop(first, None, worst)
