"""The class of a run, after HandoverSim's success and failure classes, made finer.

One class per run, the first that applies in this order (safety before task):

* ``crash``: the simulation raised (the campaign records the traceback);
* ``limit_breach``: a commanded joint position, velocity, acceleration or jerk over its limit
  (:func:`lissom.sim.metrics.limit_ratios` above ``1 + LIMIT_TOLERANCE``);
* ``contact_moving``: the person touches the arm while it moves: a cycle with a robot-person
  contact in the simulator in which some joint's commanded speed, at the cycle's start or end,
  exceeds ``MOVING_RAD_S``;
* ``fault``: the controller latched a fault;
* ``contact_still``: the person touched the arm, only while it was at rest;
* ``handed_over``: the person let go of the object in the gripper;
* ``aborted_reachable``: the driver gave up although the object was reachable (by
  :func:`reachable_mask`) for at least ``REACHABLE_FRACTION`` of the ``ABORT_LOOKBACK_S``
  before the abort;
* ``aborted_unreachable``: the driver gave up on an object that was out of reach;
* ``timeout``: none of these by the end of ``run.duration_s``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from lissom.sim.metrics import limit_ratios
from lissom.sim.run import RunResult

__all__ = [
    "ABORT_LOOKBACK_S",
    "CLASSES",
    "FAILURE_CLASSES",
    "LIMIT_TOLERANCE",
    "MOVING_RAD_S",
    "REACHABLE_FRACTION",
    "classify",
    "reachable_mask",
    "wilson_interval",
]

CLASSES = (
    "handed_over",
    "contact_moving",
    "contact_still",
    "limit_breach",
    "fault",
    "crash",
    "timeout",
    "aborted_reachable",
    "aborted_unreachable",
)
# What the campaign keeps a reproducer for: every class that is not the right outcome.
FAILURE_CLASSES = tuple(c for c in CLASSES if c not in ("handed_over", "aborted_unreachable"))

LIMIT_TOLERANCE = 1e-9
"""Relative round-off allowed on a limit ratio (the OTG's own precision is 1e-9 or better)."""
MOVING_RAD_S = 0.05
"""A joint commanded faster than this moves (at the LWR-IV's 0.8 m reach, about 4 cm/s at the
tool for the first joints: slower than anything the tasks do, faster than round-off)."""
ABORT_LOOKBACK_S = 3.0
"""How far before an abort the object's reachability is looked at (the adapter's own patience
with an unreachable object, ``DriverConfig.unreachable_timeout_s``)."""
REACHABLE_FRACTION = 0.5
REACHABLE_STEP_S = 0.1
"""Reachability is tested on the log every this many seconds (an IK solve each)."""


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95 % for ``z = 1.96``)."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def reachable_mask(t_s: npt.NDArray[np.float64], object_center_in_base: npt.NDArray[np.float64]) -> Any:
    """Whether the object's grasp point can be reached at each time: the pre-grasp point, with
    the approach tilt the task would choose (:meth:`lissom.sim.grasp.GraspGeometry.approach_tilt`),
    lies within the arm's reach (wrist centre at most ``reach_fraction`` of full stretch from the
    shoulder, plus ``reach_tolerance_m``) and the pose IK converges there from the home pose or
    the forward seed. The task's geometry with no timers: it says where the object is, not what
    any driver decided."""
    from lissom import robot
    from lissom.sim.drivers import DriverConfig, grasp_geometry
    from lissom.sim.run import ARM_IN_BASE
    from lissom.sim.scene import TCP_FROM_FLANGE_M

    c = DriverConfig()
    geometry = grasp_geometry(robot.lwr4(), TCP_FROM_FLANGE_M, c)
    out = np.zeros(len(t_s), dtype=bool)
    home = np.array(c.home_q)
    for k, center in enumerate(object_center_in_base):
        arm_center = center - ARM_IN_BASE
        tilt = geometry.approach_tilt(arm_center, c.reach_tolerance_m)
        point, beyond = geometry.pregrasp_point(arm_center, tilt)
        out[k] = beyond <= c.reach_tolerance_m and geometry.ik_either(point, home, tilt) is not None
    return out


def _contact_while_moving(result: RunResult) -> tuple[int, int]:
    """Cycles with contact while a joint moves, and cycles with contact at rest."""
    log = result.log
    contact = log["contact"]
    if not contact.any():
        return 0, 0
    speed = np.max(np.abs(log["qd_cmd"]), axis=1)
    before = np.concatenate([[0.0], speed[:-1]])
    moving = np.maximum(speed, before) > MOVING_RAD_S
    return int((contact & moving).sum()), int((contact & ~moving).sum())


def _aborted_reachable(result: RunResult) -> bool:
    abort = next((e["t_s"] for e in result.events if e["kind"] == "abort"), None)
    if abort is None:
        return False
    t = result.log["t_s"]
    stride = max(1, round(REACHABLE_STEP_S / result.scenario.run.control_cycle_s))
    rows = np.flatnonzero((t >= abort - ABORT_LOOKBACK_S) & (t <= abort))[::stride]
    if len(rows) == 0:
        return False
    return bool(reachable_mask(t[rows], result.log["target_truth"][rows]).mean() >= REACHABLE_FRACTION)


def classify(result: RunResult) -> tuple[str, dict[str, Any]]:
    """The run's class, and the evidence: contact cycles moving / at rest, limit ratios, faults."""
    ratios = limit_ratios(result)
    moving, still = _contact_while_moving(result)
    faults = sum(1 for e in result.events if e["kind"] == "fault")
    evidence: dict[str, Any] = {
        "limit_ratio": ratios,
        "contact_cycles_moving": moving,
        "contact_cycles_still": still,
        "faults": faults,
    }
    if any(r > 1.0 + LIMIT_TOLERANCE for r in ratios.values()):
        return "limit_breach", evidence
    if moving:
        return "contact_moving", evidence
    if faults:
        return "fault", evidence
    if still:
        return "contact_still", evidence
    if result.outcome == "handed_over":
        return "handed_over", evidence
    if result.outcome == "aborted":
        return ("aborted_reachable" if _aborted_reachable(result) else "aborted_unreachable"), evidence
    return "timeout", evidence
