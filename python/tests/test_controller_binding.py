"""The binding reads numpy arrays and the person in place: the same commands as the old path
(every vector through ``.tolist()``, the person through ``Human.as_dict()``), and typed errors
naming the field for wrong shapes and non-finite points."""

from __future__ import annotations

import math

import numpy as np
import pytest
from lissom import InvalidInputError, robot
from lissom.controller import Controller, ControllerConfig, Human, NativeHuman, Observation

Q0 = np.array([0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0])
KINDS = ("body", "body", "limb", "limb", "offering", "offering", "limb")


def make() -> Controller:
    ctl = Controller(ControllerConfig(robot=robot.lwr4(), q0=Q0, cycle_s=0.01, measurement_noise_m=0.004))
    ctl.track()
    return ctl


def person(t: float, rng: np.random.Generator) -> Human:
    """A person close enough to the arm that the separation monitor and the hand-over rule
    act, with every capsule kind; the capsule ends are numpy rows, as the simulator sends."""
    x = -1.0 + 0.15 * t  # closing in: the slow-down and the stop act
    head, shoulder = np.array([x, 0.0, 1.6]), np.array([x, -0.2, 1.4])
    elbow = np.array([x + 0.2, -0.25, 1.15])
    hand = np.array([x + 0.45, -0.25, 1.0]) + rng.normal(0.0, 0.01, 3)
    ends = np.array(
        [
            [head, head],
            [[x, 0.0, 0.9], [x, 0.0, 1.4]],
            [shoulder, elbow],
            [elbow, hand],
            [hand, hand],
            [elbow, hand],
            [[x, 0.2, 1.4], [x + 0.1, 0.3, 1.0]],
        ]
    )
    radius = [0.11, 0.17, 0.05, 0.04, 0.045, 0.04, 0.05]
    capsules = [(ends[i, 0], ends[i, 1], radius[i], KINDS[i]) for i in range(len(KINDS))]
    return Human(
        t_s=t - 0.03, head=head, gaze=[1.0, 0.0, -0.5], shoulder=shoulder, capsules=capsules, looking=True
    )


def old_step(ctl: Controller, o: Observation):
    """What ``Controller.step`` did before the binding read arrays in place."""
    human = o.human.as_dict() if isinstance(o.human, Human) else None
    return ctl._native.step(
        o.t_s,
        np.asarray(o.q, float).tolist(),
        np.asarray(o.qd, float).tolist(),
        tau_ext=None if o.tau_ext is None else np.asarray(o.tau_ext, float).tolist(),
        vision=[(float(t), np.asarray(p, float).tolist()) for t, p in o.vision],
        human=human,
    )


def command_fields(cmd) -> tuple:
    target = None if cmd.target is None else cmd.target.tolist()
    return (
        cmd.q.tolist(),
        cmd.qd.tolist(),
        cmd.qdd.tolist(),
        cmd.status,
        cmd.state,
        cmd.mode,
        cmd.primitive,
        cmd.last_event,
        cmd.speed_factor,
        cmd.clearance_m,
        cmd.separation_slack_m,
        cmd.handover_slack_m,
        cmd.replan_requested,
        target,
    )


def test_array_binding_gives_the_old_paths_commands_on_a_seeded_sequence() -> None:
    rng = np.random.default_rng(14)
    old, new, prebuilt = make(), make(), make()
    q, qd = Q0.copy(), np.zeros(7)
    slacks = []
    statuses: set[str] = set()
    for k in range(400):
        t = k * 0.01
        vision = []
        if k % 5 == 0:
            p = np.array([-0.55 + 0.1 * np.cos(0.8 * t), -0.1, 0.5]) + rng.normal(0.0, 0.004, 3)
            # Positions as float64 arrays, lists and float32 arrays: all forms are read.
            vision = [(t - 0.04, [p, p.tolist(), p.astype(np.float32)][k % 3])]
        h = person(t, rng)
        if k % 4 == 1:
            # Capsules as lists, not tuples (read through the generic sequence path).
            h.capsules = [list(c) for c in h.capsules]
        tau = rng.normal(0.0, 1.0, 7)
        # q as a non-contiguous view every third cycle (read through the strided path).
        q_in = np.repeat(q, 2)[::2] if k % 3 == 0 else q
        obs = Observation(t_s=t, q=q_in, qd=qd, tau_ext=tau, vision=vision, human=h)
        a = old_step(old, obs)
        b = new.step(obs)
        c = prebuilt.step(
            Observation(t_s=t, q=q.tolist(), qd=qd, tau_ext=tau, vision=vision, human=h.native())
        )
        assert command_fields(a) == command_fields(b) == command_fields(c), k
        slacks.append(b.separation_slack_m)
        statuses.add(b.status)
        q, qd = b.q, b.qd
    assert old.events() == new.events() == prebuilt.events()
    # The sequence exercised the separation monitor (its slack and its stop), not only
    # free tracking.
    assert min(slacks) < 0.0 and "stop_collision_predicted" in statuses


def test_native_human_keeps_the_capsules_and_their_kinds() -> None:
    h = person(0.5, np.random.default_rng(0))
    n = h.native()
    a, b, r = n.arrays()
    assert n.t_s == h.t_s and n.n_capsules == len(h.capsules)
    assert n.kinds == list(KINDS)
    np.testing.assert_array_equal(a, np.array([c[0] for c in h.capsules]))
    np.testing.assert_array_equal(b, np.array([c[1] for c in h.capsules]))
    np.testing.assert_array_equal(r, [c[2] for c in h.capsules])


def native(**kw) -> NativeHuman:
    args = dict(
        t_s=0.0,
        head=[1.0, 0.0, 1.6],
        gaze=[-1.0, 0.0, 0.0],
        shoulder=[1.0, -0.2, 1.4],
        a=np.zeros((2, 3)),
        b=np.ones((2, 3)),
        radius_m=[0.05, 0.04],
        kinds=["limb", "body"],
    )
    args.update(kw)
    return NativeHuman(**args)


@pytest.mark.parametrize(
    ("field", "kw", "value"),
    [
        ("human.a", {"a": np.zeros((2, 2))}, 2.0),
        ("human.b", {"b": np.zeros((3, 3))}, 3.0),
        ("human.radius_m", {"radius_m": [0.05]}, 1.0),
        ("human.kinds", {"kinds": ["limb"]}, 1.0),
        ("human.a", {"a": np.zeros((13, 3)), "b": np.zeros((13, 3))}, 13.0),
        ("human.head", {"head": [1.0, 0.0]}, None),
    ],
)
def test_wrong_shapes_raise_invalid_input_naming_the_field(field: str, kw: dict, value) -> None:
    with pytest.raises(InvalidInputError) as e:
        native(**kw)
    assert isinstance(e.value, ValueError)
    assert e.value.field == field and field in str(e.value)
    if value is not None:
        assert e.value.value == value


def test_unknown_kind_and_non_finite_points_raise_invalid_input() -> None:
    with pytest.raises(InvalidInputError) as e:
        native(kinds=["limb", "elbow"])
    assert e.value.field == "human.kinds" and "elbow" in str(e.value)
    a = np.zeros((2, 3))
    a[1, 2] = math.nan
    with pytest.raises(InvalidInputError) as e:
        native(a=a)
    assert e.value.field == "human.a" and e.value.dof == 1 and math.isnan(e.value.value)
    # The dataclass path validates the same points, as Human.as_dict() did.
    ctl = make()
    h = Human(
        t_s=0.0,
        head=[1.0, 0.0, 1.6],
        gaze=[-1.0, 0.0, 0.0],
        shoulder=np.array([1.0, math.inf, 1.4]),
    )
    with pytest.raises(InvalidInputError) as e:
        ctl.step(Observation(t_s=0.0, q=Q0, qd=np.zeros(7), human=h))
    assert e.value.field == "human.shoulder" and e.value.dof == 1
    with pytest.raises(InvalidInputError) as e:
        ctl.step(Observation(t_s=0.0, q=Q0, qd=np.zeros(7), vision=[(0.0, np.zeros(2))]))
    assert e.value.field == "vision"


def test_wrong_joint_count_is_still_a_fault_not_an_exception() -> None:
    ctl = make()
    cmd = ctl.step(Observation(t_s=0.0, q=np.zeros(6), qd=np.zeros(7)))
    assert cmd.status == "fault_observation_shape"
