"""lissom: fast, safe, reactive jerk-limited trajectory control for robot arms.

Subpackages:

* :mod:`lissom.otg` -- time-optimal, jerk-limited online trajectory generation.
* :mod:`lissom.cartesian` -- jerk-limited trajectories on a tool pose toward a moving target pose.
* :mod:`lissom.robot` -- robot models (KUKA LWR-IV, iiwa 7, URDF), FK, Jacobian and IK.
* :mod:`lissom.frames` -- named transforms, SO(3)/SE(3), frame graph, motion in moving frames.
* :mod:`lissom.tracking` -- Kalman filters for a target's position and pose.
* :mod:`lissom.collision` -- arm, obstacles and person as capsules/boxes; distances, swept checks.
* :mod:`lissom.planner` -- RRT-Connect joint-space paths and jerk-limited timing through them.

Errors: every lissom error is a :class:`LissomError`. Bad input raises
:class:`InvalidInputError`, which is also a :class:`ValueError`; a valid problem without a
solution raises :class:`PlanningError`.
"""

from lissom import cartesian, collision, controller, frames, otg, planner, robot, tracking
from lissom._native import IkError, InvalidInputError, LissomError, PlanningError, __version__
from lissom.controller import Controller, ControllerConfig

__all__ = [
    "Controller",
    "ControllerConfig",
    "IkError",
    "InvalidInputError",
    "LissomError",
    "PlanningError",
    "__version__",
    "cartesian",
    "collision",
    "controller",
    "frames",
    "otg",
    "planner",
    "robot",
    "tracking",
]
