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
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from lissom.sim.geometry import norm
from lissom.sim.scenario import HumanConfig, Window

__all__ = ["CAPSULE_NAMES", "BodyCapsule", "Person", "PersonState", "PersonTrack"]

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
# The object (16 cm tall, a bottle) stands on the palm: its centre is this far above the hand's
# centre.
OBJECT_ABOVE_HAND_M = 0.12
OBJECT_RADIUS_M = 0.025
OBJECT_HALF_HEIGHT_M = 0.08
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


def _smoothstep(x: F64) -> F64:
    """0 -> 1 with zero velocity and acceleration at both ends (quintic), elementwise."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def _window_blend(t_s: F64, windows: tuple[Window, ...], ramp_s: float) -> F64:
    """1 inside a window, 0 outside, with smooth ramps of ``ramp_s`` starting at the window's
    edges (the person starts turning or reaching at the window's start). Where windows and
    their ramps overlap, the first window decides."""
    out = np.zeros(len(t_s))
    free = np.ones(len(t_s), dtype=bool)
    for start, end in windows:
        m = free & (start <= t_s) & (t_s < end + ramp_s)
        if not m.any():
            continue
        t = t_s[m]
        rise = _smoothstep((t - start) / ramp_s)
        fall = np.where(t >= end, 1.0 - _smoothstep((t - end) / ramp_s), 1.0)
        out[m] = np.minimum(rise, fall)
        free &= ~m
    return out


def _window_index(t_s: F64, windows: tuple[Window, ...], ramp_s: float) -> npt.NDArray[np.int64]:
    """Index of the first window whose span plus ramp holds each time, -1 where none does."""
    out = np.full(len(t_s), -1)
    for i in reversed(range(len(windows))):
        start, end = windows[i]
        out[(start <= t_s) & (t_s < end + ramp_s)] = i
    return out


def _dot(u: F64, v: F64) -> F64:
    """Row-wise dot products of ``(n, 3)`` arrays (three multiply-adds, no reduction call)."""
    return u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1] + u[:, 2] * v[:, 2]


def _elbow(shoulder: F64, hand: F64, side: F64) -> F64:
    """Elbow positions ``(n, 3)`` of a two-link arm from shoulders to hands (both ``(n, 3)``),
    bending down and outward (``side``, ``(3,)``)."""
    d = hand - shoulder
    dist = np.sqrt(_dot(d, d))
    total = UPPER_ARM_LENGTH_M + FOREARM_LENGTH_M
    straight = (dist >= total - 1e-6) | (dist < 1e-6)
    u = d / np.where(straight, 1.0, dist)[:, None]
    # Law of cosines: distance along the shoulder-hand line and height off it.
    safe = np.where(straight, 1.0, dist)
    along = (safe**2 + UPPER_ARM_LENGTH_M**2 - FOREARM_LENGTH_M**2) / (2.0 * safe)
    off = np.sqrt(np.maximum(UPPER_ARM_LENGTH_M**2 - along**2, 0.0))
    bend0 = np.array([0.0, 0.0, -1.0]) + 0.5 * side
    bend = bend0[None, :] - u * (u @ bend0)[:, None]
    n = np.sqrt(_dot(bend, bend))
    bend = np.where((n > 1e-9)[:, None], bend / np.maximum(n, 1e-300)[:, None], np.array([0.0, 0.0, -1.0]))
    bent = shoulder + along[:, None] * u + off[:, None] * bend
    return np.where(straight[:, None], shoulder + d * (UPPER_ARM_LENGTH_M / total), bent)


# The body's capsules, in the order of PersonTrack's rows.
CAPSULE_NAMES = (
    "torso",
    "head",
    "right_upper_arm",
    "right_forearm",
    "right_hand",
    "left_upper_arm",
    "left_forearm",
    "left_hand",
)
CAPSULE_RADII_M = np.array(
    [TORSO_RADIUS_M, HEAD_RADIUS_M, ARM_RADIUS_M, ARM_RADIUS_M, HAND_RADIUS_M]
    + [ARM_RADIUS_M, ARM_RADIUS_M, HAND_RADIUS_M]
)
# The rows that hold the object ("offering" while holding and retracting).
OFFERING_ROWS = (3, 4)


@dataclass
class PersonTrack:
    """The person at every instant of a time grid: one row per instant, computed all at once.

    Why: the person is a closed-form function of time, and the simulation needs it every
    control cycle; evaluated row by row it cost more than the physics. Only two things change
    it after the fact, the release of the object and an intrusion's goal, and
    :meth:`Person.fill` recomputes the rows from that instant on.

    Capsule ends ``a``, ``b`` are ``(n, 8, 3)`` in the order of :data:`CAPSULE_NAMES`,
    ``offering`` ``(n, 8)``; ``hand``, ``head``, ``gaze``, ``object_center`` are ``(n, 3)``.
    """

    t_s: F64
    a: F64
    b: F64
    offering: npt.NDArray[np.bool_]
    hand: F64
    head: F64
    gaze: F64
    object_center: F64
    looking_away: F64
    holding: npt.NDArray[np.bool_]
    radius_m: F64 = field(default_factory=lambda: CAPSULE_RADII_M.copy())

    @classmethod
    def empty(cls, t_s: F64) -> PersonTrack:
        n = len(t_s)
        v = lambda: np.zeros((n, 3))  # noqa: E731
        return cls(
            t_s=np.asarray(t_s, dtype=float),
            a=np.zeros((n, len(CAPSULE_NAMES), 3)),
            b=np.zeros((n, len(CAPSULE_NAMES), 3)),
            offering=np.zeros((n, len(CAPSULE_NAMES)), dtype=bool),
            hand=v(),
            head=v(),
            gaze=v(),
            object_center=v(),
            looking_away=np.zeros(n),
            holding=np.zeros(n, dtype=bool),
        )

    def state(self, k: int) -> PersonState:
        caps = tuple(
            BodyCapsule(
                name,
                self.a[k, i].copy(),
                self.b[k, i].copy(),
                float(self.radius_m[i]),
                bool(self.offering[k, i]),
            )
            for i, name in enumerate(CAPSULE_NAMES)
        )
        return PersonState(
            t_s=float(self.t_s[k]),
            hand=self.hand[k].copy(),
            head=self.head[k].copy(),
            gaze=self.gaze[k].copy(),
            capsules=caps,
            holding=bool(self.holding[k]),
        )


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

    def _offered_hand(self, t_s: F64) -> F64:
        """Where the right hand would be at the times ``t_s`` (n,) if it still held the object:
        ``(n, 3)``."""
        c = self.config
        h = self.hand_start
        n = len(t_s)
        if c.hand_motion == "still" or c.hand_speed_m_s == 0.0:
            return np.broadcast_to(h, (n, 3)).copy()
        if c.hand_motion == "sway":
            a = c.sway_amplitude_m
            if a == 0.0:
                return np.broadcast_to(h, (n, 3)).copy()
            w = c.hand_speed_m_s / a
            out = h + (a * np.sin(w * t_s))[:, None] * self.right
            out[:, 2] += 0.3 * a * np.sin(2.0 * w * t_s)
            return out
        if c.hand_motion == "reach":
            # A smooth reach of reach_distance_m toward the robot, peak speed hand_speed_m_s.
            d = c.reach_distance_m
            duration_s = 1.875 * d / c.hand_speed_m_s if d > 0.0 else 1.0
            s = _smoothstep((t_s - REACH_START_S) / duration_s)
            return h + (d * s)[:, None] * self.facing
        # random
        phase = self._random_freqs[None] * t_s[:, None, None] + self._random_phases[None]
        offset = (self._random_amps[None] * np.sin(phase)).sum(axis=2)
        out = h + offset[:, 0:1] * self.facing + offset[:, 1:2] * self.right
        out[:, 2] += offset[:, 2]
        return out

    def offered_hand(self, t_s: float) -> F64:
        """Where the right hand would be at ``t_s`` if it still held the object."""
        return self._offered_hand(np.array([t_s]))[0]

    def _hand(self, t_s: F64, offered: F64) -> F64:
        """The right hand: the offered motion until released, then a retract to the side."""
        if self.released_s is None or self._release_hand is None:
            return offered
        after = t_s >= self.released_s
        s = _smoothstep((t_s - self.released_s) / RETRACT_S)[:, None]
        return np.where(after[:, None], (1.0 - s) * self._release_hand + s * self.right_rest, offered)

    def hand(self, t_s: float) -> F64:
        t = np.array([t_s])
        return self._hand(t, self._offered_hand(t))[0]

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

    def _looking_away(self, t_s: F64) -> F64:
        return _window_blend(t_s, self.config.distractions, GAZE_TURN_S)

    def looking_away(self, t_s: float) -> float:
        """0 when looking at the hand-over, 1 when fully turned away (smooth in between)."""
        return float(self._looking_away(np.array([t_s]))[0])

    def _gaze(self, object_center: F64, away: F64) -> F64:
        """Unit gaze directions: toward the object, turned away to the left while distracted."""
        to_object = object_center - self.head_center
        to_object = to_object / np.sqrt(_dot(to_object, to_object))[:, None]
        yaw = GAZE_AWAY_RAD * away
        c, s = np.cos(yaw), np.sin(yaw)
        x, y, z = to_object[:, 0], to_object[:, 1], to_object[:, 2]
        # Turn about the vertical axis, and look level while turned away.
        g = np.stack([c * x - s * y, s * x + c * y, z * (1.0 - 0.8 * away)], axis=1)
        return g / np.sqrt(_dot(g, g))[:, None]

    def gaze(self, t_s: float) -> F64:
        t = np.array([t_s])
        center = self._offered_hand(t) + np.array([0.0, 0.0, OBJECT_ABOVE_HAND_M])
        return self._gaze(center, self._looking_away(t))[0]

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

    def _left_hand(self, t_s: F64) -> F64:
        out = np.broadcast_to(self.left_rest, (len(t_s), 3)).copy()
        index = _window_index(t_s, self.config.intrusions, INTRUSION_REACH_S)
        for i, goal in self._intrusion_goals.items():
            m = index == i
            if m.any():
                s = _window_blend(t_s[m], (self.config.intrusions[i],), INTRUSION_REACH_S)[:, None]
                out[m] = (1.0 - s) * self.left_rest + s * goal
        return out

    def left_hand(self, t_s: float) -> F64:
        return self._left_hand(np.array([t_s]))[0]

    # ---- the whole body ----

    def _body_shift(self, offered: F64) -> F64:
        """How far the body leans with the offered hand: 60 % of its motion toward the robot,
        so that a reaching person keeps the hand within the arm's length."""
        along = (offered - self.hand_start) @ self.facing
        return (0.6 * along)[:, None] * self.facing

    def body_shift(self, t_s: float) -> F64:
        return self._body_shift(self._offered_hand(np.array([t_s])))[0]

    def track(self, t_s: F64) -> PersonTrack:
        """The person at every time of the grid ``t_s`` (as things stand: released or not,
        intrusion goals known so far); see :meth:`fill`."""
        tr = PersonTrack.empty(np.asarray(t_s, dtype=float))
        self.fill(tr, 0)
        return tr

    def fill(self, track: PersonTrack, start: int, stop: int | None = None) -> None:
        """(Re)compute the rows ``start:stop`` of ``track`` (ahead of time, or again after a
        release or a new intrusion goal)."""
        stop = len(track.t_s) if stop is None else stop
        t = track.t_s[start:stop]
        if len(t) == 0:
            return
        offered = self._offered_hand(t)
        hand = self._hand(t, offered)
        shift = self._body_shift(offered)
        left = self._left_hand(t) + shift
        r_shoulder = self.right_shoulder + shift
        l_shoulder = self.left_shoulder + shift
        head = self.head_center + shift
        r_elbow = _elbow(r_shoulder, hand, self.right)
        l_elbow = _elbow(l_shoulder, left, -self.right)
        if self.released_s is None:
            holding = np.ones(len(t), dtype=bool)
            offering = holding
        else:
            holding = t < self.released_s
            # The hand stays "offering" while it retracts after letting go: it leaves the gripper
            # it has just let go of, and the robot must not stop for that.
            offering = t < self.released_s + RETRACT_S
        a, b = track.a[start:stop], track.b[start:stop]
        a[:, 0] = self.torso_bottom + shift
        b[:, 0] = self.torso_top + shift
        a[:, 1] = b[:, 1] = head
        a[:, 2], b[:, 2] = r_shoulder, r_elbow
        a[:, 3], b[:, 3] = r_elbow, hand
        a[:, 4] = b[:, 4] = hand
        a[:, 5], b[:, 5] = l_shoulder, l_elbow
        a[:, 6], b[:, 6] = l_elbow, left
        a[:, 7] = b[:, 7] = left
        track.offering[start:stop] = False
        for row in OFFERING_ROWS:
            track.offering[start:stop, row] = offering
        track.hand[start:stop] = hand
        track.head[start:stop] = head
        track.object_center[start:stop] = offered
        track.object_center[start:stop, 2] += OBJECT_ABOVE_HAND_M
        away = self._looking_away(t)
        track.looking_away[start:stop] = away
        track.gaze[start:stop] = self._gaze(track.object_center[start:stop], away)
        track.holding[start:stop] = holding

    def state(self, t_s: float) -> PersonState:
        return self.track(np.array([t_s])).state(0)
