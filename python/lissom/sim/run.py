"""One simulated hand-over: the loop that owns the clock, the per-cycle log and the metrics.

Each control cycle (``run.control_cycle_s``): the person and the object move, the camera
captures and delivers what is due, the driver steps (timed), and the physics runs the cycle's
substeps with the servo reference interpolated from the previous command to the new one with
constant jerk. Then the grasp check: when the gripper closes with the tool point within
``GRASP_TOLERANCE_M`` of the object's grasp point, the robot has the object; the person lets go
``human.release_delay_s`` later, which is the hand-over time.

Frames: the log and the metrics are in the ``base`` frame (the scenario's robot base frame on
the floor); the driver sees the ``arm`` frame (see :mod:`lissom.sim.scene`).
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
from lissom.sim.camera import StereoCamera
from lissom.sim.drivers import (
    Command,
    Driver,
    Observation,
    PersonCapsule,
    VisionMeasurement,
    make_driver,
)
from lissom.sim.geometry import RobotCapsules, capsule_distances, norm
from lissom.sim.person import Person
from lissom.sim.scenario import Scenario
from lissom.sim.scene import ARM_MOUNT_HEIGHT_M, TCP_FROM_FLANGE_M, Scene

__all__ = ["GRASP_TOLERANCE_M", "RunResult", "VideoFrames", "simulate"]

F64 = npt.NDArray[np.float64]

GRASP_TOLERANCE_M = 0.02
GRASP_LOST_M = 0.06
# The object's grasp point, above its centre (between the fingers when grasped from the side).
GRASP_POINT_ABOVE_CENTER_M = 0.02
# After the driver reports done or aborted, keep simulating this long (the log shows it settle).
SETTLE_S = 0.5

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


def person_arrays(caps: tuple[PersonCapsule, ...]) -> tuple[F64, F64, F64]:
    return (
        np.array([c.a for c in caps]),
        np.array([c.b for c in caps]),
        np.array([c.radius_m for c in caps]),
    )


def _to_arm(p: F64) -> F64:
    return p - ARM_IN_BASE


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
    arm = robot.lwr4()
    if isinstance(driver, str):
        drv: Driver = make_driver(driver, arm, cycle_s=cycle_s, tcp_from_flange_m=TCP_FROM_FLANGE_M)
    else:
        drv = driver
    q_home = getattr(drv, "q_home", None)
    if q_home is None:
        q_home = make_driver("reactive", arm, cycle_s=cycle_s, tcp_from_flange_m=TCP_FROM_FLANGE_M).q_home
    person = Person(scenario.human, run.seed)
    camera = StereoCamera(scenario.vision, run.seed)
    scene = Scene(scenario, person.state(0.0))
    model, data = scene.model, scene.data
    scene.set_robot_state(np.asarray(q_home))
    robot_caps = RobotCapsules(arm, TCP_FROM_FLANGE_M)
    limits = {k: np.asarray(v) for k, v in arm.joint_limits.items()}

    n_cycles = int(math.floor(run.duration_s / cycle_s + 1e-9)) + 1
    dofs = arm.dofs
    log: dict[str, Any] = {
        "t_s": np.full(n_cycles, np.nan),
        "state": [],
        "mode": [],
        "primitive": [],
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
        "events": [],
    }
    events: list[dict[str, Any]] = []
    pending_scenario_events = sorted(
        _window_edges(scenario.human.distractions, "distraction")
        + _window_edges(scenario.human.intrusions, "intrusion")
        + _window_edges(scenario.vision.dropouts, "dropout"),
        key=lambda e: e[0],
    )
    cycle_ns = np.zeros(n_cycles)
    cycle_cpu_ns = np.zeros(n_cycles)
    n_person = len(person.state(0.0).capsules)
    robot_a = np.zeros((n_cycles, len(robot_caps.radius), 3))
    robot_b = np.zeros_like(robot_a)
    person_a = np.zeros((n_cycles, n_person, 3))
    person_b = np.zeros_like(person_a)
    person_r = np.zeros((n_cycles, n_person))
    person_offering = np.zeros((n_cycles, n_person), dtype=bool)
    video = VideoFrames() if record_video else None
    video_period_s = 1.0 / run.video_fps
    next_video_s = 0.0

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
    intrusion_started: set[int] = set()
    final_state = "executing"
    end_at_s: float | None = None
    last_measurement: F64 | None = None
    tmp_quat = np.zeros(4)
    progress_every = max(1, n_cycles // 100)
    wall_start = time.perf_counter()
    cpu_start = time.thread_time()
    k_last = -1

    for k in range(n_cycles):
        t = k * cycle_s
        row_events: list[str] = []

        def event(kind: str, detail: str, t_s: float = t, row: list[str] = row_events) -> None:
            events.append({"t_s": round(t_s, 6), "kind": kind, "detail": detail})
            row.append(kind)

        while pending_scenario_events and pending_scenario_events[0][0] <= t + 1e-9:
            t_e, kind, detail = pending_scenario_events.pop(0)
            event(kind, detail, t_e)

        # ---- the person and the object ----
        intrusion = person.intrusion_index(t)
        if intrusion is not None and intrusion not in intrusion_started:
            intrusion_started.add(intrusion)
            person.set_intrusion_goal(intrusion, scene.tcp_in_base(), t)
        pstate = person.state(t)
        scene.set_person(pstate)
        if released and object_in_tcp is not None and object_quat_rel is not None:
            rot = scene.tcp_rotation()
            center = scene.tcp_in_base() + rot @ object_in_tcp
            mujoco.mju_mat2Quat(tmp_quat, (rot @ _quat_to_mat(object_quat_rel)).reshape(-1))
            scene.set_object(center, tmp_quat)
        else:
            center = person.object_center(t)
            scene.set_object(center)
        grasp_point = center + np.array([0.0, 0.0, GRASP_POINT_ABOVE_CENTER_M])

        # ---- the camera: capture what is due (occluded by the other arm and the arm's links) ----
        if camera.due(t):
            occluders = [
                (c.a, c.b, c.radius_m)
                for c in pstate.capsules
                if c.name.startswith("left") or c.name == "head"
            ]
            a0, a1, ar = robot_caps.at(data.qpos)
            # The last links and the gripper are next to the object when grasping; leave them out.
            occluders += [
                (a0[i] + ARM_IN_BASE, a1[i] + ARM_IN_BASE, float(ar[i])) for i in range(len(ar) - 3)
            ]
            while camera.due(t):
                camera.capture(camera.next_capture_s, center, occluders)
        delivered = camera.deliver(t)
        if delivered:
            last_measurement = delivered[-1].position

        # ---- the driver ----
        person_caps = tuple(
            PersonCapsule(c.name, _to_arm(c.a), _to_arm(c.b), c.radius_m, c.offering) for c in pstate.capsules
        )
        obs = Observation(
            t_s=t,
            q=np.array(data.qpos),
            qd=np.array(data.qvel),
            tau_ext=np.array(data.qfrc_constraint),
            measurements=tuple(VisionMeasurement(m.t_s, _to_arm(m.position)) for m in delivered),
            head=_to_arm(pstate.head),
            gaze=pstate.gaze,
            person=person_caps,
            grasped=grasped,
            released=released,
        )
        t0 = time.perf_counter_ns()
        c0 = time.thread_time_ns()
        cmd: Command = drv.step(obs)
        cycle_cpu_ns[k] = time.thread_time_ns() - c0
        cycle_ns[k] = time.perf_counter_ns() - t0
        for kind, detail in cmd.events:
            event(kind, detail)
        final_state = cmd.state

        # ---- physics: the cycle's substeps, reference with constant jerk from the last command ----
        q_new = np.asarray(cmd.q, dtype=float)
        qd_new = np.asarray(cmd.qd, dtype=float)
        qdd_new = np.asarray(cmd.qdd, dtype=float)
        jerk_ref = (qdd_new - prev_qdd) / cycle_s
        # All substeps' references at once: (substeps, dofs).
        q_refs = prev_q + tau_col * (prev_qd + tau_col * (0.5 * prev_qdd + tau_col * jerk_ref / 6.0))
        qd_refs = prev_qd + tau_col * (prev_qdd + 0.5 * tau_col * jerk_ref)
        qdd_refs = prev_qdd + tau_col * jerk_ref
        for s in range(substeps):
            scene.servo(q_refs[s], qd_refs[s], qdd_refs[s])
            mujoco.mj_step(model, data)
            if data.ncon:
                n = scene.robot_person_contacts()
                if n:
                    contact_steps += 1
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
        tcp = scene.tcp_in_base()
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
                handover_time_s = t_end
                event("release", "the person lets go: hand-over complete", t_end)

        # ---- log ----
        log["t_s"][k] = t
        log["state"].append(cmd.state)
        log["mode"].append(cmd.mode)
        log["primitive"].append(cmd.primitive)
        log["q_cmd"][k] = q_new
        log["qd_cmd"][k] = qd_new
        log["qdd_cmd"][k] = qdd_new
        log["jerk_cmd"][k] = np.asarray(cmd.jerk, dtype=float)
        log["q_meas"][k] = data.qpos
        log["qd_meas"][k] = data.qvel
        log["qdd_meas"][k] = data.qacc
        log["tau_ext"][k] = data.qfrc_constraint
        log["tau_motor"][k] = data.actuator_force + data.qfrc_applied
        log["target_truth"][k] = center
        if cmd.target_estimate is not None:
            log["target_estimate"][k] = np.asarray(cmd.target_estimate) + ARM_IN_BASE
        if delivered:
            log["target_measurement"][k] = delivered[-1].position
        log["tcp_meas"][k] = tcp
        # The distances to the person are computed for the whole run at once after the loop.
        robot_a[k], robot_b[k], _ = robot_caps.at(data.qpos)
        person_a[k], person_b[k], person_r[k] = person_arrays(person_caps)
        person_offering[k] = [c.offering for c in person_caps]
        log["looking_away"][k] = person.looking_away(t)
        log["grasped"][k] = grasped
        log["events"].append(";".join(row_events))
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
        if cmd.state in ("done", "aborted") and end_at_s is None:
            end_at_s = t + SETTLE_S + (2.0 if cmd.state == "aborted" else 0.0)
        if end_at_s is not None and t >= end_at_s:
            break

    n = k_last + 1
    for key, value in log.items():
        if isinstance(value, np.ndarray):
            log[key] = value[:n]
    # Surface distances from every robot capsule to every body part, all cycles in one go:
    # (n, robot, person) -> nearest robot capsule per body part -> the body / the offering arm.
    d = capsule_distances(
        robot_a[:n], robot_b[:n], robot_caps.radius[None, :], person_a[:n], person_b[:n], person_r[:n]
    ).min(axis=1)
    offering = person_offering[:n]
    log["min_human_distance_m"] = np.where(offering, np.inf, d).min(axis=1)
    hand = np.where(offering, d, np.inf).min(axis=1)
    # Once the person has let go nothing is offered; the right hand (index 4) stands in.
    log["min_hand_distance_m"] = np.where(offering.any(axis=1), hand, d[:, 4])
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
    elif final_state == "aborted":
        outcome = "aborted"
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
