"""lissom.robot against Pinocchio (an independent implementation) loading our exported URDF.

* FK of the flange within 1e-12 and the Jacobian within 1e-10 at LISSOM_KIN_TRIALS seeded
  random configurations inside the limits, for the LWR-IV and the iiwa 7.
* Jdot*qdot against Pinocchio's classical frame acceleration.
* IK on LISSOM_KIN_TRIALS random reachable poses (from random q inside the limits) with seeds
  perturbed by up to 0.3 rad: success rate >= 99.9%, every success checked with Pinocchio's
  FK; unreachable targets must raise IkError.
"""

from __future__ import annotations

import os

import lissom
import numpy as np
import pinocchio as pin  # noqa: E402
import pytest
from lissom import robot

TRIALS = int(os.environ.get("LISSOM_KIN_TRIALS", "2000"))
ARMS = {"lwr4": robot.lwr4, "iiwa7": robot.iiwa7}


def pinocchio_model(arm: robot.Arm):
    model = pin.buildModelFromXML(arm.urdf())
    data = model.createData()
    frame = model.getFrameId(f"{arm.name}_flange")
    assert model.nq == arm.dofs and frame < len(model.frames)
    return model, data, frame


def random_q(arm: robot.Arm, rng: np.random.Generator, n: int) -> np.ndarray:
    limits = arm.joint_limits
    return rng.uniform(limits["position_min"], limits["position_max"], size=(n, arm.dofs))


@pytest.mark.parametrize("name", sorted(ARMS))
def test_fk_and_jacobian_match_pinocchio(name: str, report) -> None:
    arm = ARMS[name]()
    model, data, frame = pinocchio_model(arm)
    rng = np.random.default_rng(1)
    worst_fk = worst_jac = 0.0
    for q in random_q(arm, rng, TRIALS):
        pin.framesForwardKinematics(model, data, q)
        expected = data.oMf[frame].homogeneous
        jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        worst_fk = max(worst_fk, float(np.abs(arm.fk(q) - expected).max()))
        worst_jac = max(worst_jac, float(np.abs(arm.jacobian(q) - jac).max()))
    report(
        "kinematics vs pinocchio",
        f"{name}: {TRIALS} configs, max |FK diff| {worst_fk:.2e}, max |J diff| {worst_jac:.2e}",
    )
    assert worst_fk <= 1e-12
    assert worst_jac <= 1e-10


@pytest.mark.parametrize("name", sorted(ARMS))
def test_link_frames_and_jdot_qdot_match_pinocchio(name: str, report) -> None:
    arm = ARMS[name]()
    model, data, frame = pinocchio_model(arm)
    link_frames = [model.getFrameId(link) for link in arm.link_names]
    rng = np.random.default_rng(2)
    worst_links = worst_acc = 0.0
    for q in random_q(arm, rng, max(TRIALS // 10, 100)):
        qdot = rng.uniform(-2.0, 2.0, arm.dofs)
        pin.forwardKinematics(model, data, q, qdot, np.zeros(arm.dofs))
        pin.updateFramePlacements(model, data)
        acc = pin.getFrameClassicalAcceleration(model, data, frame, pin.LOCAL_WORLD_ALIGNED).vector
        worst_acc = max(worst_acc, float(np.abs(arm.jdot_qdot(q, qdot) - acc).max()))
        poses = arm.link_poses(q)
        for k, fid in enumerate(link_frames):
            worst_links = max(worst_links, float(np.abs(poses[k] - data.oMf[fid].homogeneous).max()))
    report(
        "kinematics vs pinocchio",
        f"{name}: link frames max diff {worst_links:.2e}, Jdot*qdot max diff {worst_acc:.2e}",
    )
    assert worst_links <= 1e-12
    assert worst_acc <= 1e-10


@pytest.mark.parametrize("name", sorted(ARMS))
def test_ik_on_reachable_poses(name: str, report) -> None:
    arm = ARMS[name]()
    model, data, frame = pinocchio_model(arm)
    limits = arm.joint_limits
    rng = np.random.default_rng(3)
    iterations, position_errors, rotation_errors, failures = [], [], [], []
    for q_true in random_q(arm, rng, TRIALS):
        target = arm.fk(q_true)
        seed = q_true + rng.uniform(-0.3, 0.3, arm.dofs)
        try:
            q, info = arm.ik(target, seed, return_info=True)
        except lissom.IkError as e:
            failures.append(f"{e.kind}: {e}")
            continue
        # Independent check of the answer with Pinocchio.
        pin.framesForwardKinematics(model, data, q)
        reached = data.oMf[frame]
        goal = pin.SE3(target[:3, :3], target[:3, 3])
        position_errors.append(float(np.linalg.norm(reached.translation - goal.translation)))
        rotation_errors.append(float(np.linalg.norm(pin.log3(goal.rotation @ reached.rotation.T))))
        iterations.append(info.iterations)
        assert np.all(q >= limits["position_min"]) and np.all(q <= limits["position_max"])
    rate = 1.0 - len(failures) / TRIALS
    report(
        "kinematics vs pinocchio",
        f"{name}: IK {TRIALS} poses, success {100 * rate:.3f}%, iterations mean {np.mean(iterations):.2f} "
        f"p99 {np.percentile(iterations, 99):.0f} max {max(iterations)}, "
        f"max position error {max(position_errors):.2e} m, max rotation error {max(rotation_errors):.2e} rad",
    )
    for line in failures[:5]:
        report("kinematics vs pinocchio", f"  {name} failure: {line}")
    assert max(position_errors) <= 1e-6
    assert max(rotation_errors) <= 1e-5
    assert rate >= 0.999


def test_unreachable_poses_fail(report) -> None:
    arm = robot.lwr4()
    rng = np.random.default_rng(4)
    n = max(TRIALS // 10, 100)
    kinds: dict[str, int] = {}
    for k in range(n):
        target = np.eye(4)
        if k % 2 == 0:
            # Beyond the reach sphere (1.1785 m from the first joint).
            direction = rng.normal(size=3)
            target[:3, 3] = direction / np.linalg.norm(direction) * rng.uniform(1.2, 3.0)
        else:
            # Inside the sphere but inside the base column, any orientation.
            target[:3, :3] = pin.exp3(rng.uniform(-np.pi, np.pi, 3) * 0.5)
            target[:3, 3] = [rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), rng.uniform(0.0, 0.05)]
        seed = random_q(arm, rng, 1)[0]
        with pytest.raises(lissom.IkError) as caught:
            arm.ik(target, seed)
        kinds[caught.value.kind] = kinds.get(caught.value.kind, 0) + 1
        assert isinstance(caught.value, lissom.LissomError)
    report("kinematics vs pinocchio", f"unreachable: {n} targets, all raised IkError {kinds}")


def test_bad_inputs_raise_invalid_input_naming_the_argument() -> None:
    arm = robot.lwr4()
    cases = [
        (lambda: arm.fk(np.zeros(6)), "q"),
        (lambda: arm.fk([0, 0, np.nan, 0, 0, 0, 0]), "q"),
        (lambda: arm.jacobian(np.zeros((7, 1))), "q"),
        (lambda: arm.ik(np.eye(3), np.zeros(7)), "base_from_target"),
        (lambda: arm.ik(np.full((4, 4), np.inf), np.zeros(7)), "base_from_target"),
        (lambda: arm.ik(np.diag([2.0, 1.0, 1.0, 1.0]), np.zeros(7)), "base_from_target"),
        (lambda: arm.ik(np.eye(4), np.zeros(8)), "q_seed"),
        (lambda: arm.velocity_ik(np.zeros(7), np.zeros(5)), "twist"),
        (lambda: arm.acceleration_ik(np.zeros(7), [np.nan] * 7, np.zeros(6)), "qdot"),
    ]
    for call, field in cases:
        with pytest.raises(lissom.InvalidInputError) as caught:
            call()
        assert caught.value.field == field, (field, str(caught.value))
        assert isinstance(caught.value, ValueError)
        assert field in str(caught.value)


def test_api_surface_and_urdf_round_trip(tmp_path) -> None:
    arm = robot.lwr4()
    assert arm.dofs == 7
    limits = arm.joint_limits
    for key in ["position_min", "position_max", "velocity_max", "acceleration_max", "jerk_max"]:
        assert limits[key].shape == (7,) and limits[key].dtype == np.float64
    np.testing.assert_allclose(np.degrees(limits["position_max"]), [170, 120, 170, 120, 170, 120, 170])
    np.testing.assert_allclose(np.degrees(limits["velocity_max"]), [110, 110, 128, 128, 204, 184, 184])
    assert arm.fk(np.zeros(7))[2, 3] == pytest.approx(0.3105 + 0.4 + 0.39 + 0.078, abs=1e-15)
    assert arm.jacobian(np.zeros(7)).shape == (6, 7)
    path = tmp_path / "lwr4.urdf"
    path.write_text(arm.urdf())
    rng = np.random.default_rng(5)
    for loaded in [robot.from_urdf(str(path)), robot.from_urdf(path), robot.from_urdf(arm.urdf())]:
        for q in random_q(arm, rng, 20):
            np.testing.assert_allclose(loaded.fk(q), arm.fk(q), atol=1e-14, rtol=0)
    mjcf = arm.mjcf()
    assert '<compiler angle="radian"' in mjcf and mjcf.count("<position ") == 7
    with pytest.raises(lissom.InvalidInputError):
        robot.from_urdf("<robot")


def test_velocity_ik_tracks_the_twist() -> None:
    arm = robot.lwr4()
    rng = np.random.default_rng(6)
    for q in random_q(arm, rng, 200) * 0.8:
        twist = rng.uniform(-0.3, 0.3, 6)
        qdot, info = arm.velocity_ik(q, twist)
        if info["damping"] == 0.0:
            np.testing.assert_allclose(arm.jacobian(q) @ qdot, twist, atol=1e-9)
        assert info["manipulability"] == pytest.approx(
            np.sqrt(max(np.linalg.det(arm.jacobian(q) @ arm.jacobian(q).T), 0.0)), rel=1e-6, abs=1e-12
        )
        acc = rng.uniform(-1.0, 1.0, 6)
        qddot, info = arm.acceleration_ik(q, qdot, acc)
        if info["damping"] == 0.0:
            np.testing.assert_allclose(arm.jacobian(q) @ qddot + arm.jdot_qdot(q, qdot), acc, atol=1e-9)
