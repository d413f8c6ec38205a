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
* :class:`ControllerDriver`, which adapts ``lissom.Controller`` (the project's reactive
  controller) when the installed ``lissom`` has it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, Protocol

import numpy as np
import numpy.typing as npt

from lissom import IkError, otg, tracking
from lissom.robot import Arm
from lissom.sim.geometry import RobotCapsules, capsule_distances, norm

if TYPE_CHECKING:
    # Only in builds with the controller; imported where it is used.
    from lissom.controller import ControllerCommand, Human

__all__ = [
    "Command",
    "ControllerDriver",
    "Driver",
    "DriverConfig",
    "Observation",
    "PerceivedPerson",
    "PersonCapsules",
    "ReactiveDriver",
    "VisionMeasurement",
    "make_driver",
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
    m^2/s^3) in every shipped scenario: RMS error of the estimate while tracking 6 % (nominal)
    to 65 % (intrusion) lower (python/tests/test_sim_driver.py checks two). The controller
    adapter keeps the controller's own constant-velocity tracker: with the IMM there
    (``ControllerConfig(tracker_model="imm")``) the estimate was better in four scenarios of
    six but the hand-over took longer in two (nominal 4.0 -> 8.9 s)."""
    process_noise: float = 0.02
    """Process noise of a constant-velocity tracker (the controller's, and the built-in
    driver's with ``estimator_model="constant_velocity"``) [m^2/s^3]."""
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
    separation_margin_m: float = 0.03
    """The controller's speed and separation constant term ``C + Z_d + Z_r``
    (``ControllerConfig.stop_clearance_m``): 3 cm, since the simulator gives the person's
    capsules exactly (the controller's default, 5 cm, is for a real body tracker). Every 2 cm
    is 10 ms of brake at the 2 m/s approach speed: 5 cm makes the hand-over miss the 20 s runs."""
    planner_seed: int = 1
    planner_speed_scale: float = 0.8
    """The planner's timing scales the velocity limits by this, accelerations by its square and
    jerks by its cube (``PlannerConfig.speed_scale``); 0.8 gives 0.8 / 0.64 / 0.51 of the
    limits, about as fast as the straight line at ``speed_scale`` = 0.6 of all three."""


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
        # The arm's reach, from its zero pose (joint origins on a vertical line): the shoulder,
        # the elbow, the wrist centre and the flange.
        origins = np.asarray(arm.link_poses(np.zeros(arm.dofs)))[:, :3, 3]
        self.shoulder = origins[2]
        self.reach_m = norm(origins[4] - origins[2]) + norm(origins[6] - origins[4])
        self.wrist_from_flange_m = norm(origins[-1] - origins[6])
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

    def _within_reach(self, point: F64) -> tuple[F64, float]:
        """``point`` moved toward the shoulder until the wrist centre is ``reach_fraction`` of
        full stretch from it, and how far it moved [m] (0 when already within).

        Why: the tool's orientation is fixed by the point (see :func:`tool_pose`), so the
        wrist centre is the point minus a fixed offset; near full stretch the arm is singular,
        IK stalls and the IK solutions swing the joints. The wrist centre and the point move
        together along the shoulder-wrist line (the azimuth, and so the tool's axis, stay).
        """
        z = tool_pose(point, 0.0, self.config.approach_tilt_rad)[:3, 2]
        wrist = point - (self.tcp_from_flange_m + self.wrist_from_flange_m) * z
        out = wrist - self.shoulder
        d = norm(out)
        limit = self.config.reach_fraction * self.reach_m
        if d <= limit:
            return point, 0.0
        return point - (d - limit) / d * out, d - limit

    def _ik(self, point: F64, seed: F64) -> F64 | None:
        try:
            q = self.arm.ik(
                tool_pose(point, self.tcp_from_flange_m, self.config.approach_tilt_rad),
                seed,
                position_tolerance_m=1e-4,
                rotation_tolerance_rad=1e-3,
                max_iterations=60,
            )
        except IkError:
            return None
        return np.asarray(q)

    def tcp(self, q: F64) -> F64:
        flange = self.arm.fk(q)
        return flange[:3, 3] + self.tcp_from_flange_m * flange[:3, 2]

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


class ControllerDriver:
    """Drives the arm with ``lissom.Controller`` (the project's reactive controller).

    The controller runs motions; it has no gripper and no notion of a hand-over. This adapter is
    the small task layer above it (the paper's planner and supervisor roles): it plans the
    joint-space reach to the pre-grasp pose (mode 3, a new main trajectory), then loads mode-1
    target-tracking primitives (pre-grasp point, then grasp point, then hold on the object),
    closes the gripper, and retreats home with a second joint plan once the person lets go.
    Every cycle it translates the simulator's observation into ``lissom.controller.Observation``
    and the controller's command back into a :class:`Command`.
    """

    auto_default = True
    """Whether ``--driver auto`` picks this adapter: every shipped scenario ends as expected with
    it (python/tests/test_sim_controller_driver.py)."""

    @staticmethod
    def available() -> bool:
        """Whether this build has a ``lissom.Controller`` this adapter can drive."""
        import lissom

        return hasattr(lissom, "Controller")

    def __init__(
        self,
        arm: Arm,
        *,
        cycle_s: float,
        tcp_from_flange_m: float,
        config: DriverConfig | None = None,
        name: str = "lissom",
    ) -> None:
        if not self.available():
            raise RuntimeError("this lissom build has no Controller; use the built-in driver")
        from lissom.collision import Margins, World
        from lissom.controller import Controller, ControllerConfig, PlannerConfig
        from lissom.sim.geometry import gripper_capsules_in_flange
        from lissom.sim.scene import ARM_MOUNT_HEIGHT_M, static_boxes_in_base

        self.arm = arm
        self.name = name
        self.cycle_s = cycle_s
        self.config = config or DriverConfig()
        self.tcp_from_flange_m = tcp_from_flange_m
        # The built-in driver's geometry (reach limit, tool pose IK) plans the reach; its own
        # cycle is never run.
        self.geometry = ReactiveDriver(
            arm, cycle_s=cycle_s, tcp_from_flange_m=tcp_from_flange_m, config=config
        )
        self.q_home = self.geometry.q_home.copy()
        c = self.config
        planner = None
        if c.planner == "rrt_connect":
            # The controller's frame is the arm's base, ARM_MOUNT_HEIGHT_M above the floor.
            world = World(arm)
            for center, half in static_boxes_in_base():
                world.add_box(center=center - np.array([0.0, 0.0, ARM_MOUNT_HEIGHT_M]), half_extents_m=half)
            planner = PlannerConfig(
                world=world,
                seed=c.planner_seed,
                margins=Margins(human_m=c.planner_human_margin_m, obstacle_m=c.planner_obstacle_margin_m),
                speed_scale=c.planner_speed_scale,
            )
        elif c.planner != "straight":
            raise ValueError(f"DriverConfig.planner must be 'rrt_connect' or 'straight', got {c.planner!r}")
        self.controller = Controller(
            ControllerConfig(
                robot=arm,
                q0=self.q_home,
                cycle_s=cycle_s,
                measurement_noise_m=c.measurement_noise_m,
                process_noise=c.process_noise,
                target_lost_s=c.lost_after_s,
                # Speed and separation monitoring's constant term, and the gripper the model
                # lacks.
                stop_clearance_m=c.separation_margin_m,
                tool_capsules=gripper_capsules_in_flange(tcp_from_flange_m),
                planner=planner,
            )
        )
        self.plan_events: list[tuple[str, str]] = []
        """Planner outcomes not yet reported as events."""
        self.phase = "waiting"
        self.offset = np.zeros(3)
        self.gripper_closed = False
        self.gripper_closed_s = 0.0
        self.cmd_q = self.q_home.copy()
        self.cmd_qdd = np.zeros(arm.dofs)
        self.pending_plan: object | None = None
        self.unreachable_since_s: float | None = None
        self.after_brake = "retreat"
        """What follows the "braking" phase: "retreat" or "aborting" (both plan home)."""
        self.unreachable_reported = False
        self.last_step_t_s = -math.inf
        self.last_target: F64 | None = None
        self._capsule_rows: dict[bytes, list[tuple[int, float, str]]] = {}

    # ---- the task layer ----

    def _plan_to(self, q_target: F64) -> None:
        """A rest-to-rest joint plan from the commanded joints to ``q_target``, sent next cycle
        (the controller switches to it: mode 3): around the table and the person with the
        real planner, or the straight line (configured, or when the planner finds no path)."""
        if self.controller.has_planner:
            from lissom.planner import PathPlanningError

            try:
                self.pending_plan = self.controller.replan(q_target)
                pieces = self.pending_plan.n_pieces
                self.plan_events.append(("plan", f"rrt_connect: {pieces} piece{'s' if pieces > 1 else ''}"))
                return
            except PathPlanningError as e:
                self.plan_events.append(
                    ("plan", f"straight line: planner found no path ({type(e).__name__})")
                )
        self.pending_plan = self.controller.plan_waypoints(
            np.array([self.cmd_q, q_target]), self.config.speed_scale
        )

    def _track(self, standoff_m: float, stop_distance_m: float | None) -> None:
        """Track the grasp point with the tool point ``standoff_m`` back along the gripper's
        axis. The controller tracks the flange origin and holds the flange's current
        orientation, so the offset from the object centre is fixed in base axes."""
        z = np.asarray(self.arm.fk(self.cmd_q))[:3, 2]
        above = np.array([0.0, 0.0, _GRASP_POINT_ABOVE_CENTER_M])
        self.offset = above - (self.tcp_from_flange_m + standoff_m) * z
        self.controller.track(self.offset, stop_distance_m)

    def _pregrasp_q(self, center: F64) -> tuple[F64 | None, float]:
        """Joints of the pre-grasp pose for an object centred at ``center``, and how far the
        pre-grasp point lies beyond the reach limit [m]."""
        g, c = self.geometry, self.config
        grasp_point = center + np.array([0.0, 0.0, _GRASP_POINT_ABOVE_CENTER_M])
        approach_dir = tool_pose(grasp_point, 0.0, c.approach_tilt_rad)[:3, 2]
        point, beyond = g._within_reach(grasp_point - c.pregrasp_offset_m * approach_dir)
        if beyond > c.reach_tolerance_m:
            return None, beyond
        q = g._ik(point, self.cmd_q)
        if q is None:
            q = g._ik(point, np.array(c.ik_seed_q))
        return q, beyond

    def _human(self, obs: Observation) -> Human | None:
        """The person as perceived (stamped with the capture time, so the controller's speed and
        separation monitoring sees the observation's age), every capsule with its kind: the
        offering hand and forearm (which the gripper may approach slowly in the hand-over),
        the body (torso, head: 1.6 m/s standard speed) and the other limbs (2.0 m/s)."""
        from lissom.controller import Human

        seen = obs.perceived
        if seen is None:
            return None
        p = seen.person
        shoulder = p.a[p.index("right_upper_arm")] if "right_upper_arm" in p.names else seen.head
        # The kinds change once or twice a run: remembered per offering pattern.
        key = p.offering.tobytes()
        rows = self._capsule_rows.get(key)
        if rows is None:
            # The whole offering arm takes part in the hand-over: its upper arm too.
            offering_arm = p.offering.any()
            rows = [
                (
                    i,
                    float(p.radius_m[i]),
                    "offering"
                    if p.offering[i] or (offering_arm and name in _OFFERING_ARM)
                    else _CAPSULE_KINDS.get(name, "limb"),
                )
                for i, name in enumerate(p.names)
            ]
            self._capsule_rows[key] = rows
        a, b = p.a, p.b
        capsules = [(a[i], b[i], r, kind) for i, r, kind in rows]
        return Human(t_s=seen.t_s, head=seen.head, gaze=seen.gaze, shoulder=shoulder, capsules=capsules)

    def step(self, obs: Observation) -> Command:
        from lissom.controller import Observation as ControllerObservation

        c = self.config
        t = obs.t_s
        events: list[tuple[str, str]] = []
        # Where the object is: the controller's filtered estimate once it tracks (outliers
        # rejected), the newest measurement before that. Checked once per new measurement.
        center = None
        if obs.measurements:
            center = obs.measurements[-1].position if self.last_target is None else self.last_target

        if self.phase == "waiting" and center is not None:
            events.append(("target_acquired", f"object seen at {np.round(center, 3).tolist()}"))
            self.phase = "reach_pending"
        if self.phase in ("reach_pending", "approach") and center is not None:
            q_target, beyond = self._pregrasp_q(center)
            if q_target is None:
                if self.unreachable_since_s is None:
                    self.unreachable_since_s = t
                if not self.unreachable_reported:
                    self.unreachable_reported = True
                    events.append(("unreachable", f"pre-grasp point {beyond:.3f} m beyond reach"))
                if t - self.unreachable_since_s >= c.unreachable_timeout_s:
                    events.append(("abort", f"object out of reach for {c.unreachable_timeout_s:g} s"))
                    if self.phase == "approach":
                        self.phase, self.after_brake = "braking", "aborting"
                    else:
                        self.phase = "aborting"
                        self._plan_to(self.q_home)
            else:
                self.unreachable_since_s = None
                if self.unreachable_reported:
                    self.unreachable_reported = False
                    events.append(("reachable", "object back within reach"))
                if self.phase == "reach_pending":
                    self.phase = "reach"
                    self._plan_to(q_target)
                    events.append(("primitive", "reach (joint plan to the pre-grasp pose)"))
        if self.phase == "hold":
            if obs.released:
                # A joint plan starts at rest, and the arm is following the hand. The object
                # is no longer a target (it is in the gripper): vision stops feeding it, the
                # controller suspends with the target lost and brakes; then the plan home.
                self.phase, self.after_brake = "braking", "retreat"
                events.append(("primitive", "hold -> retreat"))
            elif not obs.grasped and t - self.gripper_closed_s > 0.1:
                self.gripper_closed = False
                self.phase = "approach"
                self._track(c.pregrasp_offset_m, c.pregrasp_tolerance_m)
                events.append(("gripper_open", "grasp missed"))

        plan, self.pending_plan = self.pending_plan, None
        offset_used = self.offset
        cmd = self.controller.step(
            ControllerObservation(
                t_s=t,
                q=obs.q,
                qd=obs.qd,
                tau_ext=obs.tau_ext,
                vision=[] if self.phase == "braking" else [(m.t_s, m.position) for m in obs.measurements],
                human=self._human(obs),
                new_plan=plan,
                plan_t1_s=None if plan is None else t,
            )
        )
        events += self._translate_events(t, cmd)
        if cmd.status.startswith("fault_"):
            # A latched fault is a safe stop, held: the controller brakes at its full limits
            # and stays stopped. Nothing here resets it (on a robot a person would look first);
            # the run ends as a fault.
            self.phase = "faulted"
        elif cmd.replan_requested and cmd.state in ("stopped", "replanning"):
            # After a stop whose cause cleared, or MaxLoop: the controller asks for a new task.
            # The arm is at rest; give it the current phase's task again.
            self.controller.reset()
            self.cmd_q = np.asarray(cmd.q, dtype=float)
            events.append(("resume", f"new task after {cmd.status}"))
            if self.phase == "approach":
                self._track(c.pregrasp_offset_m, c.pregrasp_tolerance_m)
            elif self.phase in ("grasp", "hold"):
                self._track(0.0, None)
            elif self.phase == "reach":
                self.phase = "reach_pending"
            elif self.phase in ("retreat", "aborting", "braking"):
                self.phase = "aborting" if self.phase == "aborting" else "retreat"
                self._plan_to(self.q_home)

        if self.phase in ("braking", "retreat", "aborting"):
            # The suspension that brakes for the plan home, and its end when the plan takes
            # over, are the adapter's doing, not events of the hand-over.
            events = [e for e in events if e[0] not in ("suspend", "resume")]
        if self.phase == "braking":
            # The planner starts from rest (the brake ends exactly there); the straight line
            # from nearly at rest.
            if self.controller.has_planner:
                at_rest = max(float(np.max(np.abs(cmd.qd))), float(np.max(np.abs(cmd.qdd)))) < 1e-6
            else:
                at_rest = float(np.max(np.abs(cmd.qd))) < 1e-3
            if cmd.state in ("suspended", "idle", "done") and at_rest:
                self.phase = self.after_brake
                self.cmd_q = np.asarray(cmd.q, dtype=float)
                self._plan_to(self.q_home)
        # Before the transitions below: the cycle that loads the grasp primitive still reports
        # the approach's target.
        if self.phase == "grasp" and cmd.target is not None:
            flange = np.asarray(self.arm.fk(cmd.q))[:3, 3]
            if norm(np.asarray(cmd.target) - flange) < _GRASP_CLOSE_M:
                self.phase = "hold"
                self.gripper_closed = True
                self.gripper_closed_s = t
                self._track(0.0, None)
                events.append(("gripper_close", "tool at the grasp point"))
                events.append(("primitive", "grasp -> hold"))
        finished = cmd.state == "done"
        if finished and plan is None:
            if self.phase == "reach":
                self.phase = "approach"
                self._track(c.pregrasp_offset_m, c.pregrasp_tolerance_m)
                events.append(("primitive", "reach -> approach"))
            elif self.phase == "approach":
                self.phase = "grasp"
                # No stop condition: the controller's also asks for the target's speed, which
                # the noisy estimate rarely grants; the adapter closes on distance (below).
                self._track(0.0, None)
                events.append(("primitive", "approach -> grasp"))
            elif self.phase == "retreat":
                self.phase = "done"
                events.append(("done", "back home with the object"))
            elif self.phase == "aborting":
                self.phase = "aborted"

        events += self.plan_events
        self.plan_events.clear()
        # The target's estimate of this cycle (the offset of the primitive that produced it).
        target = None if cmd.target is None else np.asarray(cmd.target, dtype=float) - offset_used
        self.last_target = target if self.phase in ("approach", "grasp", "hold") else None
        q = np.asarray(cmd.q, dtype=float)
        qdd = np.asarray(cmd.qdd, dtype=float)
        jerk = (qdd - self.cmd_qdd) / self.cycle_s
        self.cmd_q, self.cmd_qdd = q, qdd
        # The controller is "done" after each of its tasks; the hand-over only after the retreat.
        state = {"done": "done", "aborted": "aborted", "aborting": "aborted", "faulted": "fault"}.get(
            "aborting" if self.phase == "braking" and self.after_brake == "aborting" else self.phase,
            "executing" if cmd.state == "done" else cmd.state,
        )
        return Command(
            q=q,
            qd=np.asarray(cmd.qd, dtype=float),
            qdd=qdd,
            jerk=jerk,
            gripper_closed=self.gripper_closed,
            state=state,
            mode=cmd.mode or "hold",
            primitive=self.phase,
            target_estimate=target,
            events=events,
            controller_step_ns=cmd.step_ns,
        )

    def _translate_events(self, t_s: float, cmd: ControllerCommand) -> list[tuple[str, str]]:
        """The controller's new log entries as the simulator's events."""
        # The log is a ring buffer; entries are stamped with the cycle's time, so this cycle's
        # are those after the previous cycle's. Most cycles log nothing: the newest entry tells,
        # without copying the whole log out.
        status = cmd.status
        last = cmd.last_event
        if last is None or last[0] <= self.last_step_t_s:
            self.last_step_t_s = t_s
            return []
        new = [e for e in self.controller.events() if e[0] > self.last_step_t_s]
        self.last_step_t_s = t_s
        out = []
        for _t, kind, detail in new:
            if kind == "suspended":
                out.append(("suspend", _SUSPEND_CAUSES.get(detail, f"cause {detail}")))
            elif kind == "resumed":
                out.append(("resume", "controller resumed"))
            elif kind == "stop_began":
                predicted = status == "stop_collision_predicted"
                cause = "collision predicted" if predicted else "collision detected"
                out.append(("stop", f"{cause} ({status})"))
            elif kind == "fault":
                out.append(("fault", f"controller fault {detail} ({status})"))
            elif kind in ("replan_requested", "torque_over_threshold"):
                out.append((kind, str(detail)))
        return out


# The person's capsules that move with the body (ISO 13855's 1.6 m/s); the others are limbs.
_CAPSULE_KINDS = {"torso": "body", "head": "body"}
# The capsules of the arm that holds the object (the simulator flags its hand and forearm).
_OFFERING_ARM = ("right_upper_arm", "right_forearm", "right_hand")
# The detail codes of the controller's "suspended" events (lissom_controller::SuspendCause).
_SUSPEND_CAUSES = {
    1: "target lost by vision",
    2: "target out of reach",
    3: "person not looking",
    4: "cost over threshold",
}
# The grasp point is this far above the object's centre (lissom.sim.run.GRASP_POINT_ABOVE_CENTER_M;
# not imported: run imports this module).
_GRASP_POINT_ABOVE_CENTER_M = 0.02
# The gripper closes with the flange this close to where the controller wants it over the grasp
# point [m]: the controller's tracking error in the sway scenarios is 1-3 cm, and the
# simulator's grasp takes a tool point within 2 cm of the grasp point.
_GRASP_CLOSE_M = 0.012


def make_driver(
    kind: str, arm: Arm, *, cycle_s: float, tcp_from_flange_m: float
) -> ReactiveDriver | ControllerDriver:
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
        return ControllerDriver(arm, cycle_s=cycle_s, tcp_from_flange_m=tcp_from_flange_m)
    raise ValueError(
        f"driver must be 'reactive', 'raw_vision', 'servo', 'lissom' or 'controller', got {kind!r}"
    )
