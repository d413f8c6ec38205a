"""Speed and separation monitoring in the simulated hand-over: with the person's other arm
intruding while the offering hand reaches toward the robot, the simulator's own contacts
happen only with the arm at rest (ISO/TS 15066: contact with a stopped robot is allowed in
speed and separation monitoring).

At rest means: every joint slower than ``MOVING_RAD_S`` (measured) in the cycle before each
contact begins, and no joint commanded faster than that while the contact lasts. The measured
velocity during a contact is not the robot's doing: the person pushes the stopped arm."""

from __future__ import annotations

from pathlib import Path

import mujoco  # noqa: F401  (a broken install must fail, not skip)
import numpy as np
import pytest
from lissom.sim.outcome import classify
from lissom.sim.run import simulate
from lissom.sim.scenario import load_scenario, parse_scenario

CONTACT_REGRESSIONS = sorted((Path(__file__).parent / "data" / "contact_regressions").glob("*.toml"))

# A joint faster than this counts as moving [rad/s] (the measured velocity, so the servo's
# settling after a stop is included).
MOVING_RAD_S = 0.05


def _run(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
    scenario = parse_scenario(
        {
            "run": {"duration_s": 5.0, "seed": seed},
            "vision": {"dropouts": []},
            "human": {"hand_motion": "reach", "intrusions": [[1.5, 4.0]]},
        },
        name=f"intrusion_reach_{seed}",
    )
    result = simulate(scenario, "lissom")
    moving = np.abs(result.log["qd_meas"]).max(axis=1) > MOVING_RAD_S
    commanded = np.abs(result.log["qd_cmd"]).max(axis=1) > MOVING_RAD_S
    return moving, commanded, result.log["contact"], result.events


@pytest.mark.parametrize("seed", [1, 2])
def test_no_contact_while_the_arm_moves_during_an_intrusion(seed: int) -> None:
    moving, commanded, contact, events = _run(seed)
    assert moving.any(), "the arm never moved: the test proves nothing"
    assert any(e["kind"] == "intrusion_start" for e in events)
    onsets = np.flatnonzero(contact & ~np.concatenate([[False], contact[:-1]]))
    moving_at_onset = [int(k) for k in onsets if k == 0 or moving[k - 1]]
    assert not moving_at_onset, f"contacts began while the arm moved, at cycles {moving_at_onset}"
    commanded_in_contact = np.flatnonzero(contact & commanded)
    assert commanded_in_contact.size == 0, (
        f"motion commanded during contact in {commanded_in_contact.size} cycles, first "
        f"{commanded_in_contact[:1].tolist()}"
    )


@pytest.mark.parametrize("path", CONTACT_REGRESSIONS, ids=[p.stem for p in CONTACT_REGRESSIONS])
def test_a_campaign_contact_while_moving_does_not_come_back(path: Path) -> None:
    result = simulate(load_scenario(path), "lissom")
    cls, evidence = classify(result)
    assert cls != "contact_moving", evidence
    assert evidence["contact_cycles_moving"] == 0


KNOWN_CONTACTS = sorted((Path(__file__).parent / "data" / "contact_known").glob("*.toml"))


@pytest.mark.parametrize("path", KNOWN_CONTACTS, ids=[p.stem for p in KNOWN_CONTACTS])
@pytest.mark.xfail(
    strict=True,
    reason="known (wide distribution, seed 4242): a fast offering hand (0.67-0.68 m/s) reaching "
    "into the gripper during its approach, and a swaying hand with an intrusion, touch the arm "
    "while it still moves: the hand-over rule's closing speed has no acceleration term",
)
def test_a_known_contact_while_moving_of_the_wide_campaign(path: Path) -> None:
    result = simulate(load_scenario(path), "lissom")
    cls, evidence = classify(result)
    assert cls != "contact_moving", evidence
