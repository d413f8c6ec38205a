"""The reactive trajectory controller (He, Sidobre and Zhao 2015): one ``step`` per cycle.

>>> import numpy as np
>>> from lissom import robot
>>> from lissom.controller import Controller, ControllerConfig
>>> arm = robot.lwr4()
>>> q0 = np.array([0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0])
>>> ctl = Controller(ControllerConfig(robot=arm, q0=q0, cycle_s=0.01))
>>> ctl.track()                       # one mode-1 primitive: follow the tracked object
>>> cmd = ctl.step(Observation(t_s=0.0, q=q0, qd=np.zeros(7),
...                            vision=[(0.0, [-0.5, -0.1, 0.5])]))
>>> cmd.state, cmd.mode
('executing', 'target_tracking')

Time comes in the observation (``t_s``); nothing reads a clock. Commands keep the joint
position, velocity, acceleration and jerk limits. Bad numbers in an observation are not
exceptions: they are faults with a status code (``cmd.status`` starts with ``"fault_"``) and a
safe stop, latched until :meth:`Controller.reset`.

Mode 3 at a future time: between two cycles ask :meth:`Controller.predict_switch_state` for
the state at ``t1``, plan from it, and send the plan in the next observation with the returned
``plan_t1_s``; the controller continues what the arm is doing until then and switches there
without a jump in position, velocity or acceleration.

With ``ControllerConfig(planner=PlannerConfig(...))`` :meth:`Controller.replan` plans a
collision-free joint path (RRT-Connect with shortcutting, :mod:`lissom.planner`) from the
commanded state, at rest, around the static obstacles of ``PlannerConfig.world`` and the
person as last perceived, timed through its waypoints; pass the result as ``new_plan``.

Statuses: ``idle``, ``executing``, ``done``, ``suspended``, ``replanning``, the stops
``stop_external_torque`` and ``stop_collision_predicted``, and the faults ``fault_non_finite``,
``fault_late_cycle``, ``fault_missed_cycle``, ``fault_time_not_increasing``,
``fault_plan_limits``, ``fault_plan_start``, ``fault_observation_shape``,
``fault_following_error``, ``fault_plan_too_long``, ``fault_internal``,
``fault_plan_time_past``, ``fault_not_arrived``. ``done`` means arrived: the last joint
segment finishes with the arm within 1 mrad of its end, not when its time is used up.
Supervisor states: ``idle``, ``executing``, ``suspended``, ``stopping``, ``stopped``,
``replanning``, ``done``. Modes: ``target_tracking`` (1), ``trajectory_tracking`` (2),
``trajectory_switch`` (3).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from lissom import _native
from lissom._native import ControllerCommand, JointPlan
from lissom._native import Human as NativeHuman
from lissom.collision import Margins, World
from lissom.robot import Arm

__all__ = [
    "Controller",
    "ControllerCommand",
    "ControllerConfig",
    "Human",
    "JointPlan",
    "NativeHuman",
    "Observation",
    "PlannerConfig",
    "SegmentationConfig",
]


@dataclass(frozen=True)
class PlannerConfig:
    """The real planner as the controller's replanner (``lissom_planner::PlannerReplanner``
    over RRT-Connect with shortcutting): what :meth:`Controller.replan` uses.

    ``world`` holds the static obstacles (boxes, capsules, world frame) and the arm's placement
    (``world_from_base``); ``None`` plans with no static obstacle, the arm at the origin. The
    person comes from the controller's observations (base frame). ``margins.human_m`` is kept
    from the person (``offering_margin_m`` from the offering arm), ``margins.obstacle_m`` from
    the obstacles. ``seed``, ``max_iterations``,
    ``step_rad``, ``shortcut_iterations`` configure RRT-Connect; ``timing``, ``speed_scale``
    (of the velocity limits; accelerations by its square, jerks by its cube) and
    ``check_step_s`` the timing through the waypoints (:func:`lissom.planner.time_parameterize`).
    Bad values raise :class:`lissom.InvalidInputError` naming the field.
    """

    world: World | None = None
    seed: int = 0
    max_iterations: int = 5000
    step_rad: float = 0.3
    shortcut_iterations: int = 200
    margins: Margins = field(default_factory=Margins)
    timing: Literal["pass_through", "stop_at_each"] = "pass_through"
    speed_scale: float = 0.5
    check_step_s: float = 0.05
    offering_margin_m: float | None = None
    """Margin from the offering arm (capsules of kind ``"offering"``) [m]; ``None``: the
    human margin. A hand-over's goal lies next to that arm, closer than the person's margin."""


@dataclass(frozen=True)
class SegmentationConfig:
    """How a main trajectory sent with its object position (``Observation.object_in_base``) is
    cut into the paper's three primitives (``None`` keeps the controller's default):

    * cut 1 where the flange's safety cost reaches ``interaction_cost`` (0.1): before it a
      joint segment in the robot frame;
    * cut 2 where the flange comes within ``grasp_distance_m`` (0.15 m) of the object: until
      then mode 1 tracks the entry point (fixed in the object frame) until within
      ``entry_tolerance_m`` (0.02 m) and ``entry_speed_m_s`` (0.05 m/s) of it;
    * the grasp approach, a Cartesian trajectory from the entry point to the main
      trajectory's end in the object frame, followed in that moving frame (mode 2) at
      ``approach_limit_fraction`` (0.4) of the Cartesian limits.
    """

    interaction_cost: float | None = None
    grasp_distance_m: float | None = None
    approach_limit_fraction: float | None = None
    entry_tolerance_m: float | None = None
    entry_speed_m_s: float | None = None


def _check_planner_config(p: PlannerConfig) -> None:
    def bad(name: str, value: object, why: str) -> _native.InvalidInputError:
        err = _native.InvalidInputError(f"planner.{name} = {value!r} {why}")
        err.field = f"planner.{name}"
        return err

    if not isinstance(p, PlannerConfig):
        raise bad("", p, "must be a lissom.controller.PlannerConfig")
    if p.world is not None and not isinstance(p.world, World):
        raise bad("world", p.world, "must be a lissom.collision.World or None")
    for name in ("seed", "max_iterations", "shortcut_iterations"):
        value = getattr(p, name)
        if isinstance(value, bool) or not isinstance(value, int) or value < 0 or value >= 2**63:
            raise bad(name, value, "must be a non-negative integer")
    if p.timing not in ("pass_through", "stop_at_each"):
        raise bad("timing", p.timing, "must be 'pass_through' or 'stop_at_each'")
    if not isinstance(p.margins, Margins):
        raise bad("margins", p.margins, "must be a lissom.collision.Margins")
    for name in ("step_rad", "speed_scale", "check_step_s"):
        value = getattr(p, name)
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise bad(name, value, "must be a finite number")


@dataclass(frozen=True)
class ControllerConfig:
    """What a :class:`Controller` is built from. ``None`` keeps the documented default.

    ``robot`` is a :class:`lissom.robot.Arm` (its joint limits are the command limits),
    ``q0`` the starting joint positions, ``cycle_s`` the control period. Cartesian limits of
    modes 1 and 2 (defaults 0.4 m/s, 1 m/s^2, 5 m/s^3), thresholds (the separation terms
    below, external torque per joint, default 15% of the torque limit) and timeouts (target
    lost after ``target_lost_s`` = 0.3 s, MaxLoop after ``max_suspended_s`` = 5 s suspended or
    ``max_primitive_s`` = 30 s in one primitive).

    Speed and separation monitoring (ISO/TS 15066) is the stop: every cycle the arm's motion
    continued one cycle and then braked at the full limits must stay clear of each person
    capsule grown by how far it can move in ``age + reaction_s + cycle_s + t_stop``, plus
    ``stop_clearance_m``: from its measured speed (for the offering arm, kind ``"offering"``,
    at least ``offering_speed_m_s`` = 0.5 m/s) at most at ``limb_acceleration_m_s2`` = 10 m/s^2
    (``body_acceleration_m_s2`` = 4 m/s^2 for kind ``"body"``), and never farther than at ISO
    13855's ``limb_speed_m_s`` = 2.0 m/s (``body_speed_m_s`` = 1.6 m/s); ``age`` the
    person observation's age (cycle time minus ``Human.t_s``, the capture time), ``reaction_s``
    = 0.01 s, ``t_stop`` the brake's duration and ``stop_clearance_m`` = 0.05 m the constant
    ``C + Z_d + Z_r``. The slow-down keeps ``slow_clearance_m`` = 0.03 m of that slack: it
    limits the joint speeds to those whose brake fits. Hand-over: while the tool moves at most
    ``handover_speed_m_s`` = 0.25 m/s within ``handover_zone_m`` = 0.45 m of the capsules of
    kind ``"offering"``, the gripper (the last ``gripper_links`` = 4 links, with
    ``tool_capsules``: ``(a, b, radius)`` in the flange frame) keeps only
    ``handover_clearance_m`` = 0.01 m from them and ``stop_clearance_m`` from the body; every
    other link, and the gripper against the other limbs, keeps the full separation; within the
    zone the tool is slowed to that speed. A stop for a predicted collision that lasts
    ``backoff_after_s`` = 1 s with the person still too close but not closing in (nothing coming
    closer to the flange faster than ``backoff_closing_m_s`` = 0.05 m/s), and not pressing on
    the arm, backs the arm off up the gradient of its clearance at ``backoff_speed_m_s`` until
    the separation is clear; off by default (0; see ``lissom_controller::SeparationConfig``).
    """

    robot: Arm
    q0: npt.ArrayLike
    cycle_s: float = 0.01
    cartesian_velocity_max_m_s: float | None = None
    cartesian_acceleration_max_m_s2: float | None = None
    cartesian_jerk_max_m_s3: float | None = None
    stop_clearance_m: float | None = None
    slow_clearance_m: float | None = None
    external_torque_n_m: Sequence[float] | None = None
    target_lost_s: float | None = None
    max_suspended_s: float | None = None
    max_primitive_s: float | None = None
    measurement_noise_m: float | None = None
    process_noise: float | None = None
    tracker_model: str | None = None
    planner: PlannerConfig | None = None
    limb_speed_m_s: float | None = None
    body_speed_m_s: float | None = None
    offering_speed_m_s: float | None = None
    limb_acceleration_m_s2: float | None = None
    body_acceleration_m_s2: float | None = None
    backoff_after_s: float | None = None
    backoff_closing_m_s: float | None = None
    backoff_speed_m_s: float | None = None
    reaction_s: float | None = None
    handover_speed_m_s: float | None = None
    handover_clearance_m: float | None = None
    handover_zone_m: float | None = None
    tool_capsules: Sequence[tuple[npt.ArrayLike, npt.ArrayLike, float]] | None = None
    gripper_links: int | None = None
    segmentation: SegmentationConfig | None = None


@dataclass
class Human:
    """The person, in the robot base frame: head, gaze direction, the shoulder of the arm that
    takes part, body capsules ``(a, b, radius)`` or ``(a, b, radius, kind)`` and whether they
    attend (``None``: from gaze). ``kind`` is ``"limb"`` (the default: 2.0 m/s standard
    approach speed), ``"body"`` (1.6 m/s) or ``"offering"`` (the hand and forearm holding the
    object, which the gripper may approach slowly). ``t_s`` is the capture time: the controller's
    separation grows with the observation's age."""

    t_s: float
    head: npt.ArrayLike
    gaze: npt.ArrayLike
    shoulder: npt.ArrayLike
    capsules: Sequence[
        tuple[npt.ArrayLike, npt.ArrayLike, float] | tuple[npt.ArrayLike, npt.ArrayLike, float, str]
    ] = ()
    looking: bool | None = None

    def native(self) -> NativeHuman:
        """This person converted once into the controller's own form (:class:`NativeHuman`,
        built from ``(k, 3)`` arrays): pass it as ``Observation.human`` for as many cycles as it
        is the newest perception, and no cycle converts it again."""
        caps = self.capsules
        return NativeHuman(
            self.t_s,
            self.head,
            self.gaze,
            self.shoulder,
            np.array([c[0] for c in caps], float).reshape(-1, 3),
            np.array([c[1] for c in caps], float).reshape(-1, 3),
            np.array([c[2] for c in caps], float),
            [str(c[3]) if len(c) > 3 else "limb" for c in caps],
            self.looking,
        )

    def as_dict(self) -> dict:
        return {
            "t_s": self.t_s,
            "head": np.asarray(self.head, float),
            "gaze": np.asarray(self.gaze, float),
            "shoulder": np.asarray(self.shoulder, float),
            "capsules": [
                (
                    np.asarray(c[0], float),
                    np.asarray(c[1], float),
                    float(c[2]),
                    str(c[3]) if len(c) > 3 else "limb",
                )
                for c in self.capsules
            ],
            "looking": self.looking,
        }


@dataclass
class Observation:
    """One cycle's input: time, measured joints, optional external torques, the object
    measurements ``(capture_t_s, [x, y, z])`` that arrived since the last cycle, the person,
    and optionally a new main trajectory to switch to at ``plan_t1_s`` (mode 3), with the object
    position used to segment it into primitives. ``human`` is a :class:`Human` or the same
    person prebuilt from arrays (:class:`NativeHuman`, see :meth:`Human.native`); float64 numpy
    arrays are read in place (no copy into lists)."""

    t_s: float
    q: npt.ArrayLike
    qd: npt.ArrayLike
    tau_ext: npt.ArrayLike | None = None
    vision: Sequence[tuple[float, npt.ArrayLike]] = field(default_factory=list)
    human: Human | NativeHuman | None = None
    new_plan: JointPlan | None = None
    plan_t1_s: float | None = None
    object_in_base: npt.ArrayLike | None = None


class Controller:
    """The controller. ``step(observation) -> ControllerCommand`` (``q``, ``qd``, ``qdd``,
    ``status``, ``status_code``, ``state``, ``mode``, ``primitive``, ``last_event``,
    ``speed_factor``, ``clearance_m``, ``separation_slack_m``, ``handover_slack_m``,
    ``replan_requested``, ``target``, ``step_ns``)."""

    def __init__(self, config: ControllerConfig) -> None:
        c = config
        self.config = config
        self._native = _native.Controller(
            c.robot._native,
            np.asarray(c.q0, float).tolist(),
            c.cycle_s,
            cartesian_velocity_max_m_s=c.cartesian_velocity_max_m_s,
            cartesian_acceleration_max_m_s2=c.cartesian_acceleration_max_m_s2,
            cartesian_jerk_max_m_s3=c.cartesian_jerk_max_m_s3,
            stop_clearance_m=c.stop_clearance_m,
            slow_clearance_m=c.slow_clearance_m,
            external_torque_n_m=None if c.external_torque_n_m is None else list(c.external_torque_n_m),
            target_lost_s=c.target_lost_s,
            max_suspended_s=c.max_suspended_s,
            max_primitive_s=c.max_primitive_s,
            measurement_noise_m=c.measurement_noise_m,
            process_noise=c.process_noise,
            tracker_model=c.tracker_model,
            limb_speed_m_s=c.limb_speed_m_s,
            body_speed_m_s=c.body_speed_m_s,
            offering_speed_m_s=c.offering_speed_m_s,
            limb_acceleration_m_s2=c.limb_acceleration_m_s2,
            body_acceleration_m_s2=c.body_acceleration_m_s2,
            backoff_after_s=c.backoff_after_s,
            backoff_closing_m_s=c.backoff_closing_m_s,
            backoff_speed_m_s=c.backoff_speed_m_s,
            reaction_s=c.reaction_s,
            handover_speed_m_s=c.handover_speed_m_s,
            handover_clearance_m=c.handover_clearance_m,
            handover_zone_m=c.handover_zone_m,
            tool_capsules=None
            if c.tool_capsules is None
            else [
                (np.asarray(a, float).tolist(), np.asarray(b, float).tolist(), float(r))
                for a, b, r in c.tool_capsules
            ],
            gripper_links=c.gripper_links,
        )
        if c.segmentation is not None:
            g = c.segmentation
            self._native.set_segmentation(
                interaction_cost=g.interaction_cost,
                grasp_distance_m=g.grasp_distance_m,
                approach_limit_fraction=g.approach_limit_fraction,
                entry_tolerance_m=g.entry_tolerance_m,
                entry_speed_m_s=g.entry_speed_m_s,
            )
        if c.planner is not None:
            p = c.planner
            _check_planner_config(p)
            m = p.margins
            self._native.set_planner(
                None if p.world is None else p.world._native,
                seed=p.seed,
                max_iterations=p.max_iterations,
                step_rad=float(p.step_rad),
                shortcut_iterations=p.shortcut_iterations,
                human_margin_m=m.human_m,
                obstacle_margin_m=m.obstacle_m,
                self_margin_m=m.self_m,
                max_bisections=m.max_bisections,
                pass_through=p.timing == "pass_through",
                speed_scale=float(p.speed_scale),
                check_step_s=float(p.check_step_s),
                offering_margin_m=p.offering_margin_m,
            )

    def step(self, observation: Observation) -> ControllerCommand:
        o = observation
        # The binding reads numpy arrays, the vision list and the Human in place: no Python
        # conversion per cycle (the adapter's cost is part of the control cycle's budget).
        return self._native.step(
            o.t_s,
            o.q,
            o.qd,
            tau_ext=o.tau_ext,
            vision=o.vision,
            human=o.human,
            new_plan=o.new_plan,
            plan_t1_s=o.plan_t1_s,
            object_in_base=o.object_in_base,
        )

    def track(self, offset: npt.ArrayLike | None = None, stop_distance_m: float | None = None) -> None:
        """Load one mode-1 primitive that follows the tracked object (plus ``offset``)."""
        self._native.track(None if offset is None else np.asarray(offset, float), stop_distance_m)

    def plan_waypoints(self, waypoints: npt.ArrayLike, speed_fraction: float = 0.5) -> JointPlan:
        """A jerk-limited rest-to-rest plan through joint-space waypoints (N, dofs)."""
        return self._native.plan_waypoints(np.asarray(waypoints, float), speed_fraction)

    def plan_from(
        self,
        *,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        qdd: npt.ArrayLike,
        goal_q: npt.ArrayLike,
        speed_fraction: float = 0.5,
    ) -> JointPlan:
        """One jerk-limited piece from the moving state ``(q, qd, qdd)`` to rest at ``goal_q``,
        within ``speed_fraction`` of the joint limits: plan from :meth:`predict_switch_state`'s
        state and send it with that ``plan_t1_s`` to switch to it at a future time (mode 3)."""
        return self._native.plan_from(
            np.asarray(q, float),
            np.asarray(qd, float),
            np.asarray(qdd, float),
            np.asarray(goal_q, float),
            speed_fraction,
        )

    def replan(self, goal_q: npt.ArrayLike, human: Human | NativeHuman | None = None) -> JointPlan:
        """A collision-free plan from the commanded state (which must be at rest) to ``goal_q``
        around the static obstacles and ``human`` (``None``: the person as last perceived),
        with the configured :class:`PlannerConfig`; send it as the next observation's
        ``new_plan``. Raises :class:`lissom.planner.PathPlanningError` subclasses when there
        is no path, :class:`lissom.InvalidInputError` for bad input or without a planner."""
        return self._native.replan(np.asarray(goal_q, float).tolist(), human)

    @property
    def has_planner(self) -> bool:
        """Whether :meth:`replan` is available (``ControllerConfig.planner`` was given)."""
        return self._native.has_planner

    def predict_switch_state(
        self, t1_s: float
    ) -> tuple[float, npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]] | None:
        """``(t1_s, q, qd, qdd)``: the state predicted at ``t1_s`` (rounded up to the cycle
        grid) for a plan sent in the next cycle with ``plan_t1_s`` = the returned time (mode 3);
        ``None`` before the first cycle or while stopping or stopped."""
        return self._native.predict_switch_state(float(t1_s))

    def reset(self) -> None:
        """Clear a latched fault or stop; the next cycle starts from the measured state."""
        self._native.reset()

    def events(self) -> list[tuple[float, str, int]]:
        """The event log, oldest first: ``(t_s, kind, detail)``."""
        return self._native.events()

    @property
    def status(self) -> str:
        return self._native.status

    @property
    def state(self) -> str:
        return self._native.state

    @property
    def mode(self) -> str | None:
        return self._native.mode

    @property
    def active_primitive(self) -> int | None:
        return self._native.active_primitive

    @property
    def last_event(self) -> tuple[float, str, int] | None:
        return self._native.last_event
