"""The simulated person, computed a block of instants at a time (PersonTrack), against the
person at single instants and against the motion's closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from lissom.sim.person import CAPSULE_NAMES, OBJECT_ABOVE_HAND_M, Person, PersonTrack
from lissom.sim.scenario import HumanConfig

GRID = np.arange(0, 601) * 0.01  # 6 s at 100 Hz


def _rows_match(track: PersonTrack, person: Person, rows: range) -> None:
    for k in rows:
        one = person.state(float(track.t_s[k]))
        for i, cap in enumerate(one.capsules):
            assert cap.name == CAPSULE_NAMES[i]
            np.testing.assert_allclose(track.a[k, i], cap.a, atol=1e-12)
            np.testing.assert_allclose(track.b[k, i], cap.b, atol=1e-12)
            assert track.offering[k, i] == cap.offering
        np.testing.assert_allclose(track.gaze[k], one.gaze, atol=1e-12)
        assert track.holding[k] == one.holding


@pytest.mark.parametrize("motion", ["still", "sway", "reach", "random"])
def test_blocks_match_single_instants(motion: str) -> None:
    config = HumanConfig(hand_motion=motion, distractions=((1.0, 2.0),), intrusions=((3.0, 4.0),))
    person = Person(config, seed=3)
    track = PersonTrack.empty(GRID)
    # Uneven blocks, as the simulation fills them.
    for start, stop in ((0, 7), (7, 150), (150, 601)):
        person.fill(track, start, stop)
    _rows_match(track, person, range(0, 601, 13))


def test_release_and_intrusion_recompute_only_the_rows_after_them() -> None:
    config = HumanConfig(hand_motion="sway", distractions=(), intrusions=((2.0, 3.0),))
    person = Person(config, seed=1)
    track = person.track(GRID)
    before = track.a.copy()
    # The intrusion starts at 2.0 s (row 200): its goal is set then, and the rows from there on
    # are recomputed; the left hand moves toward the goal only from then on.
    person.set_intrusion_goal(0, np.array([0.3, 0.1, 0.9]), 2.0)
    person.fill(track, 200)
    left = CAPSULE_NAMES.index("left_hand")
    np.testing.assert_array_equal(track.a[:200], before[:200])
    assert np.linalg.norm(track.a[250, left] - before[250, left]) > 0.05
    # The person lets go at 4.5 s (row 450): the hand retracts from there, the rows before
    # keep holding the object.
    person.release(4.5)
    person.fill(track, 450)
    assert track.holding[:450].all() and not track.holding[450:].any()
    _rows_match(track, person, range(190, 601, 7))
    hand = CAPSULE_NAMES.index("right_hand")
    # A second after letting go the hand is at its rest pose beside the body, not offering.
    np.testing.assert_allclose(track.a[560, hand], person.right_rest, atol=1e-12)
    assert not track.offering[560, hand] and track.offering[500, hand]


def test_sway_follows_its_closed_form() -> None:
    # Sway: amplitude a along the person's right, speed v (so angular rate v / a), and a third
    # of the amplitude (0.3 a) up and down at twice the rate.
    a, v = 0.08, 0.1
    config = HumanConfig(hand_motion="sway", sway_amplitude_m=a, hand_speed_m_s=v, distractions=())
    person = Person(config, seed=1)
    track = person.track(GRID)
    start = np.array(config.hand_start)
    facing = -np.array([start[0], start[1], 0.0]) / math.hypot(start[0], start[1])
    right = np.cross(facing, [0.0, 0.0, 1.0])
    for k in (0, 37, 333, 600):
        t = GRID[k]
        w = v / a
        hand = start + a * math.sin(w * t) * right + [0.0, 0.0, 0.3 * a * math.sin(2 * w * t)]
        np.testing.assert_allclose(track.hand[k], hand, atol=1e-12)
        np.testing.assert_allclose(track.object_center[k], hand + [0.0, 0.0, OBJECT_ABOVE_HAND_M], atol=1e-12)
