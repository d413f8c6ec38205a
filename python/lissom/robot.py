"""Robot models, forward kinematics, Jacobians and inverse kinematics.

>>> from lissom import robot
>>> arm = robot.lwr4()                  # KUKA LWR-IV; also robot.iiwa7(), robot.from_urdf(path_or_text)
>>> arm.dofs
7
>>> T = arm.fk([0.1] * 7)               # (4, 4) base_from_flange
>>> q = arm.ik(T, [0.0] * 7)            # (7,), or raises lissom.IkError

Frames: ``base_from_flange`` maps flange coordinates to base coordinates. The Jacobian's rows
are the linear velocity of the flange origin, then the angular velocity, both in the base
frame. Units are SI (m, rad, s).

Bad shapes or NaN raise :class:`lissom.InvalidInputError` (a ``ValueError``) naming the
argument; an IK target that is not reached within tolerance raises :class:`lissom.IkError`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from lissom import _native
from lissom._native import IkError, InvalidInputError

__all__ = ["Arm", "IkError", "IkInfo", "from_urdf", "iiwa7", "lwr4"]


@dataclass(frozen=True)
class IkInfo:
    """What a successful position-IK solve did."""

    iterations: int
    position_error_m: float
    rotation_error_rad: float


class Arm:
    """A serial arm: model data, FK, Jacobian, position and velocity IK, URDF/MJCF export."""

    def __init__(self, native: _native.RobotModel) -> None:
        self._native = native

    def __repr__(self) -> str:
        return f"Arm(name={self.name!r}, dofs={self.dofs})"

    @property
    def name(self) -> str:
        """Model name."""
        return self._native.name

    @property
    def dofs(self) -> int:
        """Number of movable joints."""
        return self._native.dofs

    @property
    def joint_names(self) -> list[str]:
        """Joint names, base to flange."""
        return self._native.joint_names

    @property
    def link_names(self) -> list[str]:
        """Link names, base (0) to last."""
        return self._native.link_names

    @property
    def joint_limits(self) -> dict[str, npt.NDArray[np.float64]]:
        """Dict of arrays: position_min, position_max [rad], velocity_max [rad/s],
        acceleration_max [rad/s^2], jerk_max [rad/s^3], effort_max [N m]."""
        return self._native.joint_limits

    @property
    def capsules(self) -> list[tuple[int, npt.NDArray[np.float64], npt.NDArray[np.float64], float]]:
        """Collision capsules: (link_index, a_in_link, b_in_link, radius_m)."""
        return self._native.capsules

    @property
    def link_masses(self) -> npt.NDArray[np.float64]:
        """Link masses [kg], base (0) to last."""
        return self._native.link_masses

    def urdf(self) -> str:
        """URDF text of this model."""
        return self._native.urdf()

    def mjcf(self) -> str:
        """MJCF text of this model (MuJoCo: position actuators, capsule geoms, radians)."""
        return self._native.mjcf()

    def fk(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``base_from_flange`` (4, 4) at joint positions ``q`` (dofs,)."""
        return self._native.fk(q)

    def link_poses(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``base_from_link`` for links 0..dofs, then ``base_from_flange``: (dofs + 2, 4, 4)."""
        return self._native.link_poses(q)

    def jacobian(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Geometric Jacobian (6, dofs): flange-origin linear velocity, then angular velocity,
        both in the base frame."""
        return self._native.jacobian(q)

    def jdot_qdot(self, q: npt.ArrayLike, qdot: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``Jdot(q, qdot) @ qdot`` (6,): the flange acceleration when ``qddot = 0``."""
        return self._native.jdot_qdot(q, qdot)

    def manipulability(self, q: npt.ArrayLike) -> float:
        """Yoshikawa manipulability ``sqrt(det(J J^T))`` (0 at a singularity)."""
        return self._native.manipulability(q)

    def ik(
        self,
        base_from_target: npt.ArrayLike,
        q_seed: npt.ArrayLike,
        *,
        position_tolerance_m: float = 1e-6,
        rotation_tolerance_rad: float = 1e-5,
        max_iterations: int = 200,
        return_info: bool = False,
    ) -> npt.NDArray[np.float64] | tuple[npt.NDArray[np.float64], IkInfo]:
        """Joint positions (dofs,) inside the limits that put the flange at ``base_from_target``
        (4, 4) within the tolerances, starting from ``q_seed``.

        Raises :class:`lissom.IkError` (attributes ``kind``, ``iterations``,
        ``position_error_m``, ``rotation_error_rad``) when the target is not reached: it never
        returns a configuration outside the tolerances. With ``return_info=True`` returns
        ``(q, IkInfo)``.
        """
        q, iterations, position_error_m, rotation_error_rad = self._native.ik(
            base_from_target,
            q_seed,
            position_tolerance_m=position_tolerance_m,
            rotation_tolerance_rad=rotation_tolerance_rad,
            max_iterations=max_iterations,
        )
        if return_info:
            return q, IkInfo(iterations, position_error_m, rotation_error_rad)
        return q

    def velocity_ik(
        self,
        q: npt.ArrayLike,
        twist: npt.ArrayLike,
        *,
        singular_value_threshold: float = 0.05,
        damping_max: float = 0.05,
        joint_centering_gain_per_s: float = 0.0,
    ) -> tuple[npt.NDArray[np.float64], dict[str, float]]:
        """Joint velocities (dofs,) for a flange twist (6,) = (linear, angular) in the base frame.

        Damped least squares with damping only below ``singular_value_threshold`` (Chiaverini).
        Returns ``(qdot, info)`` with info keys manipulability, min_singular_value, damping.
        """
        return self._native.velocity_ik(
            q,
            twist,
            singular_value_threshold=singular_value_threshold,
            damping_max=damping_max,
            joint_centering_gain_per_s=joint_centering_gain_per_s,
        )

    def acceleration_ik(
        self,
        q: npt.ArrayLike,
        qdot: npt.ArrayLike,
        acceleration: npt.ArrayLike,
        *,
        singular_value_threshold: float = 0.05,
        damping_max: float = 0.05,
    ) -> tuple[npt.NDArray[np.float64], dict[str, float]]:
        """Joint accelerations (dofs,) for a flange acceleration (6,): ``J^#(a - Jdot qdot)``."""
        return self._native.acceleration_ik(
            q,
            qdot,
            acceleration,
            singular_value_threshold=singular_value_threshold,
            damping_max=damping_max,
        )


def lwr4() -> Arm:
    """The KUKA LWR-IV (the paper's arm)."""
    return Arm(_native.lwr4())


def iiwa7() -> Arm:
    """The KUKA LBR iiwa 7 R800."""
    return Arm(_native.iiwa7())


def from_urdf(path_or_text: str | os.PathLike[str]) -> Arm:
    """A serial arm from a URDF file path or URDF text (text if it starts with ``<``)."""
    if isinstance(path_or_text, os.PathLike):
        text = os.fspath(path_or_text)
        with open(text, encoding="utf-8") as f:
            return Arm(_native.robot_from_urdf(f.read()))
    if not isinstance(path_or_text, str):
        raise InvalidInputError(f"path_or_text must be a str or path, got {type(path_or_text).__name__}")
    if path_or_text.lstrip().startswith("<"):
        return Arm(_native.robot_from_urdf(path_or_text))
    with open(path_or_text, encoding="utf-8") as f:
        return Arm(_native.robot_from_urdf(f.read()))
