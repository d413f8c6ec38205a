"""Rigid transforms, SO(3)/SE(3) maps, a time-stamped frame graph, and motion in moving frames.

Naming: a transform is ``a_from_b`` (4x4) and maps coordinates in ``b`` to ``a``:
``point_in_robot = robot_from_camera @ point_in_camera``, so chains read right to left:
``world_from_robot @ robot_from_camera @ camera_from_object @ object_from_grasp``.

Moving task frames (control mode 2 of the paper): a trajectory is defined in the object frame
while the object moves. :func:`point_in_parent` gives a point's position, velocity and
acceleration in the parent (robot) frame from its motion relative to the moving frame and the
frame's pose, twist and acceleration::

    p = o + r,  r = R p_f
    v = v_o + w x r + R v_f
    a = a_o + alpha x r + w x (w x r) + 2 w x (R v_f) + R a_f

:func:`point_in_frame` is its inverse and :func:`compose_motion` chains moving frames.
Velocities and accelerations of a frame are of its origin, and angular rates are expressed
in the parent frame. Units: m, s, rad.

>>> from lissom import frames
>>> graph = frames.FrameGraph(max_extrapolation_s=0.02)
>>> graph.add_root("robot")
>>> graph.add_stamped("camera", "robot")
>>> graph.set_transform("camera", 0.0, robot_from_camera)      # doctest: +SKIP
>>> graph.lookup("robot", "camera", 0.0)                         # doctest: +SKIP

Lookups that cannot be answered raise :class:`FrameLookupError` (``kind``: "disconnected",
"time_out_of_range", "no_data"); bad values, names or non-increasing stamps raise
:class:`lissom.InvalidInputError`.
"""

from __future__ import annotations

from lissom import _native
from lissom._native import (
    FRAME_HISTORY_LEN,
    MAX_FRAMES,
    FrameLookupError,
    compose_motion,
    point_in_frame,
    point_in_parent,
    se3_exp,
    se3_log,
    so3_exp,
    so3_left_jacobian,
    so3_log,
)

__all__ = [
    "FRAME_HISTORY_LEN",
    "MAX_FRAMES",
    "FrameGraph",
    "FrameLookupError",
    "compose_motion",
    "point_in_frame",
    "point_in_parent",
    "se3_exp",
    "se3_log",
    "so3_exp",
    "so3_left_jacobian",
    "so3_log",
]


class FrameGraph(_native.FrameGraph):
    """A fixed-capacity tree of named frames (at most ``MAX_FRAMES``).

    ``add_root(name)``, ``add_static(name, parent, parent_from_frame)``,
    ``add_stamped(name, parent)``, ``set_transform(name, t_s, parent_from_frame)`` (stamps
    strictly increasing; the last ``FRAME_HISTORY_LEN`` are kept and interpolated),
    ``set_static(name, parent_from_frame)``, ``lookup(a, b, t_s) -> a_from_b``,
    ``parent(name)``.
    """

    __slots__ = ()
