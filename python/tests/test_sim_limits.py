"""Regressions: simulated hand-overs in which a commanded joint passed a limit (issue 13), each
kept as the scenario file the campaign found, cut to the seconds that matter.

The ratios are the campaign's own (:func:`lissom.sim.metrics.limit_ratios`, unrounded, position
included) against the robot model's limits.
"""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: F401, E402  (a broken install must fail, not skip)
import pytest  # noqa: E402
from lissom.sim.metrics import limit_ratios  # noqa: E402
from lissom.sim.outcome import LIMIT_TOLERANCE, classify  # noqa: E402
from lissom.sim.run import simulate  # noqa: E402
from lissom.sim.scenario import load_scenario  # noqa: E402

REGRESSIONS = sorted((Path(__file__).parent / "data" / "campaign_regressions").glob("*.toml"))


@pytest.mark.parametrize("path", REGRESSIONS, ids=[p.stem for p in REGRESSIONS])
def test_a_campaign_regression_keeps_every_commanded_joint_limit(path: Path) -> None:
    result = simulate(load_scenario(path), "lissom")
    ratios = limit_ratios(result)
    # Before speed and separation monitoring these runs drove a joint to (and past) its limit;
    # now the person nearby keeps the arm slow, so they hold the floor without pressing it.
    # The guard's own tests drive joints to their limits directly (crates/controller/tests/
    # limits.rs, guard_position_limits.rs, fuzz_step.rs).
    for name, ratio in ratios.items():
        assert ratio <= 1.0 + LIMIT_TOLERANCE, f"{name}: {ratio!r}"
    assert classify(result)[0] not in ("limit_breach", "crash")
