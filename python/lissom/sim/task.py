"""The hand-over task on ``lissom.Controller``: the simulation's one driver of the project's
controller (the paper's figures 5 and 7).

The controller runs motions; the task layer above it (the paper's planner and supervisor
roles) decides which. In order:

1. **approach**: the planner's main trajectory to the grasp pose (RRT-Connect to the pre-grasp
   pose around the table and the person, then the straight joint line to the grasp pose), sent
   with the object's position. The controller cuts it with its cost maps into the paper's three
   primitives: a joint segment in the robot frame, mode-1 tracking of the entry point (fixed in
   the object frame), and the grasp approach planned in the object frame and followed in that
   moving frame from the tracker's prediction (mode 2).
2. **close**: mode-1 tracking of the grasp point until the flange is on it; the gripper closes.
3. **hold**: mode-1 tracking of the object in the gripper until the person lets go.
4. **retreat**: a plan home from the state the controller predicts for a future ``t1``, switched
   to at ``t1`` (mode 3), so the motion stays continuous.

A stop or MaxLoop makes the controller ask for a new task: the layer resets it (at rest) and
gives the phase's task again. A latched fault is held (a safe stop) and ends the run.
"""

from __future__ import annotations

import enum
import math
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from lissom.robot import Arm
from lissom.sim.drivers import Command, DriverConfig, Observation, grasp_geometry
from lissom.sim.geometry import norm

if TYPE_CHECKING:
    from lissom.controller import ControllerCommand, JointPlan, NativeHuman

__all__ = ["ControllerDriver", "TaskPhase"]

F64 = npt.NDArray[np.float64]


class TaskPhase(enum.Enum):
    """What the task layer is doing; ``value`` is the name the log and the reports show."""

    WAITING = "waiting"
    APPROACH = "approach"
    CLOSE = "close"
    HOLD = "hold"
    BRAKING = "braking"
    RETREAT = "retreat"
    DONE = "done"
    ABORTING = "aborting"
    ABORTED = "aborted"
    FAULTED = "faulted"


# The command's state for the phases that end or hold the run (others report the controller's).
_PHASE_STATE = {
    TaskPhase.DONE: "done",
    TaskPhase.ABORTING: "aborted",
    TaskPhase.ABORTED: "aborted",
    TaskPhase.FAULTED: "fault",
}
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
# The gripper closes with the flange this close to where the controller wants it over the grasp
# point [m]; the simulator's grasp takes a tool point within 2 cm of the grasp point.
_GRASP_CLOSE_M = 0.015
# The retreat's switch time ahead of the release [s]: the plan is computed from the state
# predicted there, while the controller keeps following the hand.
_RETREAT_T1_S = 0.2
# Reachability is judged on the object's mean position over this window [s]: a sway across the
# edge of reach gets the approach its centre allows instead of a verdict every sample.
_REACH_WINDOW_S = 1.0


class ControllerDriver:
    """Drives the arm with ``lissom.Controller`` through the hand-over task (module docs)."""

    auto_default = True
    """Whether ``--driver auto`` picks this driver: every shipped scenario but ``slow_cycle`` (a
    40 ms cycle, a strict xfail) ends as expected with it (python/tests/test_sim_controller_driver.py).
    """

    @staticmethod
    def available() -> bool:
        """Whether this build has a ``lissom.Controller`` to drive."""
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
        self.arm = arm
        self.name = name
        self.cycle_s = cycle_s
        self.config = config or DriverConfig()
        c = self.config
        self.tcp_from_flange_m = tcp_from_flange_m
        self.geometry = grasp_geometry(arm, tcp_from_flange_m, c)
        self.q_home = np.array(c.home_q, dtype=float)
        self.controller = _make_controller(arm, self.q_home, cycle_s, tcp_from_flange_m, c)
        self.phase = TaskPhase.WAITING
        self.plan_events: list[tuple[str, str]] = []
        """Planner outcomes not yet reported as events."""
        self.pending_plan: JointPlan | None = None
        self.pending_t1_s: float | None = None
        self.pending_object: F64 | None = None
        self.offset = np.zeros(3)
        self.gripper_closed = False
        self.gripper_closed_s = 0.0
        self.cmd_q = self.q_home.copy()
        self.cmd_qdd = np.zeros(arm.dofs)
        self.unreachable_since_s: float | None = None
        self.unreachable_reported = False
        self.after_brake = TaskPhase.RETREAT
        self.needs_plan = False
        """A new approach is due (first sight, or after a stop): planned when the arm rests."""
        self.recent: list[tuple[float, F64]] = []
        """The object's recent measured positions ``(t_s, position)``, for its mean."""
        self.last_step_t_s = -math.inf
        self.at_rest = True
        """Whether the last command was at rest (plans start from rest)."""
        self.human_now: NativeHuman | None = None
        self._human_seen: object | None = None
        self._capsule_kinds: dict[bytes, list[str]] = {}

    # ---- plans ----

    def _plan_joints(self, q_target: F64) -> JointPlan:
        """A rest-to-rest joint plan from the commanded joints to ``q_target``: around the table
        and the person with the real planner, or the straight line (configured, or when the
        planner finds no path)."""
        if self.controller.has_planner:
            from lissom.planner import PathPlanningError

            try:
                # This cycle's person: the controller has seen only the previous cycle's.
                plan = self.controller.replan(q_target, self.human_now)
                pieces = plan.n_pieces
                self.plan_events.append(("plan", f"rrt_connect: {pieces} piece{'s' if pieces > 1 else ''}"))
                return plan
            except PathPlanningError as e:
                self.plan_events.append(
                    ("plan", f"straight line: planner found no path ({type(e).__name__})")
                )
        return self.controller.plan_waypoints(np.array([self.cmd_q, q_target]), self.config.speed_scale)

    def _plan_to(self, q_target: F64) -> None:
        """Send a joint plan to ``q_target`` next cycle (switched to at once: mode 3)."""
        self.pending_plan = self._plan_joints(q_target)
        self.pending_t1_s = None
        self.pending_object = None

    def _plan_approach(self, center: F64) -> bool:
        """The main trajectory to the grasp pose of the object centred at ``center``, sent
        with it so that the controller segments it; the gripper's tilt the one with the lowest
        reachability cost when the configured one cannot reach. False when out of reach."""
        g, c = self.geometry, self.config
        tilt = g.approach_tilt(center, c.reach_tolerance_m)
        point, beyond = g.pregrasp_point(center, tilt)
        if beyond > c.reach_tolerance_m:
            return False
        q_pre = g.ik_either(point, self.cmd_q, tilt)
        if q_pre is None:
            return False
        grasp, _ = g.within_reach(g.grasp_point(center), tilt)
        q_grasp = g.ik_either(grasp, q_pre, tilt)
        if q_grasp is None:
            return False
        if tilt != c.approach_tilt_rad:
            self.plan_events.append(("plan", f"approach tilted {tilt:.2f} rad: the lowest reachability cost"))
        reach = self._plan_joints(q_pre)
        final = self.controller.plan_waypoints(np.array([q_pre, q_grasp]), c.speed_scale)
        self.pending_plan = reach.then(final)
        self.pending_t1_s = None
        self.pending_object = center
        return True

    def _plan_retreat(self, t_s: float) -> bool:
        """A plan home from the state predicted ``_RETREAT_T1_S`` ahead, switched to then."""
        predicted = self.controller.predict_switch_state(t_s + _RETREAT_T1_S)
        if predicted is None:
            return False
        t1, q, qd, qdd = predicted
        self.pending_plan = self.controller.plan_from(
            q=q, qd=qd, qdd=qdd, goal_q=self.q_home, speed_fraction=self.config.retreat_speed_fraction
        )
        self.pending_t1_s = t1
        self.pending_object = None
        self.plan_events.append(("plan", f"retreat: switch at t1 = {t1:.2f} s"))
        return True

    def _track(self, standoff_m: float) -> None:
        """Track the grasp point with the tool point ``standoff_m`` back along the gripper's
        axis. The controller tracks the flange origin and holds the flange's current
        orientation, so the offset from the object centre is fixed in base axes."""
        z = np.asarray(self.arm.fk(self.cmd_q))[:3, 2]
        self.offset = self.geometry.grasp_point(np.zeros(3)) - (self.tcp_from_flange_m + standoff_m) * z
        self.controller.track(self.offset, None)

    # ---- perception ----

    def _object_mean(self, obs: Observation) -> F64 | None:
        """The object's mean measured position over ``_REACH_WINDOW_S``, or None unseen."""
        for m in obs.measurements:
            self.recent.append((m.t_s, m.position))
        horizon = obs.t_s - _REACH_WINDOW_S
        while self.recent and self.recent[0][0] < horizon:
            self.recent.pop(0)
        if not self.recent:
            return None
        return np.mean([p for _, p in self.recent], axis=0)

    def _human(self, obs: Observation) -> NativeHuman | None:
        """The person as perceived (stamped with the capture time, so the controller's speed and
        separation monitoring sees the observation's age), every capsule with its kind: the
        offering arm, the body (torso, head) and the other limbs. Converted once per
        perception (a perception stays the newest for several cycles)."""
        from lissom.controller import NativeHuman

        seen = obs.perceived
        if seen is None:
            return None
        if self._human_seen is seen:
            return self.human_now
        p = seen.person
        shoulder = p.a[p.index("right_upper_arm")] if "right_upper_arm" in p.names else seen.head
        # The kinds change once or twice a run: remembered per offering pattern.
        key = p.offering.tobytes()
        kinds = self._capsule_kinds.get(key)
        if kinds is None:
            offering_arm = p.offering.any()
            kinds = [
                "offering"
                if p.offering[i] or (offering_arm and name in _OFFERING_ARM)
                else _CAPSULE_KINDS.get(name, "limb")
                for i, name in enumerate(p.names)
            ]
            self._capsule_kinds[key] = kinds
        self._human_seen = seen
        return NativeHuman(seen.t_s, seen.head, seen.gaze, shoulder, p.a, p.b, p.radius_m, kinds)

    # ---- the cycle ----

    def step(self, obs: Observation) -> Command:
        from lissom.controller import Observation as ControllerObservation

        t = obs.t_s
        events: list[tuple[str, str]] = []
        self.human_now = self._human(obs)
        mean = self._object_mean(obs)
        self._before_step(obs, mean, events)

        plan, self.pending_plan = self.pending_plan, None
        offset_used = self.offset
        cmd = self.controller.step(
            ControllerObservation(
                t_s=t,
                q=obs.q,
                qd=obs.qd,
                tau_ext=obs.tau_ext,
                # While braking for the plan home the object is no target: the controller
                # suspends with the target lost and comes to rest.
                vision=[]
                if self.phase is TaskPhase.BRAKING
                else [(m.t_s, m.position) for m in obs.measurements],
                human=self.human_now,
                new_plan=plan,
                plan_t1_s=None if plan is None else (t if self.pending_t1_s is None else self.pending_t1_s),
                object_in_base=self.pending_object if plan is not None else None,
            )
        )
        events += self._translate_events(t, cmd)
        self.at_rest = max(float(np.max(np.abs(cmd.qd))), float(np.max(np.abs(cmd.qdd)))) < 1e-6
        self._after_step(t, cmd, plan is not None, events)
        events += self.plan_events
        self.plan_events.clear()

        target = None if cmd.target is None else np.asarray(cmd.target, dtype=float) - offset_used
        q = np.asarray(cmd.q, dtype=float)
        qdd = np.asarray(cmd.qdd, dtype=float)
        jerk = (qdd - self.cmd_qdd) / self.cycle_s
        self.cmd_q, self.cmd_qdd = q, qdd
        # The controller is "done" after each of its tasks; the hand-over only after the retreat.
        phase = self.after_brake if self.phase is TaskPhase.BRAKING else self.phase
        state = _PHASE_STATE.get(phase, "executing" if cmd.state == "done" else cmd.state)
        return Command(
            q=q,
            qd=np.asarray(cmd.qd, dtype=float),
            qdd=qdd,
            jerk=jerk,
            gripper_closed=self.gripper_closed,
            state=state,
            mode=cmd.mode or "hold",
            primitive=self.phase.value,
            target_estimate=target if self.phase in (TaskPhase.CLOSE, TaskPhase.HOLD) else None,
            events=events,
            frame=cmd.frame or "",
            speed_factor=cmd.speed_factor,
            cost=cmd.cost_at_tool,
            separation_slack_m=cmd.separation_slack_m,
            controller_step_ns=cmd.step_ns,
        )

    def _before_step(self, obs: Observation, mean: F64 | None, events: list[tuple[str, str]]) -> None:
        """The task's decisions from what perception says, before the controller's cycle."""
        c = self.config
        t = obs.t_s
        if self.phase is TaskPhase.WAITING and mean is not None and not self.needs_plan:
            events.append(("target_acquired", f"object seen at {np.round(mean, 3).tolist()}"))
            self.needs_plan = True
        # The plan waits for the person's first perception: the planner and the cost maps that
        # cut the plan need it.
        ready = mean is not None and self.human_now is not None
        if self.needs_plan and ready and self.at_rest and self.controller.state in ("idle", "done"):
            if self._plan_approach(mean):
                self.needs_plan = False
                self.phase = TaskPhase.APPROACH
                self.unreachable_since_s = None
                if self.unreachable_reported:
                    self.unreachable_reported = False
                    events.append(("reachable", "object back within reach"))
                events.append(("primitive", "approach (main trajectory to the grasp pose, segmented)"))
            else:
                if self.unreachable_since_s is None:
                    self.unreachable_since_s = t
                if not self.unreachable_reported:
                    self.unreachable_reported = True
                    tilt = self.geometry.approach_tilt(mean, c.reach_tolerance_m)
                    _, beyond = self.geometry.pregrasp_point(mean, tilt)
                    events.append(("unreachable", f"pre-grasp point {beyond:.3f} m beyond reach"))
                if t - self.unreachable_since_s >= c.unreachable_timeout_s:
                    events.append(("abort", f"object out of reach for {c.unreachable_timeout_s:g} s"))
                    self.needs_plan = False
                    self.phase = TaskPhase.ABORTING
                    self._plan_to(self.q_home)
        if self.phase is TaskPhase.HOLD:
            if obs.released:
                events.append(("primitive", "hold -> retreat"))
                if self._plan_retreat(t):
                    self.phase = TaskPhase.RETREAT
                else:
                    self.phase, self.after_brake = TaskPhase.BRAKING, TaskPhase.RETREAT
            elif not obs.grasped and t - self.gripper_closed_s > 0.1:
                self.gripper_closed = False
                self.phase = TaskPhase.CLOSE
                self._track(0.0)
                events.append(("gripper_open", "grasp missed"))

    def _after_step(
        self, t_s: float, cmd: ControllerCommand, planned: bool, events: list[tuple[str, str]]
    ) -> None:
        """The task's transitions from what the controller did this cycle."""
        if cmd.status.startswith("fault_"):
            # A latched fault is a safe stop, held: nothing here resets it (on a robot a person
            # would look first); the run ends as a fault.
            self.phase = TaskPhase.FAULTED
            return
        if cmd.replan_requested and cmd.state in ("stopped", "replanning"):
            # After a stop whose cause cleared, or MaxLoop: the arm is at rest; give it the
            # current phase's task again.
            self.controller.reset()
            self.cmd_q = np.asarray(cmd.q, dtype=float)
            events.append(("resume", f"new task after {cmd.status}"))
            self._restart(cmd)
            return
        if self.phase is TaskPhase.BRAKING:
            if cmd.state in ("suspended", "idle", "done") and self.at_rest:
                self.phase = self.after_brake
                self.cmd_q = np.asarray(cmd.q, dtype=float)
                self._plan_to(self.q_home)
            return
        if self.phase is TaskPhase.CLOSE and cmd.target is not None:
            flange = np.asarray(self.arm.fk(cmd.q))[:3, 3]
            if norm(np.asarray(cmd.target) - flange) < _GRASP_CLOSE_M:
                self.phase = TaskPhase.HOLD
                self.gripper_closed = True
                self.gripper_closed_s = t_s
                events.append(("gripper_close", "tool at the grasp point"))
                events.append(("primitive", "close -> hold"))
        if cmd.state != "done" or planned:
            return
        if self.phase is TaskPhase.APPROACH:
            self.phase = TaskPhase.CLOSE
            self.cmd_q = np.asarray(cmd.q, dtype=float)
            self._track(0.0)
            events.append(("primitive", "approach -> close"))
        elif self.phase is TaskPhase.RETREAT:
            self.phase = TaskPhase.DONE
            events.append(("done", "back home with the object"))
        elif self.phase is TaskPhase.ABORTING:
            self.phase = TaskPhase.ABORTED

    def _restart(self, cmd: ControllerCommand) -> None:
        """The phase's task again, from rest, after the controller asked for one."""
        if self.phase in (TaskPhase.WAITING, TaskPhase.APPROACH):
            self.needs_plan = True
        elif self.phase in (TaskPhase.CLOSE, TaskPhase.HOLD):
            self._track(0.0)
        elif self.phase in (TaskPhase.RETREAT, TaskPhase.BRAKING):
            # The plan home starts from rest: after braking (a stopped arm may back away).
            self.phase, self.after_brake = TaskPhase.BRAKING, TaskPhase.RETREAT
        elif self.phase is TaskPhase.ABORTING:
            self.phase, self.after_brake = TaskPhase.BRAKING, TaskPhase.ABORTING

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
            elif kind in ("replan_requested", "torque_over_threshold", "switched"):
                out.append((kind, str(detail)))
        return out


def _make_controller(arm: Arm, q_home: F64, cycle_s: float, tcp_from_flange_m: float, c: DriverConfig):  # noqa: ANN202
    """The controller with the simulated scene's planner, gripper and segmentation."""
    from lissom.collision import Margins, World
    from lissom.controller import Controller, ControllerConfig, PlannerConfig, SegmentationConfig
    from lissom.sim.geometry import gripper_capsules_in_flange
    from lissom.sim.scene import ARM_MOUNT_HEIGHT_M, static_boxes_in_base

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
            offering_margin_m=c.planner_offering_margin_m,
            speed_scale=c.planner_speed_scale,
        )
    elif c.planner != "straight":
        raise ValueError(f"DriverConfig.planner must be 'rrt_connect' or 'straight', got {c.planner!r}")
    return Controller(
        ControllerConfig(
            robot=arm,
            q0=q_home,
            cycle_s=cycle_s,
            measurement_noise_m=c.measurement_noise_m,
            process_noise=c.process_noise,
            tracker_model=c.controller_tracker_model,
            target_lost_s=c.lost_after_s,
            # Speed and separation monitoring's constant term, and the gripper the model lacks.
            stop_clearance_m=c.separation_margin_m,
            tool_capsules=gripper_capsules_in_flange(tcp_from_flange_m),
            planner=planner,
            segmentation=SegmentationConfig(
                grasp_distance_m=c.grasp_cut_m,
                entry_tolerance_m=c.entry_tolerance_m,
                entry_speed_m_s=c.entry_speed_m_s,
            ),
        )
    )
