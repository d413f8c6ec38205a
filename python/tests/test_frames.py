"""Frames: SO(3)/SE(3) maps, moving-frame composition against finite differences, frame graph."""

from __future__ import annotations

import os

import lissom
import numpy as np
import pytest
from lissom import frames

N_TRIALS = int(os.environ.get("LISSOM_FRAMES_TRIALS", "50"))


def pose(rotation: np.ndarray, translation) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


class MovingFrame:
    """robot_from_object(t) = Rz-like(u, a(t)) Rw(b(t)) with polynomial angles and origin, so its
    angular velocity and acceleration are known in closed form and not parallel."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.u = rng.normal(size=3)
        self.u /= np.linalg.norm(self.u)
        self.w = rng.normal(size=3)
        self.w /= np.linalg.norm(self.w)
        self.a = rng.normal(size=3)
        self.b = rng.normal(size=3)
        self.o = rng.normal(size=(3, 3)) * 0.5

    @staticmethod
    def poly(c, t):
        return c[0] + c[1] * t + c[2] * t * t, c[1] + 2 * c[2] * t, 2 * c[2]

    def motion(self, t: float):
        ta, da, dda = self.poly(self.a, t)
        tb, db, ddb = self.poly(self.b, t)
        ra = frames.so3_exp(self.u * ta)
        rb = frames.so3_exp(self.w * tb)
        rw = ra @ self.w
        omega = self.u * da + rw * db
        alpha = self.u * dda + np.cross(self.u * da, rw * db) + rw * ddb
        origin = self.o[0] + self.o[1] * t + self.o[2] * t * t
        return pose(ra @ rb, origin), self.o[1] + 2 * self.o[2] * t, omega, 2 * self.o[2], alpha


def point_in_object(t: float):
    return (
        np.array([0.1 + 0.2 * t, -0.05 * t * t, 0.3 * np.sin(t)]),
        np.array([0.2, -0.1 * t, 0.3 * np.cos(t)]),
        np.array([0.0, -0.1, -0.3 * np.sin(t)]),
    )


def test_point_in_parent_matches_finite_differences_of_composed_transforms() -> None:
    rng = np.random.default_rng(1)
    h = 1e-4
    worst_v = worst_a = 0.0
    for _ in range(N_TRIALS):
        f = MovingFrame(rng)
        t = rng.uniform(-1, 1)

        def position(t: float, f: MovingFrame = f) -> np.ndarray:
            robot_from_object = f.motion(t)[0]
            return (robot_from_object @ np.append(point_in_object(t)[0], 1.0))[:3]

        p0, p1, p2 = position(t - h), position(t), position(t + h)
        fd_v = (p2 - p0) / (2 * h)
        fd_a = (p2 - 2 * p1 + p0) / (h * h)
        robot_from_object, v, w, a, alpha = f.motion(t)
        pp, pv, pa = point_in_object(t)
        p, v_out, a_out = frames.point_in_parent(
            robot_from_object,
            linear_velocity=v,
            angular_velocity=w,
            linear_acceleration=a,
            angular_acceleration=alpha,
            point_position=pp,
            point_velocity=pv,
            point_acceleration=pa,
        )
        np.testing.assert_allclose(p, p1, atol=1e-13)
        worst_v = max(worst_v, np.abs(v_out - fd_v).max())
        worst_a = max(worst_a, np.abs(a_out - fd_a).max())
        # Dropping the Coriolis term breaks agreement: the test can see it.
        without_coriolis = a_out - 2 * np.cross(w, robot_from_object[:3, :3] @ pv)
        if np.linalg.norm(2 * np.cross(w, robot_from_object[:3, :3] @ pv)) > 1e-2:
            assert np.abs(without_coriolis - fd_a).max() > 1e-3
        # The inverse recovers the point's motion in the object frame.
        back = frames.point_in_frame(
            robot_from_object,
            linear_velocity=v,
            angular_velocity=w,
            linear_acceleration=a,
            angular_acceleration=alpha,
            point_position=p,
            point_velocity=v_out,
            point_acceleration=a_out,
        )
        for got, want in zip(back, (pp, pv, pa), strict=True):
            np.testing.assert_allclose(got, want, atol=1e-11)
    print(f"\nmoving-frame composition vs finite differences: max |dv| {worst_v:.2e}, max |da| {worst_a:.2e}")
    assert worst_v < 1e-6
    assert worst_a < 1e-4


def test_compose_motion_matches_finite_differences() -> None:
    rng = np.random.default_rng(2)
    h = 1e-5
    for _ in range(max(5, N_TRIALS // 5)):
        outer, inner = MovingFrame(rng), MovingFrame(rng)
        t = rng.uniform(-1, 1)

        def composed(t: float, outer: MovingFrame = outer, inner: MovingFrame = inner):
            o, i = outer.motion(t), inner.motion(t)
            return frames.compose_motion(
                o[0],
                i[0],
                linear_velocity=o[1],
                angular_velocity=o[2],
                linear_acceleration=o[3],
                angular_acceleration=o[4],
                child_linear_velocity=i[1],
                child_angular_velocity=i[2],
                child_linear_acceleration=i[3],
                child_angular_acceleration=i[4],
            )

        c = composed(t)
        np.testing.assert_allclose(c[0], outer.motion(t)[0] @ inner.motion(t)[0], atol=1e-13)
        r0, r2 = composed(t - h)[0][:3, :3], composed(t + h)[0][:3, :3]
        np.testing.assert_allclose(frames.so3_log(r2 @ r0.T) / (2 * h), c[2], atol=1e-7)
        np.testing.assert_allclose((composed(t + h)[2] - composed(t - h)[2]) / (2 * h), c[4], atol=1e-6)
        np.testing.assert_allclose(
            (composed(t + h)[0][:3, 3] - composed(t - h)[0][:3, 3]) / (2 * h), c[1], atol=1e-7
        )


def test_so3_se3_round_trips() -> None:
    rng = np.random.default_rng(3)
    for _ in range(N_TRIALS):
        phi = rng.normal(size=3)
        phi *= rng.uniform(0, np.pi * 0.999) / np.linalg.norm(phi)
        r = frames.so3_exp(phi)
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(frames.so3_log(r), phi, atol=1e-11)
        twist = np.concatenate([rng.normal(size=3), phi])
        np.testing.assert_allclose(frames.se3_log(frames.se3_exp(twist)), twist, atol=1e-10)
    np.testing.assert_allclose(frames.so3_log(np.eye(3)), 0.0)


def test_frame_graph_composes_the_paper_chain_and_interpolates() -> None:
    rng = np.random.default_rng(4)
    world_from_robot = pose(frames.so3_exp([0, 0, 0.3]), [1.0, 2.0, 0.0])
    robot_from_camera = pose(frames.so3_exp([0.2, -0.1, 0.0]), [0.1, 0.0, 1.2])
    object_from_grasp = pose(frames.so3_exp([3.0, 0, 0]), [0, 0, 0.05])
    g = frames.FrameGraph(max_extrapolation_s=0.02)
    g.add_root("world")
    g.add_static("robot", "world", world_from_robot)
    g.add_stamped("camera", "robot")
    g.add_stamped("object", "camera")
    g.add_static("grasp", "object", object_from_grasp)
    stamps = [pose(frames.so3_exp(rng.normal(size=3)), rng.normal(size=3)) for _ in range(3)]
    for k, camera_from_object in enumerate(stamps):
        g.set_transform("camera", 0.1 * k, robot_from_camera)
        g.set_transform("object", 0.1 * k, camera_from_object)
    expected = world_from_robot @ robot_from_camera @ stamps[1] @ object_from_grasp
    np.testing.assert_allclose(g.lookup("world", "grasp", 0.1), expected, atol=1e-12)
    np.testing.assert_allclose(g.lookup("grasp", "world", 0.1), np.linalg.inv(expected), atol=1e-12)
    mid = g.lookup("camera", "object", 0.05)
    np.testing.assert_allclose(mid[:3, 3], (stamps[0][:3, 3] + stamps[1][:3, 3]) / 2, atol=1e-12)
    np.testing.assert_allclose(g.lookup("camera", "object", 0.21), stamps[2], atol=1e-12)
    assert len(g) == 5 and "grasp" in g and g.parent("grasp") == "object" and g.parent("world") is None


def test_frame_graph_errors() -> None:
    g = frames.FrameGraph()
    g.add_root("world")
    g.add_root("elsewhere")
    g.add_stamped("object", "world")
    with pytest.raises(frames.FrameLookupError) as info:
        g.lookup("world", "object", 0.0)
    assert info.value.kind == "no_data"
    g.set_transform("object", 1.0, np.eye(4))
    with pytest.raises(frames.FrameLookupError) as info:
        g.lookup("world", "object", 1.5)
    assert info.value.kind == "time_out_of_range"
    with pytest.raises(frames.FrameLookupError) as info:
        g.lookup("world", "elsewhere", 1.0)
    assert info.value.kind == "disconnected"
    assert isinstance(info.value, lissom.LissomError)
    with pytest.raises(lissom.InvalidInputError, match="not newer"):
        g.set_transform("object", 1.0, np.eye(4))
    with pytest.raises(lissom.InvalidInputError, match="unknown frame `nope`"):
        g.lookup("world", "nope", 1.0)
    with pytest.raises(lissom.InvalidInputError, match="already exists"):
        g.add_root("world")
    with pytest.raises(lissom.InvalidInputError, match="not a rotation"):
        g.add_static("bad", "world", np.diag([1.0, 1.0, 2.0, 1.0]))
    with pytest.raises(lissom.InvalidInputError, match="last row"):
        g.add_static("bad", "world", np.ones((4, 4)))
    with pytest.raises(lissom.InvalidInputError, match=r"parent_from_frame\[3\] = NaN"):
        g.add_static("bad", "world", np.array([[1, 0, 0, np.nan], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]))
    with pytest.raises(lissom.InvalidInputError, match="max_extrapolation_s"):
        frames.FrameGraph(max_extrapolation_s=-1.0)
    for i in range(len(g), frames.MAX_FRAMES):
        g.add_root(f"f{i}")
    with pytest.raises(lissom.InvalidInputError, match="full"):
        g.add_root("one_more")
