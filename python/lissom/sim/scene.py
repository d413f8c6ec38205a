# ruff: noqa: E501  (MJCF and HTML templates read better unwrapped)
"""The MuJoCo scene: floor, lights, a table, the LWR-IV on a pedestal, the person and the object.

Frames: ``base`` is the robot base frame of the scenarios, on the floor under the pedestal (x
toward the person's side of the room, z up); ``arm`` is the LWR-IV's own base on top of the
pedestal, ``base_from_arm`` a pure translation of ``ARM_MOUNT_HEIGHT_M`` up. The arm comes from
``lissom.robot.lwr4().mjcf()`` (the same model the kinematics use), merged into this world
with a small parallel gripper added at the flange.

The arm is driven by its position actuators. Each physics step the reference is the commanded
state extrapolated with the commanded jerk, and ``qfrc_applied`` carries the feed-forward a
torque-controlled arm like the LWR-IV gives its joint controllers: gravity and Coriolis
compensation, inertia times the commanded acceleration, and the actuators' damping times the
commanded velocity (so that the servo does not lag behind a moving reference).

With a pan-tilt head (``[head]``), the camera sits on two mocap bodies, ``head_pan`` at
``vision.camera_position`` and ``head_tilt`` on top of it, posed from the head's angles
(:meth:`Scene.set_head`, every cycle of a run that records a video: they touch nothing; no
joints, so the arm's 7 DoF stay the model's only ones), with the camera body ``head_camera``
fixed on the tilt link.

The person and the object are mocap bodies: they move as the scenario says and push the robot
if it runs into them. Contacts are counted between the robot's and the person's geoms only; the
object takes part in no contact (the grasp is a grasp check, see :mod:`lissom.sim.run`).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import numpy.typing as npt

from lissom import robot
from lissom.sim import person as P
from lissom.sim.geometry import norm
from lissom.sim.perception import CAMERA_AHEAD_OF_TILT_M, TILT_ABOVE_PAN_M
from lissom.sim.person import PersonState, PersonTrack
from lissom.sim.scenario import Scenario

__all__ = ["ARM_MOUNT_HEIGHT_M", "TCP_FROM_FLANGE_M", "Scene", "build_mjcf"]

F64 = npt.NDArray[np.float64]

ARM_MOUNT_HEIGHT_M = 0.4
TABLE_IN_BASE_M = np.array([-0.15, -0.75, 0.0])
"""Where the table stands (base frame, on the floor)."""
_TABLE_BOXES = (
    (np.array([0.0, 0.0, 0.72]), np.array([0.4, 0.25, 0.02])),
    (np.array([0.35, 0.2, 0.35]), np.array([0.02, 0.02, 0.35])),
    (np.array([-0.35, 0.2, 0.35]), np.array([0.02, 0.02, 0.35])),
    (np.array([0.35, -0.2, 0.35]), np.array([0.02, 0.02, 0.35])),
    (np.array([-0.35, -0.2, 0.35]), np.array([0.02, 0.02, 0.35])),
)
"""The table's top and legs: (centre relative to ``TABLE_IN_BASE_M``, half extents) [m]."""


def static_boxes_in_base() -> list[tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]:
    """The static obstacles the arm can reach (the table's top and legs) as axis-aligned boxes,
    ``(centre, half extents)`` in the base frame [m]. The floor and the pedestal the arm stands
    on are left out: the arm's base link touches them by construction."""
    return [(TABLE_IN_BASE_M + c, h.copy()) for c, h in _TABLE_BOXES]


# The tool centre point sits between the fingers, this far along the flange's z axis.
TCP_FROM_FLANGE_M = 0.125
VIDEO_WIDTH = 640
VIDEO_HEIGHT = 480

# Contact bits: the robot collides with the person and the static world; the person only with
# the robot; the object with nothing.
_ROBOT = 'contype="1" conaffinity="1"'
_PERSON = 'contype="2" conaffinity="1"'
_STATIC = 'contype="4" conaffinity="1"'
_NONE = 'contype="0" conaffinity="0"'

_PERSON_SEGMENTS = (
    # (body name, capsule name in PersonState, half length of the fixed geom or 0 for a sphere)
    ("torso", "torso", 0.5 * (P.SHOULDER_HEIGHT_M - 0.05 - P.HIP_HEIGHT_M)),
    ("head", "head", 0.0),
    ("right_upper_arm", "right_upper_arm", 0.5 * P.UPPER_ARM_LENGTH_M),
    ("right_forearm", "right_forearm", 0.5 * P.FOREARM_LENGTH_M),
    ("right_hand", "right_hand", 0.0),
    ("left_upper_arm", "left_upper_arm", 0.5 * P.UPPER_ARM_LENGTH_M),
    ("left_forearm", "left_forearm", 0.5 * P.FOREARM_LENGTH_M),
    ("left_hand", "left_hand", 0.0),
)


def _fmt(v: object) -> str:
    return " ".join(f"{float(x):.6g}" for x in v)  # type: ignore[union-attr]


def _quat_z_to(direction: F64) -> F64:
    """Unit quaternion (w, x, y, z) turning +z onto ``direction``."""
    n = norm(direction)
    if n < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    d = direction / n
    w = 1.0 + d[2]
    if w < 1e-9:  # opposite: half a turn about x
        return np.array([0.0, 1.0, 0.0, 0.0])
    q = np.array([w, -d[1], d[0], 0.0])
    return q / norm(q)


def _quats_z_to(direction: F64) -> F64:
    """:func:`_quat_z_to` for every row of ``direction`` (n, 3) at once: (n, 4)."""
    n = np.sqrt((direction * direction).sum(axis=1))
    d = direction / np.maximum(n, 1e-12)[:, None]
    w = 1.0 + d[:, 2]
    q = np.stack([w, -d[:, 1], d[:, 0], np.zeros(len(d))], axis=1)
    q /= np.maximum(np.sqrt((q * q).sum(axis=1)), 1e-12)[:, None]
    q[w < 1e-9] = (0.0, 1.0, 0.0, 0.0)  # opposite: half a turn about x
    q[n < 1e-12] = (1.0, 0.0, 0.0, 0.0)
    return q


def _arm_xml() -> tuple[ET.Element, ET.Element | None, ET.Element]:
    """The exported LWR-IV: its base body, its contact excludes and its actuators."""
    root = ET.fromstring(robot.lwr4().mjcf())
    worldbody = root.find("worldbody")
    actuator = root.find("actuator")
    if worldbody is None or actuator is None or len(worldbody) == 0:
        raise RuntimeError("lissom.robot.lwr4().mjcf() has no worldbody or actuators")
    base = worldbody[0]
    base.set("pos", f"0 0 {ARM_MOUNT_HEIGHT_M}")
    for geom in base.iter("geom"):
        geom.set("contype", "1")
        geom.set("conaffinity", "1")
        geom.set("material", "robot")
    base.find("geom").set("material", "robot_base")  # type: ignore[union-attr]
    last = None
    for body in base.iter("body"):
        last = body
    if last is None or last.find("site") is None:
        raise RuntimeError("lissom.robot.lwr4().mjcf() has no flange site on the last link")
    flange_z = float(last.find("site").get("pos", "0 0 0").split()[2])  # type: ignore[union-attr]
    # A parallel gripper: palm across the flange, fingers on either side of the tool point along
    # the flange's y axis, so an upright object is taken from the side.
    z = flange_z
    ET.SubElement(
        last,
        "geom",
        name="palm",
        type="box",
        size="0.025 0.05 0.015",
        pos=f"0 0 {z + 0.015}",
        material="gripper",
        contype="1",
        conaffinity="1",
        mass="0",
    )
    for side, y in (("left", 0.041), ("right", -0.041)):
        ET.SubElement(
            last,
            "geom",
            name=f"finger_{side}",
            type="box",
            size="0.012 0.008 0.032",
            pos=f"0 {y} {z + 0.062}",
            material="gripper",
            contype="1",
            conaffinity="1",
            mass="0",
        )
    ET.SubElement(last, "site", name="tcp", pos=f"0 0 {z + TCP_FROM_FLANGE_M}", size="0.006", rgba="1 0 0 1")
    return base, root.find("contact"), actuator


_Z_AXIS = np.array([0.0, 0.0, 1.0])
_Y_AXIS = np.array([0.0, 1.0, 0.0])
_TILT_AXIS_IN_PAN = np.array([0.0, 0.0, TILT_ABOVE_PAN_M])


def _camera_xml(scenario: Scenario) -> str:
    """The fixed stereo camera, or the pan-tilt head carrying it."""
    cam = np.array(scenario.vision.camera_position)
    if not scenario.head.enabled:
        return f"""<body name="stereo_camera" pos="{_fmt(cam)}">
      <geom type="box" size="0.09 0.025 0.025" rgba="0.1 0.1 0.1 1" {_NONE}/>
    </body>"""
    dark = 'rgba="0.15 0.15 0.17 1"'
    # The camera body's axes in the tilt link: x (right) = -y, y (down) = -z, so z (forward) = x.
    return f"""<body name="head_pan" mocap="true" pos="{_fmt(cam)}">
      <geom type="cylinder" size="0.04 {TILT_ABOVE_PAN_M / 4:.6g}" pos="0 0 {TILT_ABOVE_PAN_M / 4:.6g}" {dark} {_NONE}/>
      <geom type="box" size="0.015 0.04 {TILT_ABOVE_PAN_M / 4:.6g}" pos="0 0 {3 * TILT_ABOVE_PAN_M / 4:.6g}" {dark} {_NONE}/>
    </body>
    <body name="head_tilt" mocap="true" pos="{_fmt(cam + np.array([0.0, 0.0, TILT_ABOVE_PAN_M]))}">
      <geom type="capsule" fromto="0 -0.05 0 0 0.05 0" size="0.012" {dark} {_NONE}/>
      <body name="head_camera" pos="{CAMERA_AHEAD_OF_TILT_M:.6g} 0 0" xyaxes="0 -1 0 0 0 -1">
        <geom type="box" size="0.09 0.025 0.025" rgba="0.1 0.1 0.1 1" {_NONE}/>
        <geom type="cylinder" size="0.014 0.008" pos="-0.06 0 0.03" rgba="0.3 0.5 0.9 1" {_NONE}/>
        <geom type="cylinder" size="0.014 0.008" pos="0.06 0 0.03" rgba="0.3 0.5 0.9 1" {_NONE}/>
      </body>
    </body>"""


def _video_camera_position(scenario: Scenario) -> F64:
    # With a head, from further back and to the side, so that the head turning is in the picture.
    return np.array([2.0, -2.4, 1.9]) if scenario.head.enabled else np.array([1.9, -1.7, 1.7])


def build_mjcf(scenario: Scenario, person_state: PersonState) -> str:
    """The whole scene as MJCF text, with the person placed as at ``person_state``."""
    run = scenario.run
    base, contact, actuator = _arm_xml()
    caps = {c.name: c for c in person_state.capsules}
    person_bodies = []
    for body, cap_name, half in _PERSON_SEGMENTS:
        c = caps[cap_name]
        material = "skin" if cap_name in ("head", "right_hand", "left_hand") else "cloth"
        if cap_name == "torso":
            material = "shirt"
        if half == 0.0:
            geom = f'<geom name="{body}" type="sphere" size="{c.radius_m}" material="{material}" {_PERSON}/>'
        else:
            geom = f'<geom name="{body}" type="capsule" size="{c.radius_m} {half}" material="{material}" {_PERSON}/>'
        extra = ""
        if cap_name == "torso":
            # Legs, for the picture only: the torso stays upright, so its frame is the world's.
            right = np.cross(-c.a * np.array([1.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]))
            right = right / max(norm(right), 1e-9)
            for sign in (-1.0, 1.0):
                hip = right * (0.09 * sign) + np.array([0.0, 0.0, -half])
                foot = right * (0.1 * sign) + np.array([0.0, 0.0, -half - c.a[2] + 0.06])
                extra += (
                    f'<geom type="capsule" fromto="{_fmt(hip)} {_fmt(foot)}" size="0.07" '
                    f'material="cloth" {_NONE}/>'
                )
        if cap_name == "head":
            # A nose shows where the person looks (no contact).
            extra = (
                f'<geom name="nose" type="capsule" fromto="0 0 0 0 0 {P.HEAD_RADIUS_M + 0.04}" '
                f'size="0.018" material="skin" {_NONE}/>'
                f'<geom name="eyes" type="box" pos="0 0 {P.HEAD_RADIUS_M * 0.75}" size="0.07 0.015 0.02" '
                f'rgba="0.1 0.1 0.1 1" {_NONE}/>'
            )
        mid = 0.5 * (c.a + c.b)
        person_bodies.append(f'<body name="{body}" mocap="true" pos="{_fmt(mid)}">{geom}{extra}</body>')
    obj_center = person_state.hand + np.array([0.0, 0.0, P.OBJECT_ABOVE_HAND_M])
    arm_xml = ET.tostring(base, encoding="unicode")
    contact_xml = ET.tostring(contact, encoding="unicode") if contact is not None else ""
    actuator_xml = ET.tostring(actuator, encoding="unicode")
    return f"""<mujoco model="lissom_handover">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{run.physics_step_s}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="{VIDEO_WIDTH}" offheight="{VIDEO_HEIGHT}"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <quality shadowsize="2048"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.82 0.8" rgb2="0.7 0.7 0.68" width="256" height="256"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.75 0.82 0.9" rgb2="0.35 0.4 0.5" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <material name="robot" rgba="0.95 0.45 0.1 1"/>
    <material name="robot_base" rgba="0.3 0.3 0.32 1"/>
    <material name="gripper" rgba="0.25 0.25 0.28 1"/>
    <material name="skin" rgba="0.93 0.75 0.62 1"/>
    <material name="cloth" rgba="0.25 0.35 0.6 1"/>
    <material name="shirt" rgba="0.3 0.45 0.75 1"/>
    <material name="wood" rgba="0.6 0.45 0.3 1"/>
    <material name="object" rgba="0.1 0.75 0.25 1"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0.5 -1.5 3.5" dir="-0.1 0.4 -1" diffuse="0.6 0.6 0.6" castshadow="true"/>
    <light name="fill" pos="-1.5 1.5 2.5" dir="0.5 -0.3 -1" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <geom name="floor" type="plane" size="5 5 0.1" material="floor" {_STATIC}/>
    <geom name="pedestal" type="cylinder" size="0.12 {ARM_MOUNT_HEIGHT_M / 2}" pos="0 0 {ARM_MOUNT_HEIGHT_M / 2}" rgba="0.2 0.2 0.22 1" {_STATIC}/>
    <body name="table" pos="{_fmt(TABLE_IN_BASE_M)}">
      {"".join(f'<geom type="box" size="{_fmt(h)}" pos="{_fmt(c)}" material="wood" {_STATIC}/>' for c, h in _TABLE_BOXES)}
    </body>
    {_camera_xml(scenario)}
    <camera name="video" mode="targetbody" target="object" pos="{_fmt(_video_camera_position(scenario))}" fovy="50"/>
    {arm_xml}
    {"".join(person_bodies)}
    <body name="object" mocap="true" pos="{_fmt(obj_center)}">
      <geom name="object" type="cylinder" size="{P.OBJECT_RADIUS_M} {P.OBJECT_HALF_HEIGHT_M}" material="object" {_NONE}/>
    </body>
    <body name="estimate_marker" mocap="true" pos="{_fmt(obj_center)}">
      <geom type="sphere" size="0.012" rgba="0.9 0.1 0.1 0.8" {_NONE}/>
    </body>
    <body name="measurement_marker" mocap="true" pos="{_fmt(obj_center)}">
      <geom type="sphere" size="0.008" rgba="0.1 0.3 0.95 0.8" {_NONE}/>
    </body>
  </worldbody>
  {contact_xml}
  {actuator_xml}
</mujoco>
"""


class Scene:
    """A built scene: the MuJoCo model and data plus the ids the simulation needs."""

    def __init__(self, scenario: Scenario, person_state: PersonState) -> None:
        self.xml = build_mjcf(scenario, person_state)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.dofs = 7
        if m.nu != self.dofs or m.nv != self.dofs:
            raise RuntimeError(f"expected a 7-DoF arm with 7 actuators, got nv={m.nv}, nu={m.nu}")
        self.base_from_arm = np.eye(4)
        self.base_from_arm[2, 3] = ARM_MOUNT_HEIGHT_M
        self.kv = -np.array(m.actuator_biasprm[:, 2])
        self.kp = np.array(m.actuator_gainprm[:, 0])
        self.velocity_lead_s = self.kv / self.kp
        self.tcp_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tcp")
        self.flange_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "flange")

        def mocap(name: str) -> int:
            body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
            return int(m.body_mocapid[body])

        self.person_mocap = [(mocap(body), cap) for body, cap, _ in _PERSON_SEGMENTS]
        self._person_ids = np.array([i for i, _ in self.person_mocap])
        self._head_row = [cap for _, cap in self.person_mocap].index("head")
        # The person's rows of a PersonTrack in mocap order, and the mocap ids as a slice when
        # they are consecutive (one copy per cycle instead of a gather).
        self._track_rows = np.array([P.CAPSULE_NAMES.index(cap) for _, cap in self.person_mocap])
        ids = self._person_ids
        consecutive = bool((np.diff(ids) == 1).all())
        self._person_slice = slice(int(ids[0]), int(ids[-1]) + 1) if consecutive else ids
        # Views into MjData (its arrays never move): no per-access wrapper objects per cycle.
        self._mocap_pos = self.data.mocap_pos
        self._mocap_quat = self.data.mocap_quat
        self.object_mocap = mocap("object")
        self.estimate_mocap = mocap("estimate_marker")
        self.measurement_mocap = mocap("measurement_marker")
        self.has_head = scenario.head.enabled
        if self.has_head:
            self.head_base_m = np.array(scenario.vision.camera_position, dtype=float)
            self.head_pan_mocap = mocap("head_pan")
            self.head_tilt_mocap = mocap("head_tilt")
            self.head_camera_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "head_camera")
            # set_head's buffers (it runs every control cycle).
            self._q_pan, self._q_tilt_in_pan, self._q_tilt = np.zeros(4), np.zeros(4), np.zeros(4)
            self._tilt_axis_offset = np.zeros(3)
        arm_root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "lwr4_base")
        robot_bodies = {b for b in range(m.nbody) if self._descends(b, arm_root)}
        person_bodies = {
            mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body) for body, _, _ in _PERSON_SEGMENTS
        }
        self.robot_geom = np.array([int(m.geom_bodyid[g]) in robot_bodies for g in range(m.ngeom)])
        self.person_geom = np.array([int(m.geom_bodyid[g]) in person_bodies for g in range(m.ngeom)])
        self._scratch = np.zeros(self.dofs)

    def _descends(self, body: int, root: int) -> bool:
        while body > 0:
            if body == root:
                return True
            body = int(self.model.body_parentid[body])
        return False

    # ---- state in and out ----

    def set_robot_state(self, q: F64) -> None:
        self.data.qpos[:] = q
        self.data.qvel[:] = 0.0
        self.data.ctrl[:] = q
        mujoco.mj_forward(self.model, self.data)

    def set_person(self, state: PersonState) -> None:
        """Move the person's mocap bodies to ``state`` (fixed-length geoms centred on segments)."""
        caps = {c.name: c for c in state.capsules}
        a = np.array([caps[name].a for _, name in self.person_mocap])
        b = np.array([caps[name].b for _, name in self.person_mocap])
        pos, quat = self._person_poses(a[None], b[None], state.gaze[None])
        self.set_person_poses(pos[0], quat[0])

    def person_poses(self, track: PersonTrack, start: int = 0, stop: int | None = None) -> tuple[F64, F64]:
        """The person's mocap positions ``(n, 8, 3)`` and orientations ``(n, 8, 4)`` for the rows
        ``start:stop`` of ``track``, in the scene's mocap order (see :meth:`set_person_poses`)."""
        rows = self._track_rows
        return self._person_poses(
            track.a[start:stop, rows], track.b[start:stop, rows], track.gaze[start:stop]
        )

    def _person_poses(self, a: F64, b: F64, gaze: F64) -> tuple[F64, F64]:
        pos = 0.5 * (a + b)
        # The head's +z (the nose) points along the gaze; the limbs' +z along their segment.
        direction = b - a
        direction[:, self._head_row] = gaze
        quat = _quats_z_to(direction.reshape(-1, 3)).reshape(*direction.shape[:2], 4)
        return pos, quat

    def set_person_poses(self, pos: F64, quat: F64) -> None:
        """Move the person's mocap bodies: one row of :meth:`person_poses`."""
        self._mocap_pos[self._person_slice] = pos
        self._mocap_quat[self._person_slice] = quat

    def set_object(self, center: F64, quat: F64 | None = None) -> None:
        self.data.mocap_pos[self.object_mocap] = center
        if quat is not None:
            self.data.mocap_quat[self.object_mocap] = quat

    def set_markers(self, estimate: F64 | None, measurement: F64 | None) -> None:
        far = np.array([0.0, 0.0, -1.0])  # under the floor: hidden
        self.data.mocap_pos[self.estimate_mocap] = far if estimate is None else estimate
        self.data.mocap_pos[self.measurement_mocap] = far if measurement is None else measurement

    def set_head(self, pan_rad: float, tilt_rad: float) -> None:
        """Pose the head's mocap bodies for its angles (MuJoCo's quaternions, not the perception
        module's matrices: the test of the camera chain compares the two)."""
        q_pan, q_tilt_in_pan, q_tilt = self._q_pan, self._q_tilt_in_pan, self._q_tilt
        mujoco.mju_axisAngle2Quat(q_pan, _Z_AXIS, pan_rad)
        mujoco.mju_axisAngle2Quat(q_tilt_in_pan, _Y_AXIS, tilt_rad)
        mujoco.mju_mulQuat(q_tilt, q_pan, q_tilt_in_pan)
        mujoco.mju_rotVecQuat(self._tilt_axis_offset, _TILT_AXIS_IN_PAN, q_pan)
        self._mocap_pos[self.head_pan_mocap] = self.head_base_m
        self._mocap_quat[self.head_pan_mocap] = q_pan
        np.add(self.head_base_m, self._tilt_axis_offset, out=self._mocap_pos[self.head_tilt_mocap])
        self._mocap_quat[self.head_tilt_mocap] = q_tilt

    def head_camera_pose(self) -> F64:
        """``base_from_camera`` (4x4) of the head's camera body, as of MuJoCo's last kinematics."""
        out = np.eye(4)
        out[:3, :3] = np.array(self.data.xmat[self.head_camera_body]).reshape(3, 3)
        out[:3, 3] = self.data.xpos[self.head_camera_body]
        return out

    def tcp_in_base(self) -> F64:
        return np.array(self.data.site_xpos[self.tcp_site])

    def tcp_rotation(self) -> F64:
        return np.array(self.data.site_xmat[self.tcp_site]).reshape(3, 3)

    def servo(self, q_ref: F64, qd_ref: F64, qdd_ref: F64) -> None:
        """Drive the joints toward the reference state.

        The position actuator's force is ``kp (ctrl - q) - kv qd``; with ``ctrl = q_ref +
        (kv / kp) qd_ref`` that is ``kp (q_ref - q) + kv (qd_ref - qd)``, a PD on the tracking
        error that stays inside the actuator's force range. ``qfrc_applied`` adds the model-based
        feed-forward: gravity and Coriolis (``qfrc_bias``) plus ``M qdd_ref``.
        """
        self.data.ctrl[:] = q_ref + self.velocity_lead_s * qd_ref
        mujoco.mj_mulM(self.model, self.data, self._scratch, qdd_ref)
        self.data.qfrc_applied[:] = self.data.qfrc_bias + self._scratch

    def robot_person_contacts(self) -> int:
        """Number of active contacts between a robot geom and a person geom."""
        d = self.data
        n = 0
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = c.geom1, c.geom2
            if (self.robot_geom[g1] and self.person_geom[g2]) or (
                self.robot_geom[g2] and self.person_geom[g1]
            ):
                n += 1
        return n


def yaw_quat(yaw_rad: float) -> F64:
    return np.array([math.cos(yaw_rad / 2.0), 0.0, 0.0, math.sin(yaw_rad / 2.0)])
