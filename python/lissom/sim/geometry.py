"""Capsule distances, vectorized: the robot's links against the person's body every cycle.

A capsule is a segment ``a-b`` with a radius; a sphere is a capsule with ``a == b``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from lissom.robot import Arm

__all__ = ["RobotCapsules", "capsule_distances", "norm", "segment_distances"]

F64 = npt.NDArray[np.float64]


def norm(v: F64) -> float:
    """Euclidean norm of a small vector (several times faster than ``np.linalg.norm``)."""
    return math.sqrt(float(v @ v))


def segment_distances(p0: F64, p1: F64, q0: F64, q1: F64) -> F64:
    """Smallest distances between segments ``p0[i]-p1[i]`` and ``q0[i]-q1[i]``: arrays of
    shape ``(..., 3)`` (broadcast against each other), result of shape ``(...)``.

    Closest points of the two lines, clamped to the segments (Ericson, Real-Time Collision
    Detection, 5.1.9), for all pairs at once. After clamping ``t`` the parameter ``s`` is
    recomputed unconditionally: from an optimal pair this projection cannot increase the
    distance, and it makes the parallel and degenerate (point) cases come out right without
    branches; the divisions are guarded so that no NaN appears.
    """
    d1 = p1 - p0
    d2 = q1 - q0
    r = p0 - q0
    a = (d1 * d1).sum(axis=-1)
    e = (d2 * d2).sum(axis=-1)
    f = (d2 * r).sum(axis=-1)
    c = (d1 * r).sum(axis=-1)
    b = (d1 * d2).sum(axis=-1)
    tiny = 1e-12
    s = np.clip((b * f - c * e) / np.maximum(a * e - b * b, tiny), 0.0, 1.0)
    e_safe = np.maximum(e, tiny)
    t = np.clip((b * s + f) / e_safe, 0.0, 1.0)
    s = np.clip((b * t - c) / np.maximum(a, tiny), 0.0, 1.0)
    t = np.clip((b * s + f) / e_safe, 0.0, 1.0)
    closest = (r + s[..., None] * d1) - t[..., None] * d2
    return np.sqrt((closest * closest).sum(axis=-1))


def capsule_distances(a0: F64, a1: F64, ar: F64, b0: F64, b1: F64, br: F64) -> F64:
    """Surface distances (negative when overlapping) between every capsule of set A (``m``) and
    every capsule of set B (``n``): an ``(..., m, n)`` array. Ends ``(..., m, 3)`` and
    ``(..., n, 3)``, radii ``(..., m)`` and ``(..., n)``; leading axes (e.g. one per cycle of
    a whole run) broadcast."""
    d = segment_distances(a0[..., :, None, :], a1[..., :, None, :], b0[..., None, :, :], b1[..., None, :, :])
    return d - ar[..., :, None] - br[..., None, :]


class RobotCapsules:
    """The arm's collision capsules (from the kinematic model) plus the gripper, in the arm frame.

    The gripper is three capsules in the flange frame: the palm across the flange and the two
    fingers (see :mod:`lissom.sim.scene` for the geoms they cover).
    """

    def __init__(self, arm: Arm, tcp_from_flange_m: float) -> None:
        caps = arm.capsules
        flange_index = arm.dofs + 1  # link_poses: links 0..dofs, then the flange
        tip = tcp_from_flange_m + 0.015
        gripper = [
            ((0.0, -0.035, 0.015), (0.0, 0.035, 0.015), 0.03),
            ((0.0, 0.041, 0.045), (0.0, 0.041, tip), 0.016),
            ((0.0, -0.041, 0.045), (0.0, -0.041, tip), 0.016),
        ]
        self.link_index = np.array([c[0] for c in caps] + [flange_index] * len(gripper), dtype=int)
        a = [np.asarray(c[1], dtype=float) for c in caps] + [np.array(g[0]) for g in gripper]
        b = [np.asarray(c[2], dtype=float) for c in caps] + [np.array(g[1]) for g in gripper]
        self.radius = np.array([c[3] for c in caps] + [g[2] for g in gripper])
        # Both ends of every capsule in one array, homogeneous: rows 0..k-1 are a, k..2k-1 are b.
        self._ends = np.hstack([np.vstack(a + b), np.ones((2 * len(a), 1))])
        self._index = np.concatenate([self.link_index, self.link_index])
        self._k = len(a)
        self.arm = arm

    def at(self, q: F64) -> tuple[F64, F64, F64]:
        """``(a, b, radius)`` of every capsule at ``q``: ``(k, 3)``, ``(k, 3)``, ``(k,)``."""
        poses = self.arm.link_poses(q)[self._index]
        ends = np.einsum("kij,kj->ki", poses[:, :3, :], self._ends)
        return ends[: self._k], ends[self._k :], self.radius
