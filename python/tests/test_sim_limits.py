"""Regression: a simulated hand-over whose commanded joint velocity passed its limit (issue 13).

The ratios are computed here from the log, unrounded (``metrics.json`` rounds them to 4
digits), against the robot model's limits, as the simulation's metrics do.
"""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

pytest.importorskip("mujoco")

from lissom.sim.run import simulate  # noqa: E402
from lissom.sim.scenario import load_scenario  # noqa: E402

DATA = Path(__file__).parent / "data"
# Round-off only: the controller keeps its targets 1e-6 inside the limits.
LIMIT_TOLERANCE = 1e-9


def test_mode1_approach_keeps_every_commanded_joint_limit_unrounded() -> None:
    result = simulate(load_scenario(DATA / "limits_mode1_joint4.toml"), "lissom")
    log, lim = result.log, result.limits
    cycle_s = result.scenario.run.control_cycle_s
    qd, qdd = log["qd_cmd"], log["qdd_cmd"]
    jerk = np.diff(qdd, axis=0) / cycle_s
    ratios = {
        "velocity": float(np.max(np.abs(qd) / lim["velocity_max"])),
        "acceleration": float(np.max(np.abs(qdd) / lim["acceleration_max"])),
        "jerk": float(np.max(np.abs(jerk) / lim["jerk_max"])),
    }
    # The run reaches the approach and drives joint 4 to its velocity limit (what the
    # regression is about), not a quiet run far from it.
    assert "approach" in set(log["primitive"])
    assert ratios["velocity"] > 0.99, ratios
    for name, ratio in ratios.items():
        assert ratio <= 1.0 + LIMIT_TOLERANCE, f"{name}: {ratio!r}"
