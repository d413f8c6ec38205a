"""The person handing the object over: body, gaze, the offering hand's motion, the other arm.

Everything is a closed-form function of time (plus the seeded randomness of ``"random"``), so a
run is reproducible and the baselines see exactly the same person. Positions are in the robot
base frame (on the floor under the pedestal, z up).

The person stands facing the robot, behind the offered hand along the line from the robot's
axis to the hand. The right hand holds the object; the left arm hangs by the side and, during
an intrusion window, reaches into the space between the robot's gripper and the object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lissom.sim.geometry import norm
from lissom.sim.scenario import HumanConfig, Window

__all__ = ["BodyCapsule", "Person", "PersonState"]

F64 = npt.NDArray[np.float64]

TORSO_BEHIND_HAND_M = 0.36
TORSO_RADIUS_M = 0.16
HIP_HEIGHT_M = 0.85
SHOULDER_HEIGHT_M = 1.35
SHOULDER_HALF_WIDTH_M = 0.2
HEAD_HEIGHT_M = 1.6
HEAD_RADIUS_M = 0.1
UPPER_ARM_LENGTH_M = 0.32
FOREARM_LENGTH_M = 0.3
ARM_RADIUS_M = 0.045
HAND_RADIUS_M = 0.045
# The object stands on the palm: its centre is this far above the hand's centre.
OBJECT_ABOVE_HAND_M = 0.1
OBJECT_RADIUS_M = 0.025
OBJECT_HALF_HEIGHT_M = 0.06
GAZE_AWAY_RAD = math.radians(100.0)
GAZE_TURN_S = 0.5
INTRUSION_REACH_S = 0.6
RETRACT_S = 1.0
REACH_START_S = 0.5


@dataclass(frozen=True)
class BodyCapsule:
    """One part of the person as a capsule (a sphere when ``a == b``).

    ``offering`` marks the hand and forearm that hold the object: the robot must come close to
    them to take it, so the safety distance does not apply to them (contacts still count).
    """

    name: str
    a: F64
    b: F64
    radius_m: float
    offering: bool


@dataclass(frozen=True)
class PersonState:
    """The person at one instant."""

    t_s: float
    hand: F64
    head: F64
    gaze: F64
    capsules: tuple[BodyCapsule, ...]
    holding: bool


def _smoothstep(x: float) -> float:
    """0 -> 1 with zero velocity and acceleration at both ends (quintic)."""
    x = min(max(x, 0.0), 1.0)
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def _window_blend(t_s: float, windows: tuple[Window, ...], ramp_s: float) -> float:
    """1 inside a window, 0 outside, with smooth ramps of ``ramp_s`` starting at the window's
    edges (the person starts turning or reaching at the window's start)."""
    for start, end in windows:
        if start <= t_s < end + ramp_s:
            rise = _smoothstep((t_s - start) / ramp_s)
            fall = 1.0 - _smoothstep((t_s - end) / ramp_s) if t_s >= end else 1.0
            return min(rise, fall)
    return 0.0


def _elbow(shoulder: F64, hand: F64, side: F64) -> F64:
    """Elbow position of a two-link arm from shoulder to hand, bending down and outward."""
    d = hand - shoulder
    dist = norm(d)
    total = UPPER_ARM_LENGTH_M + FOREARM_LENGTH_M
    if dist >= total - 1e-6 or dist < 1e-6:
        return shoulder + d * (UPPER_ARM_LENGTH_M / total)
    u = d / dist
    # Law of cosines: distance along the shoulder-hand line and height off it.
    along = (dist**2 + UPPER_ARM_LENGTH_M**2 - FOREARM_LENGTH_M**2) / (2.0 * dist)
    off = math.sqrt(max(UPPER_ARM_LENGTH_M**2 - along**2, 0.0))
    bend = np.array([0.0, 0.0, -1.0]) + 0.5 * side
    bend = bend - u * float(bend @ u)
    n = norm(bend)
    bend = bend / n if n > 1e-9 else np.array([0.0, 0.0, -1.0])
    return shoulder + along * u + off * bend


class Person:
    """The person of a scenario. ``state(t_s)`` gives the whole body at a time.

    ``release(t_s)`` tells the person the robot has the object: from then on the right hand
    retracts toward the body. ``set_intrusion_goal`` is called by the simulation at the start
    of each intrusion window with the gripper's position, so the left hand reaches into the
    space between the gripper and the object.
    """

    def __init__(self, config: HumanConfig, seed: int) -> None:
        self.config = config
        self.hand_start = np.array(config.hand_start, dtype=float)
        radial = np.array([self.hand_start[0], self.hand_start[1], 0.0])
        self.toward_person = radial / norm(radial)
        self.facing = -self.toward_person
        self.right = np.cross(self.facing, np.array([0.0, 0.0, 1.0]))
        base = self.hand_start + TORSO_BEHIND_HAND_M * self.toward_person
        self.torso_bottom = np.array([base[0], base[1], HIP_HEIGHT_M])
        self.torso_top = np.array([base[0], base[1], SHOULDER_HEIGHT_M - 0.05])
        self.head_center = np.array([base[0], base[1], HEAD_HEIGHT_M])
        self.right_shoulder = (
            np.array([base[0], base[1], SHOULDER_HEIGHT_M]) + SHOULDER_HALF_WIDTH_M * self.right
        )
        self.left_shoulder = (
            np.array([base[0], base[1], SHOULDER_HEIGHT_M]) - SHOULDER_HALF_WIDTH_M * self.right
        )
        self.left_rest = (
            self.left_shoulder + np.array([0.0, 0.0, -0.58]) - 0.06 * self.right + 0.05 * self.facing
        )
        self.right_rest = (
            self.right_shoulder + np.array([0.0, 0.0, -0.58]) + 0.06 * self.right + 0.05 * self.facing
        )
        self.released_s: float | None = None
        self._release_hand: F64 | None = None
        self._intrusion_goals: dict[int, F64] = {}
        rng = np.random.default_rng(seed)
        # "random": per axis, three sinusoids with random frequencies and phases whose peak speeds
        # add up to hand_speed_m_s, and whose amplitudes add up to at most sway_amplitude_m * 2.
        self._random_freqs = rng.uniform(0.6, 2.5, size=(3, 3))
        self._random_phases = rng.uniform(0.0, 2.0 * math.pi, size=(3, 3))
        speed = config.hand_speed_m_s / math.sqrt(3.0) / 3.0
        amps = speed / self._random_freqs
        cap = 2.0 * max(config.sway_amplitude_m, 1e-9) / 3.0
        self._random_amps = np.minimum(amps, cap)
        self._random_amps[2] *= 0.5  # people move a held object less up and down

    # ---- the offering hand ----

    def offered_hand(self, t_s: float) -> F64:
        """Where the right hand would be at ``t_s`` if it still held the object."""
        c = self.config
        h = self.hand_start
        if c.hand_motion == "still" or c.hand_speed_m_s == 0.0:
            return h.copy()
        if c.hand_motion == "sway":
            a = c.sway_amplitude_m
            if a == 0.0:
                return h.copy()
            w = c.hand_speed_m_s / a
            return (
                h
                + a * math.sin(w * t_s) * self.right
                + np.array([0.0, 0.0, 0.3 * a * math.sin(2.0 * w * t_s)])
            )
        if c.hand_motion == "reach":
            # A smooth reach of reach_distance_m toward the robot, peak speed hand_speed_m_s.
            d = c.reach_distance_m
            duration_s = 1.875 * d / c.hand_speed_m_s if d > 0.0 else 1.0
            s = _smoothstep((t_s - REACH_START_S) / duration_s)
            return h + d * s * self.facing
        # random
        phase = self._random_freqs * t_s + self._random_phases
        offset = (self._random_amps * np.sin(phase)).sum(axis=1)
        return h + offset[0] * self.facing + offset[1] * self.right + np.array([0.0, 0.0, offset[2]])

    def hand(self, t_s: float) -> F64:
        """The right hand: the offered motion until released, then a retract to the side."""
        if self.released_s is None or t_s < self.released_s or self._release_hand is None:
            return self.offered_hand(t_s)
        s = _smoothstep((t_s - self.released_s) / RETRACT_S)
        return (1.0 - s) * self._release_hand + s * self.right_rest

    def release(self, t_s: float) -> None:
        """The person lets go of the object at ``t_s``."""
        if self.released_s is None:
            self._release_hand = self.offered_hand(t_s)
            self.released_s = t_s

    def holding(self, t_s: float) -> bool:
        return self.released_s is None or t_s < self.released_s

    def object_center(self, t_s: float) -> F64:
        """Centre of the object while the person holds it."""
        return self.offered_hand(t_s) + np.array([0.0, 0.0, OBJECT_ABOVE_HAND_M])

    # ---- gaze and the other arm ----

    def looking_away(self, t_s: float) -> float:
        """0 when looking at the hand-over, 1 when fully turned away (smooth in between)."""
        return _window_blend(t_s, self.config.distractions, GAZE_TURN_S)

    def gaze(self, t_s: float) -> F64:
        """Unit gaze direction: toward the object, turned away to the left while distracted."""
        to_object = self.object_center(t_s) - self.head_center
        to_object = to_object / norm(to_object)
        yaw = GAZE_AWAY_RAD * self.looking_away(t_s)
        c, s = math.cos(yaw), math.sin(yaw)
        x, y, z = to_object
        # Turn about the vertical axis, and look level while turned away.
        g = np.array([c * x - s * y, s * x + c * y, z * (1.0 - 0.8 * self.looking_away(t_s))])
        return g / norm(g)

    def intrusion_index(self, t_s: float) -> int | None:
        """Index of the intrusion window whose motion is under way at ``t_s``."""
        for i, (start, end) in enumerate(self.config.intrusions):
            if start <= t_s < end + INTRUSION_REACH_S:
                return i
        return None

    def set_intrusion_goal(self, index: int, gripper: F64, t_s: float) -> None:
        """Aim intrusion ``index`` at the midpoint between the gripper and the object."""
        if index not in self._intrusion_goals:
            target = self.object_center(t_s)
            goal = 0.5 * (gripper + target) - self.body_shift(t_s)
            # Never closer than 0.2 m to the object: the person reaches past it, not onto it.
            away = goal - target
            n = norm(away)
            if n < 0.2:
                away = away / n if n > 1e-9 else -self.toward_person
                goal = target + 0.2 * away
            self._intrusion_goals[index] = goal

    def left_hand(self, t_s: float) -> F64:
        i = self.intrusion_index(t_s)
        if i is None or i not in self._intrusion_goals:
            return self.left_rest.copy()
        s = _window_blend(t_s, (self.config.intrusions[i],), INTRUSION_REACH_S)
        return (1.0 - s) * self.left_rest + s * self._intrusion_goals[i]

    # ---- the whole body ----

    def body_shift(self, t_s: float) -> F64:
        """How far the body leans with the offered hand: 60 % of its motion toward the robot,
        so that a reaching person keeps the hand within the arm's length."""
        along = float((self.offered_hand(t_s) - self.hand_start) @ self.facing)
        return 0.6 * along * self.facing

    def state(self, t_s: float) -> PersonState:
        hand = self.hand(t_s)
        shift = self.body_shift(t_s)
        left = self.left_hand(t_s) + shift
        r_shoulder = self.right_shoulder + shift
        l_shoulder = self.left_shoulder + shift
        head = self.head_center + shift
        r_elbow = _elbow(r_shoulder, hand, self.right)
        l_elbow = _elbow(l_shoulder, left, -self.right)
        holding = self.holding(t_s)
        # The hand stays "offering" while it retracts after letting go: it leaves the gripper
        # it has just let go of, and the robot must not stop for that.
        offering = holding or (self.released_s is not None and t_s < self.released_s + RETRACT_S)
        caps = (
            BodyCapsule("torso", self.torso_bottom + shift, self.torso_top + shift, TORSO_RADIUS_M, False),
            BodyCapsule("head", head, head, HEAD_RADIUS_M, False),
            BodyCapsule("right_upper_arm", r_shoulder, r_elbow, ARM_RADIUS_M, False),
            BodyCapsule("right_forearm", r_elbow, hand, ARM_RADIUS_M, offering),
            BodyCapsule("right_hand", hand, hand, HAND_RADIUS_M, offering),
            BodyCapsule("left_upper_arm", l_shoulder, l_elbow, ARM_RADIUS_M, False),
            BodyCapsule("left_forearm", l_elbow, left, ARM_RADIUS_M, False),
            BodyCapsule("left_hand", left, left, HAND_RADIUS_M, False),
        )
        return PersonState(t_s=t_s, hand=hand, head=head, gaze=self.gaze(t_s), capsules=caps, holding=holding)
