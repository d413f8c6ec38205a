"""A simulated stereo camera that measures the object's position.

At ``rate_hz`` the camera captures the object's true position, adds Gaussian noise (per axis,
``position_noise_m``), and delivers the measurement ``latency_s`` later, stamped with its
capture time. Nothing is delivered for captures inside a dropout window or while the line of
sight is occluded (by the person's other arm or the robot's links); an outlier (a Poisson
process at ``outliers_per_s``) replaces a measurement by one ``outlier_magnitude_m`` away in a
random direction, as a stereo mismatch does.

A fixed camera (no head) measures in the robot base frame. A camera on a pan-tilt head
(:mod:`lissom.sim.perception`) is placed before each capture with :meth:`StereoCamera.place`
and measures in its own (camera) frame; the occlusion check uses the placed position.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lissom.sim.geometry import norm, segment_distances
from lissom.sim.scenario import VisionConfig

__all__ = ["Capture", "Measurement", "StereoCamera"]

F64 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Measurement:
    """One delivered measurement: capture time and measured position (robot base frame for a
    fixed camera, camera frame for one on a head)."""

    t_s: float
    position: F64
    outlier: bool


@dataclass(frozen=True)
class Capture:
    """What happened at one capture instant (for the log): ``status`` is ``"measured"``,
    ``"outlier"``, ``"dropout"`` or ``"occluded"``."""

    t_s: float
    status: str
    truth: F64


class StereoCamera:
    """The camera of a scenario. Call :meth:`due` to learn whether a capture is due, then
    :meth:`capture` with the truth and the occluders, and :meth:`deliver` every control cycle."""

    def __init__(self, config: VisionConfig, seed: int) -> None:
        self.config = config
        self.position = np.array(config.camera_position, dtype=float)
        # Set by place() (a camera on a head): captures are then measured in the camera frame.
        self.camera_from_base: F64 | None = None
        self.period_s = 1.0 / config.rate_hz
        self.next_capture_s = 0.0
        self._rng = np.random.default_rng(seed + 7919)
        self._queue: deque[tuple[float, Measurement]] = deque()
        self.captures: list[Capture] = []
        self.delivered: list[Measurement] = []

    def place(self, base_from_camera: F64) -> None:
        """Put the camera at ``base_from_camera`` (4x4) for the next captures."""
        self.position = base_from_camera[:3, 3].copy()
        rotation_t = base_from_camera[:3, :3].T
        camera_from_base = np.eye(4)
        camera_from_base[:3, :3] = rotation_t
        camera_from_base[:3, 3] = -rotation_t @ self.position
        self.camera_from_base = camera_from_base

    def due(self, t_s: float) -> bool:
        return t_s + 1e-9 >= self.next_capture_s

    def _in_dropout(self, t_s: float) -> bool:
        return any(start <= t_s < end for start, end in self.config.dropouts)

    def occluded(self, target: F64, occluders: tuple[F64, F64, F64]) -> bool:
        """Whether any capsule of ``occluders`` (ends ``(k, 3)``, ``(k, 3)``, radii ``(k,)``)
        cuts the line of sight to ``target``.

        The last 3 cm before the target are ignored: the hand holding the object and the gripper
        grasping it touch it without hiding its markers.
        """
        to_target = target - self.position
        n = norm(to_target)
        if n < 0.05:
            return False
        a, b, r = occluders
        if len(r) == 0:
            return False
        end = self.position + to_target * ((n - 0.03) / n)
        d = segment_distances(self.position, end, a, b)
        return bool((d < r).any())

    def capture(self, t_s: float, truth: F64, occluders: tuple[F64, F64, F64]) -> None:
        """Capture at ``t_s`` (the simulation calls this when :meth:`due`); ``occluders`` as
        for :meth:`occluded`."""
        self.next_capture_s += self.period_s
        c = self.config
        if self._in_dropout(t_s):
            self.captures.append(Capture(t_s, "dropout", truth.copy()))
            return
        if c.occlusion and self.occluded(truth, occluders):
            self.captures.append(Capture(t_s, "occluded", truth.copy()))
            return
        # The fixed camera measures the truth as is (bit for bit what it always did).
        seen = (
            truth
            if self.camera_from_base is None
            else self.camera_from_base[:3, :3] @ truth + self.camera_from_base[:3, 3]
        )
        noisy = (
            seen + self._rng.normal(0.0, c.position_noise_m, size=3)
            if c.position_noise_m > 0
            else seen.copy()
        )
        outlier = c.outliers_per_s > 0.0 and self._rng.random() < 1.0 - math.exp(
            -c.outliers_per_s * self.period_s
        )
        if outlier:
            direction = self._rng.normal(size=3)
            direction /= norm(direction)
            noisy = seen + c.outlier_magnitude_m * direction
        self.captures.append(Capture(t_s, "outlier" if outlier else "measured", truth.copy()))
        self._queue.append((t_s + c.latency_s, Measurement(t_s, noisy, outlier)))

    def deliver(self, t_s: float) -> list[Measurement]:
        """Measurements whose latency has passed by ``t_s``, oldest first."""
        out: list[Measurement] = []
        while self._queue and self._queue[0][0] <= t_s + 1e-9:
            out.append(self._queue.popleft()[1])
        self.delivered.extend(out)
        return out
