"""Capsule distances, vectorized: the robot's links against the person's body every cycle.

A capsule is a segment ``a-b`` with a radius; a sphere is a capsule with ``a == b``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from lissom.robot import Arm

__all__ = ["RobotCapsules", "capsule_distances", "gripper_capsules_in_flange", "norm", "segment_distances"]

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
    # The ufunc's reduce, not ndarray.sum: the same sums without a Python wrapper per call.
    red = np.add.reduce
    a = red(d1 * d1, axis=-1)
    e = red(d2 * d2, axis=-1)
    f = red(d2 * r, axis=-1)
    c = red(d1 * r, axis=-1)
    b = red(d1 * d2, axis=-1)
    tiny = 1e-12
    s = _clip01((b * f - c * e) / np.maximum(a * e - b * b, tiny))
    e_safe = np.maximum(e, tiny)
    t = _clip01((b * s + f) / e_safe)
    s = _clip01((b * t - c) / np.maximum(a, tiny))
    t = _clip01((b * s + f) / e_safe)
    closest = (r + s[..., None] * d1) - t[..., None] * d2
    return np.sqrt(red(closest * closest, axis=-1))


def capsule_distances(a0: F64, a1: F64, ar: F64, b0: F64, b1: F64, br: F64) -> F64:
    """Surface distances (negative when overlapping) between every capsule of set A (``m``) and
    every capsule of set B (``n``): an ``(..., m, n)`` array. Ends ``(..., m, 3)`` and
    ``(..., n, 3)``, radii ``(..., m)`` and ``(..., n)``; leading axes (e.g. one per cycle of
    a whole run) broadcast.

    The same closest points as :func:`segment_distances`, computed one coordinate at a time:
    on a whole run's pairs (cycles x robot x body, some 10^5) the ``(..., 3)`` layout spends
    most of its time in sums over the short last axis; planes of one coordinate each are
    contiguous and need none. (On a few pairs the extra calls cost more: the camera's check
    uses :func:`segment_distances`.)
    """
    p0 = np.moveaxis(a0[..., :, None, :], -1, 0)
    p1 = np.moveaxis(a1[..., :, None, :], -1, 0)
    q0 = np.moveaxis(b0[..., None, :, :], -1, 0)
    q1 = np.moveaxis(b1[..., None, :, :], -1, 0)
    d1 = [p1[i] - p0[i] for i in range(3)]
    d2 = [q1[i] - q0[i] for i in range(3)]
    r = [p0[i] - q0[i] for i in range(3)]
    a, e, f, c, b = _dot(d1, d1), _dot(d2, d2), _dot(d2, r), _dot(d1, r), _dot(d1, d2)
    tiny = 1e-12
    s = _clip01((b * f - c * e) / np.maximum(a * e - b * b, tiny))
    e_safe = np.maximum(e, tiny)
    t = _clip01((b * s + f) / e_safe)
    s = _clip01((b * t - c) / np.maximum(a, tiny))
    t = _clip01((b * s + f) / e_safe)
    closest = [(r[i] + s * d1[i]) - t * d2[i] for i in range(3)]
    return np.sqrt(_dot(closest, closest)) - ar[..., :, None] - br[..., None, :]


def _dot(u: list[F64], v: list[F64]) -> F64:
    """Dot product of vectors given as their coordinate planes."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _clip01(x: F64) -> F64:
    """``x`` clipped to [0, 1] (``np.clip`` costs more than the two ufuncs), in place when
    ``x`` is an array (it always is a temporary here) and not a scalar."""
    if isinstance(x, np.ndarray) and x.ndim:
        return np.minimum(np.maximum(x, 0.0, out=x), 1.0, out=x)
    return np.minimum(np.maximum(x, 0.0), 1.0)


def gripper_capsules_in_flange(
    tcp_from_flange_m: float,
) -> list[tuple[tuple[float, float, float], tuple[float, float, float], float]]:
    """The gripper as three capsules ``(a, b, radius)`` in the flange frame: the palm across the
    flange and the two fingers, to 1.5 cm past the tool point (see :mod:`lissom.sim.scene`)."""
    tip = tcp_from_flange_m + 0.015
    return [
        ((0.0, -0.035, 0.015), (0.0, 0.035, 0.015), 0.03),
        ((0.0, 0.041, 0.045), (0.0, 0.041, tip), 0.016),
        ((0.0, -0.041, 0.045), (0.0, -0.041, tip), 0.016),
    ]


class RobotCapsules:
    """The arm's collision capsules (from the kinematic model) plus the gripper, in the arm frame.

    The gripper is three capsules in the flange frame: the palm across the flange and the two
    fingers (see :mod:`lissom.sim.scene` for the geoms they cover).
    """

    def __init__(self, arm: Arm, tcp_from_flange_m: float) -> None:
        caps = arm.capsules
        flange_index = arm.dofs + 1  # link_poses: links 0..dofs, then the flange
        gripper = gripper_capsules_in_flange(tcp_from_flange_m)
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

    def at_many(self, qs: F64) -> tuple[F64, F64]:
        """Capsule ends ``(a, b)``, each ``(n, k, 3)``, at every row of ``qs`` ``(n, dofs)``:
        one kinematics call per row, the ends of all rows in one product."""
        if len(qs) == 0:
            return np.zeros((0, self._k, 3)), np.zeros((0, self._k, 3))
        poses = np.stack([np.asarray(self.arm.link_poses(q)) for q in qs])[:, self._index]
        ends = np.einsum("nkij,kj->nki", poses[:, :, :3, :], self._ends)
        return ends[:, : self._k], ends[:, self._k :]
