"""Where the gripper goes to take the object: the tool pose, the arm's reach, and the IK of the
pre-grasp and grasp poses (arm frame). Shared by every driver and by the campaign's
reachability test, so that they agree on what "within reach" means."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from lissom import IkError
from lissom.robot import Arm
from lissom.sim.geometry import norm

__all__ = ["APPROACH_TILTS_RAD", "GRASP_POINT_ABOVE_CENTER_M", "GraspGeometry", "tool_pose"]

F64 = npt.NDArray[np.float64]

# The object's grasp point, above its centre (between the fingers when grasped from the side):
# high on the 16 cm object, so that the finger tips (past the tool point, tilted down toward the
# person) keep clear of the forearm under it.
GRASP_POINT_ABOVE_CENTER_M = 0.045
# The gripper tilts an approach may take (down from horizontal) when the configured one leaves
# the object out of reach [rad].
APPROACH_TILTS_RAD = (0.3, 0.55, 0.8, 1.05, 1.3)


def tool_pose(point: F64, tcp_from_flange_m: float, tilt_rad: float) -> F64:
    """``arm_from_flange`` (4, 4) that puts the tool point at ``point``, the gripper pointing
    away from the arm's axis and ``tilt_rad`` down from horizontal, fingers either side (along
    the horizontal ``y``) of an upright object.

    Why tilted: a horizontal gripper at hand height puts the LWR's wrist near its singularity
    (joint 6 near zero); about 45 degrees down keeps it well conditioned.
    """
    # Scalar arithmetic: this runs several times per cycle, and numpy's small-array calls
    # (cross, norm) cost more than the maths.
    px, py, pz = float(point[0]), float(point[1]), float(point[2])
    n = math.hypot(px, py)
    dx, dy = (px / n, py / n) if n > 1e-6 else (1.0, 0.0)
    c, s = math.cos(tilt_rad), math.sin(tilt_rad)
    # z = cos(tilt) d - sin(tilt) up, y = up x d (horizontal), x = y x z.
    zx, zy, zz = c * dx, c * dy, -s
    r = tcp_from_flange_m
    return np.array(
        [
            [-s * dx, -dy, zx, px - r * zx],
            [-s * dy, dx, zy, py - r * zy],
            [-c, 0.0, zz, pz - r * zz],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


class GraspGeometry:
    """The grasp of an object centred at a point: its tool poses, reach and IK.

    ``approach_tilt_rad`` is the gripper's tilt (see :func:`tool_pose`), ``pregrasp_offset_m``
    how far back along its axis the pre-grasp point lies, ``reach_fraction`` the largest
    distance of the wrist centre from the shoulder as a fraction of full stretch, and
    ``ik_seed_q`` a second IK seed (the arm reaching forward) for when the first fails.
    """

    def __init__(
        self,
        arm: Arm,
        *,
        tcp_from_flange_m: float,
        approach_tilt_rad: float,
        pregrasp_offset_m: float,
        reach_fraction: float,
        ik_seed_q: tuple[float, ...],
    ) -> None:
        self.arm = arm
        self.tcp_from_flange_m = tcp_from_flange_m
        self.approach_tilt_rad = approach_tilt_rad
        self.pregrasp_offset_m = pregrasp_offset_m
        self.reach_fraction = reach_fraction
        self.ik_seed_q = np.array(ik_seed_q, dtype=float)
        # The arm's reach, from its zero pose (joint origins on a vertical line): the shoulder,
        # the elbow, the wrist centre and the flange.
        origins = np.asarray(arm.link_poses(np.zeros(arm.dofs)))[:, :3, 3]
        self.shoulder = origins[2]
        self.reach_m = norm(origins[4] - origins[2]) + norm(origins[6] - origins[4])
        self.wrist_from_flange_m = norm(origins[-1] - origins[6])

    def approach_axis(self, grasp_point: F64, tilt_rad: float | None = None) -> F64:
        """The gripper's axis (unit, arm frame) for a grasp at ``grasp_point``."""
        tilt = self.approach_tilt_rad if tilt_rad is None else tilt_rad
        return tool_pose(grasp_point, 0.0, tilt)[:3, 2]

    def grasp_point(self, center: F64) -> F64:
        return center + np.array([0.0, 0.0, GRASP_POINT_ABOVE_CENTER_M])

    def within_reach(self, point: F64, tilt_rad: float | None = None) -> tuple[F64, float]:
        """``point`` moved toward the shoulder until the wrist centre is ``reach_fraction`` of
        full stretch from it, and how far it moved [m] (0 when already within).

        Why: the tool's orientation is fixed by the point (see :func:`tool_pose`), so the
        wrist centre is the point minus a fixed offset; near full stretch the arm is singular,
        IK stalls and the IK solutions swing the joints. The wrist centre and the point move
        together along the shoulder-wrist line (the azimuth, and so the tool's axis, stay).
        """
        z = self.approach_axis(point, tilt_rad)
        wrist = point - (self.tcp_from_flange_m + self.wrist_from_flange_m) * z
        out = wrist - self.shoulder
        d = norm(out)
        limit = self.reach_fraction * self.reach_m
        if d <= limit:
            return point, 0.0
        return point - (d - limit) / d * out, d - limit

    def ik(self, point: F64, seed: F64, tilt_rad: float | None = None) -> F64 | None:
        """Joints that put the tool point at ``point`` in the grasp orientation, or None."""
        tilt = self.approach_tilt_rad if tilt_rad is None else tilt_rad
        try:
            q = self.arm.ik(
                tool_pose(point, self.tcp_from_flange_m, tilt),
                seed,
                position_tolerance_m=1e-4,
                rotation_tolerance_rad=1e-3,
                max_iterations=60,
            )
        except IkError:
            return None
        return np.asarray(q)

    def ik_either(self, point: F64, seed: F64, tilt_rad: float | None = None) -> F64 | None:
        """:meth:`ik` from ``seed``, else from ``ik_seed_q``."""
        q = self.ik(point, seed, tilt_rad)
        return q if q is not None else self.ik(point, self.ik_seed_q, tilt_rad)

    def tcp(self, q: F64) -> F64:
        flange = self.arm.fk(q)
        return flange[:3, 3] + self.tcp_from_flange_m * flange[:3, 2]

    def pregrasp_point(self, center: F64, tilt_rad: float | None = None) -> tuple[F64, float]:
        """The pre-grasp tool point for an object centred at ``center``, pulled within reach,
        and how far it lay beyond the reach limit [m]."""
        grasp = self.grasp_point(center)
        point = grasp - self.pregrasp_offset_m * self.approach_axis(grasp, tilt_rad)
        return self.within_reach(point, tilt_rad)

    def reachability_cost(self, center: F64, tilt_rad: float) -> float:
        """The paper's reachability cost of grasping at ``center`` with ``tilt_rad``: the wrist
        centre's distance from the shoulder at the pre-grasp point, as a fraction of the arm's
        full stretch (near 1 the arm is stretched out and singular)."""
        grasp = self.grasp_point(center)
        point = grasp - self.pregrasp_offset_m * self.approach_axis(grasp, tilt_rad)
        z = self.approach_axis(point, tilt_rad)
        wrist = point - (self.tcp_from_flange_m + self.wrist_from_flange_m) * z
        return norm(wrist - self.shoulder) / self.reach_m

    def approach_tilt(self, center: F64, tolerance_m: float) -> float:
        """The gripper's tilt for an object centred at ``center``: the configured one while its
        pre-grasp point lies within ``tolerance_m`` of the reach limit, else the tilt of
        ``APPROACH_TILTS_RAD`` nearest it among those that reach, else the one with the lowest
        reachability cost (an object at the edge of reach is taken more level rather than not
        at all; the configured tilt keeps the wrist away from its singularity)."""
        if self.pregrasp_point(center)[1] <= tolerance_m:
            return self.approach_tilt_rad
        reaching = [t for t in APPROACH_TILTS_RAD if self.pregrasp_point(center, t)[1] <= tolerance_m]
        if reaching:
            return min(reaching, key=lambda tilt: abs(tilt - self.approach_tilt_rad))
        return min(APPROACH_TILTS_RAD, key=lambda tilt: self.reachability_cost(center, tilt))
