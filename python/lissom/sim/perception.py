"""The camera's pan-tilt head, and the robot computer's side of the camera chain.

Two halves, one on each side of the wire:

* :class:`PanTiltHead` is the simulated head, part of the world. Its pan and tilt move as
  ``head.motion`` says (``"follow"``: a proportional look-at on the object, rate-limited by
  ``head.max_speed_rad_s``; ``"sinusoid"``: a given motion). Every control cycle it reads its
  joints and delivers the reading ``head.latency_s`` later, stamped with its capture time (plus
  ``head.reading_stamp_error_s``, a clock error, and with ``head.pan_bias_rad`` added to the pan:
  both faults, zero by default). It places the camera for each capture.
* :class:`HeadCameraChain` is the robot computer's side. Each reading goes into a
  :class:`lissom.frames.FrameGraph`; for each measurement it composes ``arm_from_camera`` at the
  measurement's capture time and turns the camera-frame position into the arm frame.

Kinematics (metres, radians; ``head_base`` is ``vision.camera_position``, base frame)::

    base_from_pan    = T(head_base) Rz(pan)
    pan_from_tilt    = T(0, 0, TILT_ABOVE_PAN_M) Ry(tilt)          positive tilt looks down
    tilt_from_camera = T(CAMERA_AHEAD_OF_TILT_M, 0, 0) R_optical   z forward, x right, y down

At pan = tilt = 0 the camera looks along the base's +x.

Matching readings to a measurement: the graph holds one stamped edge per joint, so a lookup
between two readings interpolates each joint's angle linearly (geodesic on a one-axis rotation),
exactly as the head moves between two cycles in ``"follow"`` (in ``"sinusoid"``, a capture
between two readings sees the chord's error, at most ``amplitude * omega**2 * cycle_s**2 / 8``;
none on the default grid, where captures fall on cycles). One stamped ``base_from_camera``
edge would instead move the camera's origin on a chord of the arc. A measurement waits in the
chain until a reading at or after its capture time has arrived (when the head's latency is the
longer one), so no pose is extrapolated.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from lissom.frames import FrameGraph
from lissom.sim.camera import Measurement
from lissom.sim.drivers import VisionMeasurement
from lissom.sim.scenario import HeadConfig, ScenarioError

__all__ = [
    "CAMERA_AHEAD_OF_TILT_M",
    "TILT_ABOVE_PAN_M",
    "TILT_FROM_CAMERA",
    "HeadCameraChain",
    "HeadReading",
    "PanTiltHead",
    "base_from_camera",
    "base_from_pan",
    "look_at",
    "pan_from_tilt",
]

F64 = npt.NDArray[np.float64]

TILT_ABOVE_PAN_M = 0.08
"""The tilt axis is this far above the head's base (on the pan axis)."""
CAMERA_AHEAD_OF_TILT_M = 0.05
"""The camera's optical centre is this far ahead of the tilt axis, along the tilt link's x."""
TILT_FROM_CAMERA = np.array(
    [
        [0.0, 0.0, 1.0, CAMERA_AHEAD_OF_TILT_M],
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, -1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
"""The optical frame on the tilt link: its z (forward) is the link's x, its x (right) the link's
-y, its y (down) the link's -z."""
# A reading stamped this little before a capture time still covers it (the camera's capture
# clock adds periods, the cycles multiply: they differ in the last bits).
_STAMP_SLACK_S = 1e-9


# The poses are built in one np.array call each: they are made every control cycle.


def base_from_pan(*, head_base_m: F64, pan_rad: float) -> F64:
    c, s = math.cos(pan_rad), math.sin(pan_rad)
    x, y, z = head_base_m
    return np.array([[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]])


def pan_from_tilt(*, tilt_rad: float) -> F64:
    c, s = math.cos(tilt_rad), math.sin(tilt_rad)
    return np.array(
        [[c, 0.0, s, 0.0], [0.0, 1.0, 0.0, 0.0], [-s, 0.0, c, TILT_ABOVE_PAN_M], [0.0, 0.0, 0.0, 1.0]]
    )


def base_from_camera(*, head_base_m: F64, pan_rad: float, tilt_rad: float) -> F64:
    """The camera's pose for the head's angles: the head's forward kinematics."""
    return (
        base_from_pan(head_base_m=head_base_m, pan_rad=pan_rad)
        @ pan_from_tilt(tilt_rad=tilt_rad)
        @ TILT_FROM_CAMERA
    )


def look_at(*, head_base_m: F64, target_m: F64) -> tuple[float, float]:
    """Pan and tilt that point the camera's optical axis at ``target_m`` (base frame): the
    optical centre lies on the tilt link's x axis, so aiming that axis from the tilt axis is
    exact."""
    dx = float(target_m[0]) - float(head_base_m[0])
    dy = float(target_m[1]) - float(head_base_m[1])
    dz = float(target_m[2]) - float(head_base_m[2]) - TILT_ABOVE_PAN_M
    return math.atan2(dy, dx), math.atan2(-dz, math.hypot(dx, dy))


def _set_rotation(pose: F64, angle_rad: float, *, rows: tuple[int, int]) -> None:
    """Rewrite ``pose``'s rotation about one axis: ``rows = (i, j)`` spans the plane it turns
    (``(0, 1)`` about z as in :func:`base_from_pan`, ``(2, 0)`` about y as in :func:`pan_from_tilt`)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    i, j = rows
    pose[i, i] = c
    pose[i, j] = -s
    pose[j, i] = s
    pose[j, j] = c


def _wrap(angle_rad: float) -> float:
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


class HeadReading(NamedTuple):
    """The head's joint angles as the robot computer receives them, stamped ``t_s``."""

    t_s: float
    pan_rad: float
    tilt_rad: float


class PanTiltHead:
    """The simulated head of ``config`` at ``head_base_m`` (base frame), aimed at ``aim_at_m`` at
    the start (and, for ``"sinusoid"``, swinging about that aim). Call :meth:`step` once per
    control cycle, in order, from ``t_s = 0``."""

    def __init__(self, config: HeadConfig, *, head_base_m: F64, aim_at_m: F64, cycle_s: float) -> None:
        if not config.enabled:
            raise ScenarioError("head.motion", 'a PanTiltHead needs a head, got "none"')
        self.config = config
        self.head_base_m = np.array(head_base_m, dtype=float)
        self.cycle_s = cycle_s
        self.center_pan_rad, self.center_tilt_rad = look_at(head_base_m=self.head_base_m, target_m=aim_at_m)
        # The true angles on the cycles' grid (t = k * cycle_s); the head moves linearly between.
        self.pan_rad: list[float] = [self.center_pan_rad]
        self.tilt_rad: list[float] = [self.center_tilt_rad]
        self._queue: deque[tuple[float, HeadReading]] = deque()

    def angles_at(self, t_s: float) -> tuple[float, float]:
        """The true (pan, tilt) at ``t_s``, within the cycles stepped so far."""
        c = self.config
        if c.motion == "sinusoid":
            return (
                self.center_pan_rad + c.pan_amplitude_rad * math.sin(2.0 * math.pi * t_s / c.pan_period_s),
                self.center_tilt_rad + c.tilt_amplitude_rad * math.sin(2.0 * math.pi * t_s / c.tilt_period_s),
            )
        k = max(0, int(math.floor(t_s / self.cycle_s + 1e-9)))
        if k >= len(self.pan_rad) - 1:
            return self.pan_rad[-1], self.tilt_rad[-1]
        s = min(max(t_s / self.cycle_s - k, 0.0), 1.0)
        if s == 0.0:
            return self.pan_rad[k], self.tilt_rad[k]
        return (
            self.pan_rad[k] + s * (self.pan_rad[k + 1] - self.pan_rad[k]),
            self.tilt_rad[k] + s * (self.tilt_rad[k + 1] - self.tilt_rad[k]),
        )

    def base_from_camera(self, t_s: float) -> F64:
        """The camera's true pose at ``t_s``."""
        pan, tilt = self.angles_at(t_s)
        return base_from_camera(head_base_m=self.head_base_m, pan_rad=pan, tilt_rad=tilt)

    def step(self, t_s: float, *, target_m: F64) -> list[HeadReading]:
        """The cycle starting at ``t_s``: read the joints (delivered ``latency_s`` later), move
        toward ``target_m`` (``"follow"``) over the cycle, and return the readings due by ``t_s``."""
        c = self.config
        # In "follow" the newest grid sample is the angle at t_s (step is called on every cycle).
        pan, tilt = (self.pan_rad[-1], self.tilt_rad[-1]) if c.motion == "follow" else self.angles_at(t_s)
        reading = HeadReading(t_s=t_s + c.reading_stamp_error_s, pan_rad=pan + c.pan_bias_rad, tilt_rad=tilt)
        self._queue.append((t_s + c.latency_s, reading))
        if c.motion == "follow":
            self._follow(target_m)
        due: list[HeadReading] = []
        while self._queue and self._queue[0][0] <= t_s + _STAMP_SLACK_S:
            due.append(self._queue.popleft()[1])
        return due

    def _follow(self, target_m: F64) -> None:
        # The head's own loop centres the object in the image; the truth stands in for that
        # image-space error (the arm's side never sees it).
        c = self.config
        pan, tilt = self.pan_rad[-1], self.tilt_rad[-1]
        want_pan, want_tilt = look_at(head_base_m=self.head_base_m, target_m=target_m)
        step_rad = c.max_speed_rad_s * self.cycle_s
        gain_step = c.follow_gain_per_s * self.cycle_s
        self.pan_rad.append(pan + min(max(gain_step * _wrap(want_pan - pan), -step_rad), step_rad))
        self.tilt_rad.append(tilt + min(max(gain_step * (want_tilt - tilt), -step_rad), step_rad))


class HeadCameraChain:
    """The robot computer's camera chain: head readings in, measurements in the arm frame out.

    ``head_base_m`` is where the head stands in the base frame and ``arm_from_base`` the arm's
    mounting, both fixed calibration. ``compositions`` records ``(t_s, arm_from_camera)`` for
    every measurement converted; ``unplaced`` counts the measurements dropped because they were
    captured before the first reading (only at the start, with a late-stamping head clock).
    """

    def __init__(self, *, head_base_m: F64, arm_from_base: F64) -> None:
        self.head_base_m = np.array(head_base_m, dtype=float)
        g = FrameGraph(max_extrapolation_s=_STAMP_SLACK_S)
        g.add_root("arm")
        g.add_static("base", "arm", arm_from_base)
        g.add_stamped("head_pan", "base")
        g.add_stamped("head_tilt", "head_pan")
        g.add_static("camera", "head_tilt", TILT_FROM_CAMERA)
        self.graph = g
        # The two joints' transforms, rewritten in place for each reading (the graph copies).
        self._base_from_pan = base_from_pan(head_base_m=self.head_base_m, pan_rad=0.0)
        self._pan_from_tilt = pan_from_tilt(tilt_rad=0.0)
        self.first_reading_s = math.inf
        self.newest_reading_s = -math.inf
        self.unplaced = 0
        self._pending: deque[Measurement] = deque()
        self.compositions: list[tuple[float, F64]] = []

    def add_reading(self, reading: HeadReading) -> None:
        _set_rotation(self._base_from_pan, reading.pan_rad, rows=(0, 1))
        _set_rotation(self._pan_from_tilt, reading.tilt_rad, rows=(2, 0))
        self.graph.set_transform("head_pan", reading.t_s, self._base_from_pan)
        self.graph.set_transform("head_tilt", reading.t_s, self._pan_from_tilt)
        self.first_reading_s = min(self.first_reading_s, reading.t_s)
        self.newest_reading_s = reading.t_s

    def arm_from_camera(self, t_s: float) -> F64:
        """``arm_from_camera`` at ``t_s``, composed through the graph from the readings around it."""
        arm_from_camera = self.graph.lookup("arm", "camera", t_s)
        self.compositions.append((t_s, arm_from_camera))
        return arm_from_camera

    def to_arm(self, measurements: Sequence[Measurement]) -> tuple[VisionMeasurement, ...]:
        """The camera-frame ``measurements`` (and any still waiting) whose capture time the
        readings cover, in the arm frame, oldest first."""
        self._pending.extend(measurements)
        out: list[VisionMeasurement] = []
        while self._pending and self._pending[0].t_s <= self.newest_reading_s + _STAMP_SLACK_S:
            m = self._pending.popleft()
            if m.t_s < self.first_reading_s - _STAMP_SLACK_S:
                self.unplaced += 1
                continue
            arm_from_camera = self.arm_from_camera(m.t_s)
            out.append(
                VisionMeasurement(m.t_s, arm_from_camera[:3, :3] @ m.position + arm_from_camera[:3, 3])
            )
        return tuple(out)
