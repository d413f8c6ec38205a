"""One simulated hand-over: the loop that owns the clock, the per-cycle log and the metrics.

Each control cycle (``run.control_cycle_s``): the person and the object move, the camera
captures and delivers what is due, the driver steps (timed), and the physics runs the cycle's
substeps with the servo reference interpolated from the previous command to the new one with
constant jerk. Then the grasp check: when the gripper closes with the tool point within
``GRASP_TOLERANCE_M`` of the object's grasp point, the robot has the object; the person lets go
``human.release_delay_s`` later, which is the hand-over time.

Speed (the simulation should run many times faster than real time, see bench/handover_bench.py):
the person, a closed-form function of time, is computed for blocks of cycles at once
(:class:`lissom.sim.person.PersonTrack`) and recomputed only when the person lets go or an
intrusion gets its goal; MjData's arrays are bound once; the log's columns are preallocated
arrays; the distances to the person are computed for the whole run after the loop. None of
this changes what is simulated: the events and metrics of every shipped scenario are those of
the cycle-by-cycle loop this replaced.

Frames: the log and the metrics are in the ``base`` frame (the scenario's robot base frame on
the floor); the driver sees the ``arm`` frame (see :mod:`lissom.sim.scene`). With a pan-tilt
head the camera measures in its own frame, and the measurements reach the drivers through the
robot computer's camera chain (:class:`lissom.sim.perception.HeadCameraChain`), which composes
``arm_from_camera`` from the head's delayed joint readings (:func:`_vision_in_arm`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt

from lissom import robot
from lissom.sim import person as P
from lissom.sim.camera import Measurement, StereoCamera
from lissom.sim.drivers import (
    Command,
    Driver,
    Observation,
    PerceivedPerson,
    PersonCapsules,
    VisionMeasurement,
    make_driver,
)
from lissom.sim.geometry import RobotCapsules, capsule_distances, norm
from lissom.sim.grasp import GRASP_POINT_ABOVE_CENTER_M
from lissom.sim.perception import HeadCameraChain, PanTiltHead
from lissom.sim.person import Person, PersonTrack
from lissom.sim.scenario import Scenario
from lissom.sim.scene import ARM_MOUNT_HEIGHT_M, TCP_FROM_FLANGE_M, Scene

__all__ = ["GRASP_TOLERANCE_M", "RunResult", "VideoFrames", "simulate"]

F64 = npt.NDArray[np.float64]

GRASP_TOLERANCE_M = 0.02
GRASP_LOST_M = 0.06
# After the driver reports done or aborted, keep simulating this long (the log shows it settle).
SETTLE_S = 0.5
# The person is computed at least this many control cycles ahead at a time (see PersonTrack).
PERSON_BLOCK_CYCLES = 100

ARM_IN_BASE = np.array([0.0, 0.0, ARM_MOUNT_HEIGHT_M])


@dataclass
class VideoFrames:
    """Simulator states sampled for the video (rendered after the run, outside the timing)."""

    t_s: list[float] = field(default_factory=list)
    qpos: list[F64] = field(default_factory=list)
    mocap_pos: list[F64] = field(default_factory=list)
    mocap_quat: list[F64] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)


@dataclass
class RunResult:
    """Everything a run produced: the per-cycle log (column name -> array or list of str),
    the events, timing, and the scenario and driver it ran."""

    scenario: Scenario
    driver_name: str
    log: dict[str, Any]
    events: list[dict[str, Any]]
    cycle_ns: F64
    cycle_cpu_ns: F64
    wall_s: float
    cpu_s: float
    simulated_s: float
    outcome: str
    handover_time_s: float | None
    contacts: int
    contact_steps: int
    vision_counts: dict[str, int]
    limits: dict[str, F64]
    video: VideoFrames | None
    scene: Scene
    # With a pan-tilt head: the simulated head (its true angles) and the arm's camera chain.
    camera_head: PanTiltHead | None = None
    camera_chain: HeadCameraChain | None = None
    controller_step_ns: F64 | None = None
    """Per cycle, the time inside the Rust ``Controller::step`` [ns] (NaN where the driver
    reported none); ``None`` when no cycle did (a Python driver)."""


def _to_arm(p: F64) -> F64:
    return p - ARM_IN_BASE


def _vision_in_arm(
    delivered: list[Measurement], chain: HeadCameraChain | None
) -> tuple[tuple[VisionMeasurement, ...], F64 | None]:
    """The measurements the drivers get (arm frame) and the newest of them in the base frame
    (for the log), from what the camera delivered: the one place camera frames are resolved."""
    if chain is None:
        if not delivered:
            return (), None
        return tuple(VisionMeasurement(m.t_s, _to_arm(m.position)) for m in delivered), delivered[-1].position
    in_arm = chain.to_arm(delivered)
    return in_arm, (in_arm[-1].position + ARM_IN_BASE if in_arm else None)


def _make_head(scenario: Scenario, object_start_m: F64) -> tuple[PanTiltHead | None, HeadCameraChain | None]:
    """The scenario's pan-tilt head and the arm's camera chain for it (None, None: no head)."""
    if not scenario.head.enabled:
        return None, None
    head_base_m = np.array(scenario.vision.camera_position, dtype=float)
    head = PanTiltHead(
        scenario.head, head_base_m=head_base_m, aim_at_m=object_start_m, cycle_s=scenario.run.control_cycle_s
    )
    arm_from_base = np.eye(4)
    arm_from_base[:3, 3] = -ARM_IN_BASE
    return head, HeadCameraChain(head_base_m=head_base_m, arm_from_base=arm_from_base)


def _window_edges(windows: tuple[tuple[float, float], ...], kind: str) -> list[tuple[float, str, str]]:
    out = []
    for i, (start, end) in enumerate(windows):
        out.append((start, f"{kind}_start", f"window {i}: {start:g}-{end:g} s"))
        out.append((end, f"{kind}_end", f"window {i}"))
    return out


def simulate(
    scenario: Scenario,
    driver: str | Driver = "reactive",
    *,
    record_video: bool = False,
    progress: Callable[[float], None] | None = None,
) -> RunResult:
    """Run ``scenario`` with ``driver`` (a name for :func:`lissom.sim.drivers.make_driver` or a
    driver object) and return the log and the raw counts the metrics are computed from."""
    run = scenario.run
    cycle_s = run.control_cycle_s
    substeps = round(cycle_s / run.physics_step_s)
    h = run.physics_step_s
    tau_col = (np.arange(1, substeps + 1) * h)[:, None]
    half_tau_col = 0.5 * tau_col
    arm = robot.lwr4()
    if isinstance(driver, str):
        drv: Driver = make_driver(driver, arm, cycle_s=cycle_s, tcp_from_flange_m=TCP_FROM_FLANGE_M)
    else:
        drv = driver
    q_home = getattr(drv, "q_home", None)
    if q_home is None:
        q_home = make_driver("reactive", arm, cycle_s=cycle_s, tcp_from_flange_m=TCP_FROM_FLANGE_M).q_home
    n_cycles = int(math.floor(run.duration_s / cycle_s + 1e-9)) + 1
    person = Person(scenario.human, run.seed)
    camera = StereoCamera(scenario.vision, run.seed)
    scene = Scene(scenario, person.state(0.0))
    model, data = scene.model, scene.data
    camera_head, camera_chain = _make_head(
        scenario, person.state(0.0).hand + np.array([0.0, 0.0, P.OBJECT_ABOVE_HAND_M])
    )
    # The timed part starts here: what follows replaces work the loop did per cycle.
    wall_start = time.perf_counter()
    cpu_start = time.thread_time()
    # The person on the cycles' grid, computed a block of cycles at a time ahead of the loop;
    # rows are recomputed from the cycle where the person lets go or an intrusion gets its goal
    # (see PersonTrack). Rows [0, person_filled) are valid.
    track = PersonTrack.empty(np.arange(n_cycles) * cycle_s)
    person_filled = 0
    scene.set_robot_state(np.asarray(q_home))
    robot_caps = RobotCapsules(arm, TCP_FROM_FLANGE_M)
    limits = {k: np.asarray(v) for k, v in arm.joint_limits.items()}
    # MjData's arrays never move: bind the views once instead of wrapping them on every access.
    qpos, qvel, qacc = data.qpos, data.qvel, data.qacc
    ctrl, qfrc_applied, qfrc_bias = data.ctrl, data.qfrc_applied, data.qfrc_bias
    qfrc_constraint, actuator_force = data.qfrc_constraint, data.actuator_force
    tcp_xpos, tcp_xmat = data.site_xpos[scene.tcp_site], data.site_xmat[scene.tcp_site]
    velocity_lead_s = scene.velocity_lead_s
    mass_times_qdd = np.zeros(model.nv)

    # The person in the scene's mocap order and in the arm frame (what the driver sees).
    person_pos = np.zeros((n_cycles, len(P.CAPSULE_NAMES), 3))
    person_quat = np.zeros((n_cycles, len(P.CAPSULE_NAMES), 4))
    person_a = np.zeros_like(track.a)
    person_b = np.zeros_like(track.b)
    head_in_arm = np.zeros_like(track.head)

    def fill_person(start: int, stop: int) -> None:
        person.fill(track, start, stop)
        person_pos[start:stop], person_quat[start:stop] = scene.person_poses(track, start, stop)
        np.subtract(track.a[start:stop], ARM_IN_BASE, out=person_a[start:stop])
        np.subtract(track.b[start:stop], ARM_IN_BASE, out=person_b[start:stop])
        np.subtract(track.head[start:stop], ARM_IN_BASE, out=head_in_arm[start:stop])

    # The camera's occluders: the person's head and other arm, and the arm's links (not the last
    # links and the gripper: they are next to the object when grasping).
    occluding_rows = [
        i for i, name in enumerate(P.CAPSULE_NAMES) if name.startswith("left") or name == "head"
    ]
    n_robot_occluders = len(robot_caps.radius) - 3
    occluder_r = np.concatenate([track.radius_m[occluding_rows], robot_caps.radius[:n_robot_occluders]])
    occluder_a = np.zeros((len(occluder_r), 3))
    occluder_b = np.zeros((len(occluder_r), 3))
    n_person_occluders = len(occluding_rows)

    dofs = arm.dofs
    log: dict[str, Any] = {
        "t_s": np.full(n_cycles, np.nan),
        "state": [],
        "mode": [],
        "primitive": [],
        "frame": [],
        "speed_factor": np.ones(n_cycles),
        "cost": np.zeros(n_cycles),
        "separation_slack_m": np.full(n_cycles, np.inf),
        "q_cmd": np.zeros((n_cycles, dofs)),
        "qd_cmd": np.zeros((n_cycles, dofs)),
        "qdd_cmd": np.zeros((n_cycles, dofs)),
        "jerk_cmd": np.zeros((n_cycles, dofs)),
        "q_meas": np.zeros((n_cycles, dofs)),
        "qd_meas": np.zeros((n_cycles, dofs)),
        "qdd_meas": np.zeros((n_cycles, dofs)),
        "tau_ext": np.zeros((n_cycles, dofs)),
        "tau_motor": np.zeros((n_cycles, dofs)),
        "target_truth": np.zeros((n_cycles, 3)),
        "target_estimate": np.full((n_cycles, 3), np.nan),
        "target_measurement": np.full((n_cycles, 3), np.nan),
        "tcp_meas": np.zeros((n_cycles, 3)),
        "min_human_distance_m": np.zeros(n_cycles),
        "min_hand_distance_m": np.zeros(n_cycles),
        "looking_away": np.zeros(n_cycles),
        "grasped": np.zeros(n_cycles, dtype=bool),
        "contact": np.zeros(n_cycles, dtype=bool),
        "events": [],
    }
    # The log's columns as locals: one store per column and cycle, no dictionary lookups.
    log_t, log_grasped, log_contact = log["t_s"], log["grasped"], log["contact"]
    log_state, log_mode, log_primitive, log_frame, log_events = (
        log["state"],
        log["mode"],
        log["primitive"],
        log["frame"],
        log["events"],
    )
    log_speed, log_cost, log_slack = log["speed_factor"], log["cost"], log["separation_slack_m"]
    log_q_cmd, log_qd_cmd, log_qdd_cmd, log_jerk_cmd = (
        log["q_cmd"],
        log["qd_cmd"],
        log["qdd_cmd"],
        log["jerk_cmd"],
    )
    log_q, log_qd, log_qdd = log["q_meas"], log["qd_meas"], log["qdd_meas"]
    log_tau_ext, log_tau_motor, log_tcp = log["tau_ext"], log["tau_motor"], log["tcp_meas"]
    log_truth, log_estimate, log_measurement = (
        log["target_truth"],
        log["target_estimate"],
        log["target_measurement"],
    )
    events: list[dict[str, Any]] = []
    pending_scenario_events = sorted(
        _window_edges(scenario.human.distractions, "distraction")
        + _window_edges(scenario.human.intrusions, "intrusion")
        + _window_edges(scenario.vision.dropouts, "dropout"),
        key=lambda e: e[0],
    )
    cycle_ns = np.zeros(n_cycles)
    cycle_cpu_ns = np.zeros(n_cycles)
    controller_step_ns = np.full(n_cycles, np.nan)
    video = VideoFrames() if record_video else None
    video_period_s = 1.0 / run.video_fps
    next_video_s = 0.0

    # The person's perception: captured every control cycle (a body tracker runs at the
    # control rate, on the camera's images: none during a dropout), delivered
    # ``vision.latency_s`` later and stamped with the capture time; the driver gets the newest
    # delivered one (None before the first), so the controller sees the observation's age.
    person_queue: list[tuple[float, PerceivedPerson]] = []
    perceived: PerceivedPerson | None = None
    vision = scenario.vision

    def person_dropout(t_s: float) -> bool:
        return any(start <= t_s < end for start, end in vision.dropouts)

    prev_q = np.asarray(q_home, dtype=float).copy()
    prev_qd = np.zeros(dofs)
    prev_qdd = np.zeros(dofs)
    grasped = False
    miss_reported = False
    released = False
    grasp_t_s: float | None = None
    handover_time_s: float | None = None
    object_in_tcp: F64 | None = None
    object_quat_rel: F64 | None = None
    contacts = 0
    contact_steps = 0
    in_contact = False
    has_intrusions = bool(scenario.human.intrusions)
    intrusion_started: set[int] = set()
    final_state = "executing"
    end_at_s: float | None = None
    last_measurement: F64 | None = None
    tmp_quat = np.zeros(4)
    grasp_point_offset = np.array([0.0, 0.0, GRASP_POINT_ABOVE_CENTER_M])
    progress_every = max(1, n_cycles // 100)
    row_events: list[str] = []

    def event(kind: str, detail: str, t_s: float) -> None:
        events.append({"t_s": round(t_s, 6), "kind": kind, "detail": detail})
        row_events.append(kind)

    k_last = -1

    for k in range(n_cycles):
        t = k * cycle_s
        row_events = []

        while pending_scenario_events and pending_scenario_events[0][0] <= t + 1e-9:
            t_e, kind, detail = pending_scenario_events.pop(0)
            event(kind, detail, t_e)

        # ---- the person and the object ----
        if k == person_filled:
            # Blocks grow with the run (each as long as the run so far): few calls, and at most
            # about half of the rows computed are never used.
            person_filled = min(k + max(PERSON_BLOCK_CYCLES, k), n_cycles)
            fill_person(k, person_filled)
        if has_intrusions:
            intrusion = person.intrusion_index(t)
            if intrusion is not None and intrusion not in intrusion_started:
                intrusion_started.add(intrusion)
                person.set_intrusion_goal(intrusion, np.array(tcp_xpos), t)
                fill_person(k, person_filled)
        scene.set_person_poses(person_pos[k], person_quat[k])
        if released and object_in_tcp is not None and object_quat_rel is not None:
            rot = tcp_xmat.reshape(3, 3)
            center = tcp_xpos + rot @ object_in_tcp
            mujoco.mju_mat2Quat(tmp_quat, (rot @ _quat_to_mat(object_quat_rel)).reshape(-1))
            scene.set_object(center, tmp_quat)
        else:
            center = track.object_center[k]
            scene.set_object(center)
        grasp_point = center + grasp_point_offset

        # ---- the camera: capture what is due (occluded by the other arm and the arm's links) ----
        if not person_dropout(t):
            person_queue.append(
                (
                    t + vision.latency_s,
                    PerceivedPerson(
                        t_s=t,
                        head=head_in_arm[k].copy(),
                        gaze=track.gaze[k].copy(),
                        person=PersonCapsules(
                            P.CAPSULE_NAMES,
                            person_a[k].copy(),
                            person_b[k].copy(),
                            track.radius_m,
                            track.offering[k].copy(),
                        ),
                    ),
                )
            )
        while person_queue and person_queue[0][0] <= t + 1e-9:
            perceived = person_queue.pop(0)[1]
        if camera_head is not None and camera_chain is not None:
            # The head reads its joints (for the arm, later), then turns over the cycle. Its
            # bodies touch nothing: they are posed only for the video.
            for reading in camera_head.step(t, target_m=center):
                camera_chain.add_reading(reading)
            if video is not None:
                scene.set_head(*camera_head.angles_at(t))
        if camera.due(t):
            a0, a1, _ = robot_caps.at(qpos)
            occluder_a[:n_person_occluders] = track.a[k, occluding_rows]
            occluder_b[:n_person_occluders] = track.b[k, occluding_rows]
            np.add(a0[:n_robot_occluders], ARM_IN_BASE, out=occluder_a[n_person_occluders:])
            np.add(a1[:n_robot_occluders], ARM_IN_BASE, out=occluder_b[n_person_occluders:])
            occluders = (occluder_a, occluder_b, occluder_r)
            while camera.due(t):
                if camera_head is not None:
                    camera.place(camera_head.base_from_camera(camera.next_capture_s))
                camera.capture(camera.next_capture_s, center, occluders)
        measurements_in_arm, newest_in_base = _vision_in_arm(camera.deliver(t), camera_chain)
        if newest_in_base is not None:
            last_measurement = newest_in_base

        # ---- the driver ----
        obs = Observation(
            t_s=t,
            q=qpos.copy(),
            qd=qvel.copy(),
            tau_ext=qfrc_constraint.copy(),
            measurements=measurements_in_arm,
            head=head_in_arm[k],
            gaze=track.gaze[k],
            person=PersonCapsules(
                P.CAPSULE_NAMES, person_a[k], person_b[k], track.radius_m, track.offering[k]
            ),
            grasped=grasped,
            released=released,
            perceived=perceived,
        )
        t0 = time.perf_counter_ns()
        c0 = time.thread_time_ns()
        cmd: Command = drv.step(obs)
        cycle_cpu_ns[k] = time.thread_time_ns() - c0
        cycle_ns[k] = time.perf_counter_ns() - t0
        for kind, detail in cmd.events:
            event(kind, detail, t)
        final_state = cmd.state

        # ---- physics: the cycle's substeps, reference with constant jerk from the last command ----
        q_new = np.asarray(cmd.q, dtype=float)
        qd_new = np.asarray(cmd.qd, dtype=float)
        qdd_new = np.asarray(cmd.qdd, dtype=float)
        jerk_ref = (qdd_new - prev_qdd) / cycle_s
        # All substeps' references at once: (substeps, dofs).
        tau_jerk = tau_col * jerk_ref
        q_refs = prev_q + tau_col * (prev_qd + tau_col * (0.5 * prev_qdd + tau_jerk / 6.0))
        qd_refs = prev_qd + tau_col * (prev_qdd + half_tau_col * jerk_ref)
        qdd_refs = prev_qdd + tau_jerk
        # The servo (Scene.servo, inlined): position actuators aimed ahead by the velocity lead,
        # plus the model-based feed-forward M qdd_ref + bias.
        ctrl_refs = q_refs + velocity_lead_s * qd_refs
        contact_in_cycle = False
        for s in range(substeps):
            ctrl[:] = ctrl_refs[s]
            mujoco.mj_mulM(model, data, mass_times_qdd, qdd_refs[s])
            np.add(qfrc_bias, mass_times_qdd, out=qfrc_applied)
            mujoco.mj_step(model, data)
            if data.ncon:
                n = scene.robot_person_contacts()
                if n:
                    contact_steps += 1
                    contact_in_cycle = True
                    if not in_contact:
                        contacts += 1
                        event("contact", f"robot touches the person ({n} contact points)", float(data.time))
                    in_contact = True
                else:
                    in_contact = False
            else:
                in_contact = False
        # The command is the state at the end of the cycle; start the next cycle from it exactly.
        prev_q, prev_qd, prev_qdd = q_new, qd_new, qdd_new
        t_end = t + cycle_s

        # ---- the grasp check and the person letting go ----
        tcp = np.array(tcp_xpos)
        if cmd.gripper_closed and not grasped:
            miss = norm(tcp - grasp_point)
            if miss <= GRASP_TOLERANCE_M:
                grasped = True
                grasp_t_s = t_end
                rot = scene.tcp_rotation()
                object_in_tcp = rot.T @ (center - tcp)
                object_quat_rel = _mat_to_quat(rot.T)
                event("grasp", f"object grasped, tool point {miss * 1000:.1f} mm from the grasp point", t_end)
            elif not miss_reported:
                miss_reported = True
                event("grasp_missed", f"gripper closed {miss * 1000:.1f} mm from the grasp point", t_end)
        if not cmd.gripper_closed:
            miss_reported = False
        if grasped and not released:
            if not cmd.gripper_closed:
                grasped = False
                event("grasp_lost", "gripper opened before the person let go", t_end)
            elif norm(tcp - grasp_point) > GRASP_LOST_M:
                grasped = False
                event("grasp_lost", "object slipped out of the gripper", t_end)
            elif grasp_t_s is not None and t_end >= grasp_t_s + scenario.human.release_delay_s:
                released = True
                person.release(t_end)
                fill_person(k + 1, person_filled)
                handover_time_s = t_end
                event("release", "the person lets go: hand-over complete", t_end)

        # ---- log (the distances to the person are computed for the whole run after the loop) ----
        log_t[k] = t
        log_state.append(cmd.state)
        log_mode.append(cmd.mode)
        log_primitive.append(cmd.primitive)
        log_frame.append(cmd.frame)
        log_speed[k] = cmd.speed_factor
        log_cost[k] = cmd.cost
        log_slack[k] = cmd.separation_slack_m
        log_q_cmd[k] = q_new
        log_qd_cmd[k] = qd_new
        log_qdd_cmd[k] = qdd_new
        log_jerk_cmd[k] = cmd.jerk
        log_q[k] = qpos
        log_qd[k] = qvel
        log_qdd[k] = qacc
        log_tau_ext[k] = qfrc_constraint
        np.add(actuator_force, qfrc_applied, out=log_tau_motor[k])
        log_truth[k] = center
        if cmd.target_estimate is not None:
            np.add(cmd.target_estimate, ARM_IN_BASE, out=log_estimate[k])
        if newest_in_base is not None:
            log_measurement[k] = newest_in_base
        log_tcp[k] = tcp
        log_grasped[k] = grasped
        log_contact[k] = contact_in_cycle
        log_events.append(";".join(row_events))
        if cmd.controller_step_ns is not None:
            controller_step_ns[k] = cmd.controller_step_ns
        k_last = k

        if video is not None and t + 1e-9 >= next_video_s:
            next_video_s += video_period_s
            scene.set_markers(
                None if cmd.target_estimate is None else np.asarray(cmd.target_estimate) + ARM_IN_BASE,
                last_measurement,
            )
            video.t_s.append(t)
            video.qpos.append(np.array(data.qpos))
            video.mocap_pos.append(np.array(data.mocap_pos))
            video.mocap_quat.append(np.array(data.mocap_quat))
            video.labels.append(f"t={t:5.2f} s  {cmd.state}/{cmd.primitive}")
        if progress is not None and k % progress_every == 0:
            progress(t / run.duration_s)
        if cmd.state in ("done", "aborted", "fault") and end_at_s is None:
            end_at_s = t + SETTLE_S + (2.0 if cmd.state == "aborted" else 0.0)
        if end_at_s is not None and t >= end_at_s:
            break

    n = k_last + 1
    for key, value in log.items():
        if isinstance(value, np.ndarray):
            log[key] = value[:n]
    log["looking_away"] = track.looking_away[:n].copy()
    # Surface distances from every robot capsule to every body part, all cycles in one go:
    # (n, robot, person) -> nearest robot capsule per body part -> the body / the offering arm.
    robot_a, robot_b = robot_caps.at_many(log["q_meas"])
    d = capsule_distances(
        robot_a, robot_b, robot_caps.radius[None, :], person_a[:n], person_b[:n], track.radius_m[None, :]
    ).min(axis=1)
    offering = track.offering[:n]
    log["min_human_distance_m"] = np.where(offering, np.inf, d).min(axis=1)
    hand = np.where(offering, d, np.inf).min(axis=1)
    # Once the person has let go nothing is offered; the right hand stands in.
    right_hand = P.CAPSULE_NAMES.index("right_hand")
    log["min_hand_distance_m"] = np.where(offering.any(axis=1), hand, d[:, right_hand])
    # The timed part ends here: the real-time factor covers the loop and the log's distances.
    wall_s = time.perf_counter() - wall_start
    cpu_s = time.thread_time() - cpu_start
    if progress is not None:
        progress(1.0)
    qdd_meas = log["qdd_meas"]
    log["jerk_meas"] = (
        np.vstack([np.zeros((1, dofs)), np.diff(qdd_meas, axis=0) / cycle_s]) if n > 1 else qdd_meas * 0
    )
    if released:
        outcome = "handed_over"
    elif final_state in ("aborted", "fault"):
        outcome = final_state
    else:
        outcome = "timeout"
    counts = {status: 0 for status in ("measured", "outlier", "dropout", "occluded")}
    for c in camera.captures:
        counts[c.status] += 1
    counts["delivered"] = len(camera.delivered)
    return RunResult(
        scenario=scenario,
        driver_name=getattr(drv, "name", type(drv).__name__),
        log=log,
        events=events,
        cycle_ns=cycle_ns[:n],
        cycle_cpu_ns=cycle_cpu_ns[:n],
        wall_s=wall_s,
        cpu_s=cpu_s,
        simulated_s=n * cycle_s,
        outcome=outcome,
        handover_time_s=handover_time_s,
        contacts=contacts,
        contact_steps=contact_steps,
        vision_counts=counts,
        limits=limits,
        video=video,
        scene=scene,
        camera_head=camera_head,
        camera_chain=camera_chain,
        controller_step_ns=None if np.isnan(controller_step_ns[:n]).all() else controller_step_ns[:n],
    )


def _quat_to_mat(q: F64) -> F64:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, q)
    return m.reshape(3, 3)


def _mat_to_quat(m: F64) -> F64:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(m).reshape(-1))
    return q


# Used by the person module's constants, re-exported for the report's captions.
OBJECT_ABOVE_HAND_M = P.OBJECT_ABOVE_HAND_M
