"""What drives the arm in the simulation: any object with ``step(observation) -> command``.

The simulation builds an :class:`Observation` every control cycle (everything in the arm's
base frame ``arm``) and sends the :class:`Command`'s joint state to the servos. Two kinds of
driver plug in:

* :class:`ReactiveDriver`, built in: a small supervisor (approach by target tracking, grasp in
  the object frame, hold, retreat; suspend when the person looks away or the target is lost,
  stop when a body part comes too close or a joint torque says contact, give up when the hand
  stays out of reach) over Cartesian IK and the joint-space jerk-limited generator. Its
  options make the baselines: ``estimator="raw"`` tracks the raw vision without the Kalman
  filter, ``target_motion="at_rest"`` replans to the target as if it were at rest each cycle
  (servo-style smoothing).
* :class:`lissom.sim.task.ControllerDriver`, the hand-over task on ``lissom.Controller`` (the
  project's reactive controller): the driver of ``lissom handover``; the built-in one is the
  baselines' (raw vision, servo).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np
import numpy.typing as npt

from lissom import otg, tracking
from lissom.robot import Arm
from lissom.sim.geometry import RobotCapsules, capsule_distances, norm
from lissom.sim.grasp import GraspGeometry, tool_pose

__all__ = [
    "Command",
    "Driver",
    "DriverConfig",
    "Observation",
    "PerceivedPerson",
    "PersonCapsules",
    "ReactiveDriver",
    "VisionMeasurement",
    "grasp_geometry",
    "make_driver",
    "tool_pose",
]

F64 = npt.NDArray[np.float64]


@dataclass(frozen=True)
class VisionMeasurement:
    """An object position measured by the camera, stamped with its capture time."""

    t_s: float
    position: F64


@dataclass(frozen=True)
class PersonCapsules:
    """The person's body as capsules: ends ``a``, ``b`` ``(k, 3)``, radii ``(k,)`` and, per
    capsule, ``offering`` for the hand and forearm holding the object; ``names`` label the rows.
    Arrays, not one object per body part: drivers compute distances on all of them at once."""

    names: tuple[str, ...]
    a: F64
    b: F64
    radius_m: F64
    offering: npt.NDArray[np.bool_]

    def index(self, name: str) -> int:
        return self.names.index(name)


@dataclass(frozen=True)
class PerceivedPerson:
    """The person as the camera saw it at its capture time ``t_s`` (delivered ``latency_s``
    later): head, gaze and capsules, in the ``arm`` frame."""

    t_s: float
    head: F64
    gaze: F64
    person: PersonCapsules


@dataclass(frozen=True)
class Observation:
    """What the arm's computer knows at ``t_s``. Positions in the ``arm`` frame (the LWR-IV's
    base), joint values in rad, rad/s, N m."""

    t_s: float
    q: F64
    qd: F64
    tau_ext: F64
    measurements: tuple[VisionMeasurement, ...]
    head: F64
    gaze: F64
    person: PersonCapsules
    grasped: bool
    released: bool
    perceived: PerceivedPerson | None = None
    """The person as perception delivered it (late, and not during dropouts); ``None`` before
    the first delivery. ``person``, ``head`` and ``gaze`` are the simulator's truth now."""


@dataclass
class Command:
    """The desired joint state for the next cycle, the gripper, and what the driver is doing."""

    q: F64
    qd: F64
    qdd: F64
    jerk: F64
    gripper_closed: bool
    state: str
    mode: str
    primitive: str
    target_estimate: F64 | None = None
    events: list[tuple[str, str]] = field(default_factory=list)
    frame: str = ""
    """The active primitive's task frame (``"robot"``, ``"object"``; empty when none)."""
    speed_factor: float = 1.0
    """The time law's speed factor ``ds/dt`` (1: as planned)."""
    cost: float = 0.0
    """The combined cost (the paper's cost maps) at the tool [0, 1]."""
    separation_slack_m: float = math.inf
    """Speed and separation monitoring's slack beyond the protective distance [m]."""
    controller_step_ns: int | None = None
    """Time inside the Rust ``Controller::step`` this cycle [ns]; None for Python drivers."""


class Driver(Protocol):
    """Anything that turns an observation into a command once per control cycle."""

    name: str

    def step(self, observation: Observation) -> Command: ...


@dataclass(frozen=True)
class DriverConfig:
    """Thresholds and limits of the built-in driver (SI units)."""

    speed_scale: float = 0.6
    """Fraction of the joint velocity/acceleration/jerk limits used near the person."""
    stop_scale: float = 0.95
    """Fraction of the limits used by a stop (the fastest stop within the limits)."""
    approach_tilt_rad: float = 0.8
    """The gripper's axis points this far down from horizontal (see :func:`tool_pose`)."""
    pregrasp_offset_m: float = 0.12
    pregrasp_tolerance_m: float = 0.03
    grasp_tolerance_m: float = 0.012
    grasp_speed_m_s: float = 0.12
    look_away_rad: float = math.radians(40.0)
    look_back_rad: float = math.radians(30.0)
    stop_distance_m: float = 0.1
    hand_clearance_m: float = 0.01
    """The arm stops when it comes this close to the offering hand or forearm."""
    resume_distance_m: float = 0.2
    resume_after_s: float = 0.5
    stop_lookahead_s: float = 0.25
    torque_limit_nm: float = 15.0
    lost_after_s: float = 0.4
    unreachable_timeout_s: float = 3.0
    measurement_noise_m: float = 0.005
    estimator_model: str = "imm"
    """The built-in driver's Kalman filter (:class:`lissom.tracking.PositionTracker` model).
    The IMM's default bank tracks the hand better than one constant-velocity filter (0.02
    m^2/s^3) in every shipped scenario: RMS error of the estimate while tracking 2 % (nominal)
    to 65 % (intrusion) lower (python/tests/test_sim_driver.py checks two). The controller's
    own tracker is ``controller_tracker_model``."""
    process_noise: float = 0.02
    """Process noise of a constant-velocity tracker (the built-in driver's with
    ``estimator_model="constant_velocity"``, and the controller's with that model) [m^2/s^3]."""
    synchronization: str = "none"
    """Joint synchronization of the tracking OTG. With a moving target, time synchronization
    makes joints with a short move wait by moving away and back; each joint on its own time
    tracks without such detours."""
    cartesian_max_velocity_m_s: float = 0.3
    cartesian_max_acceleration_m_s2: float = 1.0
    cartesian_max_jerk_m_s3: float = 5.0
    reach_switch_m: float = 0.04
    reach_switch_rad_s: float = 0.3
    guard_resync_m: float = 0.06
    """Segment 1 (joint move) hands over to target tracking this close to the pre-grasp point."""
    ik_seed_q: tuple[float, ...] = (0.4, -0.4, 0.2, 1.2, -0.1, -0.9, 0.1)
    """A second IK seed (arm reaching forward) for when the last solution is a bad start."""
    guard_scale: float = 0.9
    """Fraction of the joint limits the joint guard allows while tracking."""
    reach_fraction: float = 0.93
    """Targets are kept where the wrist centre is at most this fraction of the arm's full
    stretch from the shoulder."""
    reach_tolerance_m: float = 0.03
    """A target further than this beyond that reach counts as unreachable."""
    match_velocity_in_m: float = 0.02
    match_velocity_out_m: float = 0.08
    """The tool point matches the target's velocity fully within ``match_velocity_in_m`` of it,
    not at all beyond ``match_velocity_out_m`` (linear in between)."""
    guard_gain_1_s: float = 2.0
    """Position feedback of the joint guard: joint velocity added per rad of lag behind the IK
    solution [1/s]."""
    home_q: tuple[float, ...] = (0.0, 0.0, 0.0, 1.9, 0.0, -1.2, 0.0)
    """The folded, upright rest pose the arm starts from and returns to [rad]."""
    planner: Literal["rrt_connect", "straight"] = "rrt_connect"
    """How the controller adapter plans its joint motions (the reach, home, after a stop):
    ``"rrt_connect"`` with the controller's real planner (``Controller.replan``: RRT-Connect
    with shortcutting around the table and the person, timed through its waypoints), falling
    back to the straight line when it finds no path; ``"straight"`` always the straight line
    (``Controller.plan_waypoints``)."""
    planner_human_margin_m: float = 0.12
    """Clearance the planner keeps from the person (the offering hand and forearm excluded, as
    for the clearance monitor); above ``stop_distance_m`` so that a plan does not run into a
    predicted-collision stop [m]."""
    planner_obstacle_margin_m: float = 0.03
    """Clearance the planner keeps from the table [m]."""
    planner_offering_margin_m: float = 0.04
    """Clearance the planner keeps from the offering arm [m]: above the hand-over's clearance
    of the gripper (``ControllerConfig.handover_clearance_m``, 1 cm), so that the reach does not
    brush the hand into a stop, and below the pre-grasp pose's distance to the hand."""
    separation_margin_m: float = 0.03
    """The controller's speed and separation constant term ``C + Z_d + Z_r``
    (``ControllerConfig.stop_clearance_m``): 3 cm, since the simulator gives the person's
    capsules exactly (the controller's default, 5 cm, is for a real body tracker). Every 2 cm
    is 10 ms of brake at the 2 m/s approach speed: 5 cm makes the hand-over miss the 20 s runs."""
    grasp_cut_m: float = 0.22
    """The controller's cut 2: where the flange comes this close to the object's centre the grasp
    approach in the object frame begins (``SegmentationConfig.grasp_distance_m``) [m]. The flange
    is about 0.26 m from it at the pre-grasp pose and 0.14 m at the grasp."""
    entry_tolerance_m: float = 0.05
    entry_speed_m_s: float = 0.3
    """The entry point counts as reached this close to it [m] and below this speed relative to
    it [m/s] (``SegmentationConfig``): the grasp approach that follows is defined in the object
    frame and starts from where the tool is, so the entry need not be tight, and the noisy
    estimate of a swaying object rarely grants the default 2 cm and 5 cm/s."""
    controller_tracker_model: str = "imm"
    """The controller's object tracker (``ControllerConfig.tracker_model``): the IMM bank follows
    a swaying hand with less lag than one constant-velocity filter, and the grasp closes on
    the tracking error."""
    retreat_speed_fraction: float = 0.3
    """The retreat's plan home keeps this fraction of the joint velocity, acceleration and jerk
    limits: it starts next to the person, where a faster plan's longer brake would stop it."""
    planner_seed: int = 1
    planner_speed_scale: float = 0.5
    """The planner's timing scales the velocity limits by this, accelerations by its square and
    jerks by its cube (``PlannerConfig.speed_scale``); 0.8 gives 0.8 / 0.64 / 0.51 of the
    limits, about as fast as the straight line at ``speed_scale`` = 0.6 of all three."""


class _Estimator:
    """The target's position and velocity from vision: Kalman-filtered or raw."""

    def __init__(self, kind: Literal["kalman", "raw"], config: DriverConfig) -> None:
        self.kind = kind
        self.config = config
        model = config.estimator_model
        self.tracker = tracking.PositionTracker(
            measurement_noise_m=config.measurement_noise_m,
            # The IMM's bank has its own noise levels.
            process_noise=None if model == "imm" else config.process_noise,
            model=model,
            lost_after_s=config.lost_after_s,
        )
        self.last: VisionMeasurement | None = None

    def update(self, measurements: tuple[VisionMeasurement, ...]) -> None:
        for m in measurements:
            if self.kind == "kalman":
                self.tracker.update(m.t_s, m.position)
            if self.last is None or m.t_s >= self.last.t_s:
                self.last = m

    def estimate(self, t_s: float) -> tuple[F64, F64] | None:
        """``(position, velocity)`` at ``t_s``, or None while there is no usable target."""
        if self.kind == "raw":
            if self.last is None or t_s - self.last.t_s > self.config.lost_after_s:
                return None
            return self.last.position, np.zeros(3)
        if self.tracker.status(t_s) != "tracking":
            return None
        p, v = self.tracker.predict(t_s)
        return p, v


class ReactiveDriver:
    """The built-in stand-in controller; see the module docs. ``name`` labels it in reports."""

    def __init__(
        self,
        arm: Arm,
        *,
        cycle_s: float,
        tcp_from_flange_m: float,
        config: DriverConfig | None = None,
        estimator: Literal["kalman", "raw"] = "kalman",
        target_motion: Literal["predicted", "at_rest"] = "predicted",
        name: str = "reactive",
    ) -> None:
        self.arm = arm
        self.name = name
        self.cycle_s = cycle_s
        self.config = config or DriverConfig()
        self.tcp_from_flange_m = tcp_from_flange_m
        self.target_motion = target_motion
        self.estimator = _Estimator(estimator, self.config)
        self.capsules = RobotCapsules(arm, tcp_from_flange_m)
        c = self.config
        self.geometry = grasp_geometry(arm, tcp_from_flange_m, c)
        self._within_reach = self.geometry.within_reach
        self._ik = self.geometry.ik
        self.tcp = self.geometry.tcp
        limits = arm.joint_limits
        self.vmax = np.asarray(limits["velocity_max"])
        self.amax = np.asarray(limits["acceleration_max"])
        self.jmax = np.asarray(limits["jerk_max"])
        self.q_home = np.array(self.config.home_q, dtype=float)
        self.generator = otg.Generator(dofs=arm.dofs, cycle_s=cycle_s)
        self.grasp_generator = otg.Generator(dofs=1, cycle_s=cycle_s)
        self.cart_generator = otg.Generator(dofs=3, cycle_s=cycle_s)
        cc = self.config
        self.cart_problem = otg.Problem(
            current_position=np.zeros(3),
            target_position=np.zeros(3),
            max_velocity=np.full(3, cc.cartesian_max_velocity_m_s),
            max_acceleration=np.full(3, cc.cartesian_max_acceleration_m_s2),
            max_jerk=np.full(3, cc.cartesian_max_jerk_m_s3),
            synchronization="none",
        )
        self.cartesian_active = False
        s = self.config.speed_scale
        self.problem = otg.Problem(
            current_position=self.q_home,
            target_position=self.q_home,
            max_velocity=self.vmax * s,
            max_acceleration=self.amax * s,
            max_jerk=self.jmax * s,
            synchronization=self.config.synchronization,
        )
        self.state = "waiting"
        self.primitive = "reach"
        self.mode = "target_tracking"
        self.cmd_q = self.q_home.copy()
        self.cmd_qd = np.zeros(arm.dofs)
        self.cmd_qdd = np.zeros(arm.dofs)
        self.q_ik_seed = self.q_home.copy()
        self.grasp_offset = np.array([self.config.pregrasp_offset_m])
        self.grasp_offset_rate = 0.0
        self.grasp_problem = self._grasp_problem()
        self.gripper_closed = False
        self.gripper_closed_s = 0.0
        self.suspend_cause = ""
        self.clear_since_s: float | None = None
        self.unreachable_since_s: float | None = None
        self.after_brake = "retreat"
        """What follows the "braking" phase: "retreat" or "aborting" (both plan home)."""
        self.started = False

    # ---- helpers ----

    def _grasp_problem(self) -> otg.Problem:
        c = self.config
        return otg.Problem(
            current_position=[c.pregrasp_offset_m],
            target_position=[0.0],
            max_velocity=[c.grasp_speed_m_s],
            max_acceleration=[0.5],
            max_jerk=[5.0],
        )

    def _body_distance(self, obs: Observation) -> float:
        """Smallest clearance from the arm (now and a little ahead) to the person: the surface
        distance to the body, and to the offering hand and forearm minus ``hand_clearance_m``
        added back to the stop distance (the arm must come close to those, but not touch)."""
        c = self.config
        now = self.capsules.at(self.cmd_q)
        ahead = self.capsules.at(self.cmd_q + self.cmd_qd * c.stop_lookahead_s)
        a0, a1, ar = (np.concatenate([x, y]) for x, y in zip(now, ahead, strict=True))
        person = obs.person
        d = capsule_distances(a0, a1, ar, person.a, person.b, person.radius_m)
        offering = person.offering
        # The gripper (the last three capsules of each set) must reach the object just above
        # the hand; the links behind it must not touch the hand or forearm.
        k = len(now[2])
        links = np.ones(2 * k, dtype=bool)
        links[k - 3 : k] = False
        links[2 * k - 3 :] = False
        body = float(d[:, ~offering].min()) if (~offering).any() else math.inf
        hand = float(d[links][:, offering].min()) if offering.any() else math.inf
        # Express the hand clearance on the body's scale so one threshold decides.
        return min(body, hand - c.hand_clearance_m + c.stop_distance_m)

    def _set_limits(self, scale: float) -> None:
        self.problem.max_velocity = self.vmax * scale
        self.problem.max_acceleration = self.amax * scale
        self.problem.max_jerk = self.jmax * scale

    def _brake(self, scale: float) -> None:
        p = self.problem
        p.control_interface = "velocity"
        self._set_limits(scale)
        p.target_velocity = np.zeros(self.arm.dofs)
        p.target_acceleration = np.zeros(self.arm.dofs)

    def _follow(self, q_ref: F64, qd_ref: F64, scale: float) -> None:
        """The joint guard: follow a moving joint reference within the joint limits.

        A velocity-interface OTG toward the reference's velocity plus a feedback on the lag
        behind it. Not a position target with the reference's velocity: the OTG takes a target
        position as fixed, so reaching "that point, moving at that velocity" from behind a
        reference that has turned around means a run-up in the wrong direction first -- the arm
        swung away from the object that way under noisy vision and at slow cycles.
        """
        p = self.problem
        p.control_interface = "velocity"
        self._set_limits(scale)
        qd = qd_ref + self.config.guard_gain_1_s * (q_ref - self.cmd_q)
        p.target_velocity = np.clip(qd, -0.9 * p.max_velocity, 0.9 * p.max_velocity)
        p.target_acceleration = np.zeros(self.arm.dofs)

    def _flange_twist(self, point: F64, point_v: F64) -> F64:
        """The flange twist (linear, angular; arm frame) that moves the tool point at
        ``point_v``: the tool turns about z to keep pointing away from the arm's axis (see
        :func:`tool_pose`), and the flange moves with the tool point minus that turn's lever."""
        rho2 = point[0] ** 2 + point[1] ** 2
        yaw_rate = (point[0] * point_v[1] - point[1] * point_v[0]) / max(rho2, 1e-9)
        tool_z = tool_pose(point, 0.0, self.config.approach_tilt_rad)[:3, 2]
        # omega x (tcp_from_flange * tool_z) with omega = (0, 0, yaw_rate).
        lever = yaw_rate * self.tcp_from_flange_m
        return np.array(
            [
                point_v[0] + lever * tool_z[1],
                point_v[1] - lever * tool_z[0],
                point_v[2],
                0.0,
                0.0,
                yaw_rate,
            ]
        )

    def _unreachable(self, t: float, point: F64, events: list[tuple[str, str]]) -> None:
        """No IK solution: hold still; after ``unreachable_timeout_s`` give up and go home."""
        c = self.config
        if self.unreachable_since_s is None:
            self.unreachable_since_s = t
            events.append(("unreachable", f"no IK solution for the tool at {np.round(point, 3).tolist()}"))
        if t - self.unreachable_since_s > c.unreachable_timeout_s:
            self.state = "aborted"
            self.primitive = "retreat"
            self.mode = "joint_move"
            events.append(("abort", f"target out of reach for {c.unreachable_timeout_s:.1f} s: giving up"))
            self._move_to(self.q_home, np.zeros(self.arm.dofs))
            return
        self._brake(c.speed_scale)
        self.mode = "brake"

    def _reachable(self, events: list[tuple[str, str]]) -> None:
        if self.unreachable_since_s is not None:
            events.append(("reachable", "IK solution found again"))
            self.unreachable_since_s = None

    def _sync_cartesian(self) -> None:
        """Start the Cartesian trajectory from the tool point's commanded state."""
        jac = self.arm.jacobian(self.cmd_q)
        flange = self.arm.fk(self.cmd_q)
        r = self.tcp_from_flange_m * flange[:3, 2]
        v = jac[:3] @ self.cmd_qd + np.cross(jac[3:] @ self.cmd_qd, r)
        cp = self.cart_problem
        cp.current_position = flange[:3, 3] + r
        cp.current_velocity = np.clip(v, -cp.max_velocity, cp.max_velocity)
        cp.current_acceleration = np.zeros(3)
        self.cart_generator.reset()

    def _move_to(self, q_target: F64, qd_target: F64, scale: float | None = None) -> None:
        p = self.problem
        p.control_interface = "position"
        self._set_limits(self.config.speed_scale if scale is None else scale)
        p.target_position = q_target
        # The target's joint velocity must be reachable within the limits used.
        p.target_velocity = np.clip(qd_target, -0.9 * p.max_velocity, 0.9 * p.max_velocity)
        p.target_acceleration = np.zeros(self.arm.dofs)

    def _looking(self, obs: Observation, target: F64 | None) -> bool:
        focus = target if target is not None else self.tcp(self.cmd_q)
        to_focus = focus - obs.head
        n = norm(to_focus)
        if n < 1e-6:
            return True
        angle = math.acos(max(-1.0, min(1.0, float(obs.gaze @ to_focus) / n)))
        threshold = self.config.look_back_rad if self.state == "suspended" else self.config.look_away_rad
        return angle < threshold

    # ---- the cycle ----

    def step(self, obs: Observation) -> Command:
        c = self.config
        t = obs.t_s
        events: list[tuple[str, str]] = []
        if not self.started:
            self.started = True
            # Start from the measured state so the first command is continuous.
            self.cmd_q = obs.q.copy()
            self.cmd_qd = obs.qd.copy()
            self.cmd_qdd = np.zeros(self.arm.dofs)
            events.append(("start", f"driver {self.name}"))
        self.estimator.update(obs.measurements)
        est = self.estimator.estimate(t)
        target_p = None if est is None else est[0]
        target_v = np.zeros(3) if est is None or self.target_motion == "at_rest" else est[1]
        grasp_point = None if target_p is None else target_p + np.array([0.0, 0.0, 0.02])

        terminal = self.state in ("done", "aborted")
        # ---- monitors: stop (collision predicted or detected), then suspend ----
        if not terminal and self.primitive != "retreat":
            distance = self._body_distance(obs)
            torque = float(np.max(np.abs(obs.tau_ext)))
            in_grasp = self.primitive in ("hold",) or self.gripper_closed
            if self.state == "stopped":
                if distance > c.resume_distance_m and torque < c.torque_limit_nm:
                    self.clear_since_s = t if self.clear_since_s is None else self.clear_since_s
                    if t - self.clear_since_s >= c.resume_after_s:
                        self.state = "executing"
                        events.append(("resume", f"clear of the person by {distance:.3f} m"))
                else:
                    self.clear_since_s = None
            elif distance < c.stop_distance_m:
                self.state = "stopped"
                self.clear_since_s = None
                events.append(("stop", f"collision predicted: {distance:.3f} m from the person"))
            elif torque > c.torque_limit_nm and not in_grasp:
                self.state = "stopped"
                self.clear_since_s = None
                events.append(("stop", f"collision detected: |tau_ext| {torque:.1f} N m"))
            if self.state == "waiting" and target_p is not None:
                self.state = "executing"
                events.append(("target_acquired", f"object seen at {np.round(target_p, 3).tolist()}"))
            if self.state in ("executing", "suspended") and self.primitive in ("reach", "approach", "grasp"):
                cause = ""
                if target_p is None:
                    cause = "target lost by vision"
                elif not self._looking(obs, target_p):
                    cause = "person not looking"
                if cause and self.state == "executing":
                    self.state = "suspended"
                    self.suspend_cause = cause
                    events.append(("suspend", cause))
                elif not cause and self.state == "suspended":
                    self.state = "executing"
                    events.append(("resume", f"after {self.suspend_cause}"))

        # ---- the active primitive ----
        tracking_now = self.state == "executing" and self.primitive in ("approach", "grasp", "hold")
        if not tracking_now:
            self.cartesian_active = False
        if self.state == "stopped":
            self.mode = "brake"
            self._brake(c.stop_scale)
        elif self.state in ("suspended", "waiting"):
            self.mode = "brake"
            self._brake(c.speed_scale)
        elif self.state in ("done", "aborted") or self.primitive == "retreat":
            self.mode = "joint_move"
            self._move_to(self.q_home, np.zeros(self.arm.dofs))
        else:
            self._primitive_step(obs, t, target_p, target_v, grasp_point, events)

        result = self.generator.update(self.problem)
        if result.code < 0:
            # Should not happen with validated input; brake rather than send a bad command.
            events.append(("fault", f"OTG result {result.code}"))
            self._brake(c.stop_scale)
            result = self.generator.update(self.problem)
        q, qd, qdd, jerk = result.new_position, result.new_velocity, result.new_acceleration, result.new_jerk
        result.pass_to_input(self.problem)
        self.cmd_q, self.cmd_qd, self.cmd_qdd = q, qd, qdd
        if self.primitive == "retreat" and self.state == "executing" and result.finished:
            self.state = "done"
            self.primitive = "none"
            events.append(("done", "back home with the object"))
        if self.state == "aborted" and result.finished and self.primitive != "none":
            self.primitive = "none"
        return Command(
            q=q,
            qd=qd,
            qdd=qdd,
            jerk=jerk,
            gripper_closed=self.gripper_closed,
            state=self.state,
            mode=self.mode,
            primitive=self.primitive,
            target_estimate=target_p,
            events=events,
        )

    def _primitive_step(
        self,
        obs: Observation,
        t: float,
        target_p: F64 | None,
        target_v: F64,
        grasp_point: F64 | None,
        events: list[tuple[str, str]],
    ) -> None:
        c = self.config
        if self.primitive == "hold":
            if obs.released:
                self.primitive = "retreat"
                self.mode = "joint_move"
                events.append(("primitive", "hold -> retreat"))
                self._move_to(self.q_home, np.zeros(self.arm.dofs))
                return
            if not obs.grasped and t - self.gripper_closed_s > 0.1:
                self.gripper_closed = False
                self.primitive = "approach"
                self.grasp_offset = np.array([c.pregrasp_offset_m])
                self.grasp_offset_rate = 0.0
                events.append(("gripper_open", "grasp missed"))
                events.append(("primitive", "hold -> approach"))
        if grasp_point is None:
            # Holding while vision is out: keep following the last commanded motion to rest.
            self._brake(c.speed_scale)
            self.mode = "brake"
            return
        approach_dir = tool_pose(grasp_point, 0.0, c.approach_tilt_rad)[:3, 2]
        if self.primitive == "reach":
            # Segment 1, in the robot frame: a joint-space move toward the pre-grasp point.
            self.mode = "joint_move"
            point, beyond = self._within_reach(grasp_point - c.pregrasp_offset_m * approach_dir)
            if beyond > c.reach_tolerance_m:
                self._unreachable(t, point, events)
                return
            q_target = self._ik(point, self.q_ik_seed)
            if q_target is None:
                q_target = self._ik(point, np.array(c.ik_seed_q))
            if q_target is None:
                self._unreachable(t, point, events)
                return
            self._reachable(events)
            self.q_ik_seed = q_target
            self._move_to(q_target, np.zeros(self.arm.dofs))
            if (
                norm(self.tcp(self.cmd_q) - point) < c.reach_switch_m
                and norm(self.cmd_qd) < c.reach_switch_rad_s
            ):
                self.primitive = "approach"
                events.append(("primitive", "reach -> approach"))
            return
        if self.primitive == "approach":
            self.mode = "target_tracking"
            offset = c.pregrasp_offset_m
            offset_rate = 0.0
        else:
            self.mode = "object_frame"
            if self.primitive == "grasp":
                # The approach along the gripper's axis is a 1-D jerk-limited trajectory in the
                # object frame: the offset from the object goes to zero.
                r = self.grasp_generator.update(self.grasp_problem)
                r.pass_to_input(self.grasp_problem)
                self.grasp_offset = np.array(r.new_position)
                self.grasp_offset_rate = float(r.new_velocity[0])
            offset = float(self.grasp_offset[0])
            offset_rate = self.grasp_offset_rate
        point, beyond = self._within_reach(grasp_point - offset * approach_dir)
        if beyond > c.reach_tolerance_m:
            self._unreachable(t, point, events)
            self.cartesian_active = False
            return
        point_v = target_v - offset_rate * approach_dir
        # Mode 1/2 in Cartesian space: a jerk-limited trajectory of the tool point from its
        # commanded state to the moving target's position and velocity, one cycle of it per step.
        # When the joint guard could not follow (a limit was reached), the Cartesian trajectory
        # restarts from where the joints are, so the two never drift apart.
        if (
            not self.cartesian_active
            or norm(self.cart_problem.current_position - self.tcp(self.cmd_q)) > c.guard_resync_m
        ):
            self._sync_cartesian()
        cp = self.cart_problem
        # The OTG takes the target position as fixed: reaching it "with the point's velocity" from
        # far away takes a run-up backwards whenever the point moves toward the tool (the tool
        # swung away from the object and out of reach that way). Far from the point, aim for it
        # at rest; match its velocity only as the tool closes in.
        gap = norm(point - cp.current_position)
        match = min(
            max((c.match_velocity_out_m - gap) / (c.match_velocity_out_m - c.match_velocity_in_m), 0.0), 1.0
        )
        cp.target_position = point
        cp.target_velocity = match * np.clip(point_v, -0.9 * cp.max_velocity, 0.9 * cp.max_velocity)
        r = self.cart_generator.update(cp)
        if r.code < 0:
            events.append(("fault", f"Cartesian OTG result {r.code}"))
            self._brake(c.speed_scale)
            self.mode = "brake"
            self.cartesian_active = False
            return
        p_cmd, v_cmd = r.new_position, r.new_velocity
        # The trajectory toward a reachable target can still overshoot toward full stretch
        # (when tracking starts while the arm moves outward); the joints follow it within reach.
        p_cmd, over = self._within_reach(p_cmd)
        if over > 0.0:
            outward = (r.new_position - p_cmd) / over
            v_cmd = v_cmd - max(float(v_cmd @ outward), 0.0) * outward
        q_target = self._ik(p_cmd, self.q_ik_seed)
        if q_target is None:
            self._unreachable(t, p_cmd, events)
            self.cartesian_active = False
            return
        r.pass_to_input(cp)
        self.cartesian_active = True
        self._reachable(events)
        self.q_ik_seed = q_target
        qd_target, _ = self.arm.velocity_ik(q_target, self._flange_twist(p_cmd, v_cmd))
        # The joint guard: the joint-space OTG follows the IK solution within the joint limits.
        self._follow(q_target, np.asarray(qd_target), c.guard_scale)
        tcp_now = self.tcp(self.cmd_q)
        error = norm(tcp_now - point)
        if self.primitive == "approach" and error < c.pregrasp_tolerance_m:
            self.primitive = "grasp"
            self.grasp_offset = np.array([c.pregrasp_offset_m])
            self.grasp_offset_rate = 0.0
            self.grasp_generator.reset()
            self.grasp_problem = self._grasp_problem()
            events.append(("primitive", "approach -> grasp"))
        elif self.primitive == "grasp" and offset < 1e-4 and error < c.grasp_tolerance_m:
            self.primitive = "hold"
            self.gripper_closed = True
            self.gripper_closed_s = t
            events.append(("gripper_close", f"tool {error * 1000:.1f} mm from the grasp point"))
            events.append(("primitive", "grasp -> hold"))


def grasp_geometry(arm: Arm, tcp_from_flange_m: float, config: DriverConfig) -> GraspGeometry:
    """The grasp geometry of ``config`` (tilt, pre-grasp offset, reach, IK seed) for ``arm``."""
    c = config
    return GraspGeometry(
        arm,
        tcp_from_flange_m=tcp_from_flange_m,
        approach_tilt_rad=c.approach_tilt_rad,
        pregrasp_offset_m=c.pregrasp_offset_m,
        reach_fraction=c.reach_fraction,
        ik_seed_q=c.ik_seed_q,
    )


def make_driver(kind: str, arm: Arm, *, cycle_s: float, tcp_from_flange_m: float) -> Driver:
    """``"reactive"`` (built-in, Kalman + target velocity), ``"raw_vision"`` (no Kalman filter),
    ``"servo"`` (target as if at rest every cycle), ``"lissom"`` or ``"controller"``
    (``lissom.Controller``)."""
    if kind == "reactive":
        return ReactiveDriver(arm, cycle_s=cycle_s, tcp_from_flange_m=tcp_from_flange_m, name="reactive")
    if kind == "raw_vision":
        return ReactiveDriver(
            arm, cycle_s=cycle_s, tcp_from_flange_m=tcp_from_flange_m, estimator="raw", name="raw_vision"
        )
    if kind == "servo":
        return ReactiveDriver(
            arm, cycle_s=cycle_s, tcp_from_flange_m=tcp_from_flange_m, target_motion="at_rest", name="servo"
        )
    if kind in ("lissom", "controller"):
        from lissom.sim.task import ControllerDriver

        return ControllerDriver(arm, cycle_s=cycle_s, tcp_from_flange_m=tcp_from_flange_m)
    raise ValueError(
        f"driver must be 'reactive', 'raw_vision', 'servo', 'lissom' or 'controller', got {kind!r}"
    )
