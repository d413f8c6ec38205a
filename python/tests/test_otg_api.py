"""The Python surface of lissom.otg: construction, validation errors, shapes, batch planning,
sampling and the online generator."""

from __future__ import annotations

import lissom
import numpy as np
import pytest
from lissom import otg
from lissom._native import RESULT_CODES


def problem(**overrides: object) -> otg.Problem:
    kw: dict[str, object] = {
        "current_position": [0.0, 0.5, -1.0],
        "target_position": [1.0, -0.5, 2.0],
        "max_velocity": [1.0, 2.0, 1.5],
        "max_acceleration": [2.0, 2.0, 3.0],
        "max_jerk": [10.0, 8.0, 12.0],
    }
    kw.update(overrides)
    return otg.Problem(**kw)  # type: ignore[arg-type]


def test_errors_form_a_hierarchy() -> None:
    assert issubclass(lissom.InvalidInputError, ValueError)
    assert issubclass(lissom.InvalidInputError, lissom.LissomError)
    assert issubclass(lissom.PlanningError, lissom.LissomError)
    assert not issubclass(lissom.PlanningError, ValueError)
    assert lissom.InvalidInputError.__module__ == "lissom._native"


def test_result_codes_match_the_native_module() -> None:
    assert {c.name: int(c) for c in otg.ResultCode} == RESULT_CODES


def test_problem_defaults_and_round_trip() -> None:
    p = problem()
    assert p.dofs == 3
    np.testing.assert_array_equal(p.current_velocity, np.zeros(3))
    np.testing.assert_array_equal(p.target_acceleration, np.zeros(3))
    assert p.min_velocity is None and p.min_acceleration is None
    assert p.enabled.tolist() == [True, True, True]
    assert (p.control_interface, p.synchronization, p.duration_discretization) == (
        "position",
        "time",
        "continuous",
    )
    assert p.cycle_s is None and p.minimum_duration_s is None
    assert p.current_position.dtype == np.float64 and p.current_position.shape == (3,)
    q = p.copy()
    assert q == p
    q.target_position = [0.0, 0.0, 0.0]
    assert q != p
    assert repr(p).startswith("Problem(current_position=[0.0, 0.5, -1.0], current_velocity=[0.0, 0.0, 0.0]")
    assert eval(repr(p), {"Problem": otg.Problem}) == p


@pytest.mark.parametrize(
    "value",
    [
        np.array([1.0, 2.0, 3.0]),
        [1, 2, 3],
        (1.0, 2.0, 3.0),
        np.array([1, 2, 3], dtype=np.int32),
        np.float32([1, 2, 3]),
    ],
)
def test_fields_accept_sequences_and_numpy(value: object) -> None:
    p = problem(max_velocity=value)
    np.testing.assert_array_equal(p.max_velocity, [1.0, 2.0, 3.0])


def test_a_number_is_used_for_every_dof() -> None:
    p = problem(max_jerk=5.0, max_acceleration=2)
    np.testing.assert_array_equal(p.max_jerk, [5.0, 5.0, 5.0])
    np.testing.assert_array_equal(p.max_acceleration, [2.0, 2.0, 2.0])


def test_numpy_row_views_are_read_correctly() -> None:
    grid = np.arange(12.0).reshape(3, 4)
    p = problem(current_position=grid[:, 1], target_position=grid[:, 2], max_velocity=[5.0] * 3)
    np.testing.assert_array_equal(p.current_position, [1.0, 5.0, 9.0])
    np.testing.assert_array_equal(p.target_position, [2.0, 6.0, 10.0])


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"target_position": [1.0, 2.0]}, "target_position"),
        ({"max_jerk": np.ones((3, 1))}, "max_jerk"),
        ({"current_velocity": "fast"}, "current_velocity"),
        ({"current_velocity": [0.0, "x", 0.0]}, "current_velocity"),
        ({"current_position": []}, "current_position"),
        ({"current_position": np.zeros(17)}, "current_position"),
        ({"enabled": [True, False]}, "enabled"),
        ({"synchronization": "sometimes"}, "synchronization"),
        ({"control_interface": "torque"}, "control_interface"),
        ({"duration_discretization": "discrete"}, "cycle_s"),
        ({"max_velocity": None}, "max_velocity"),
        ({"target_position": None}, "target_position"),
    ],
)
def test_bad_shapes_and_options_name_the_field(overrides: dict[str, object], field: str) -> None:
    with pytest.raises(lissom.InvalidInputError) as err:
        problem(**overrides)
    assert err.value.field == field
    assert field in str(err.value)


@pytest.mark.parametrize(
    ("overrides", "field", "dof"),
    [
        ({"current_position": [0.0, np.nan, 0.0]}, "current_position", 1),
        ({"target_velocity": [0.0, 0.0, np.inf]}, "target_velocity", 2),
        ({"max_jerk": [10.0, -1.0, 1.0]}, "max_jerk", 1),
        ({"max_acceleration": [0.0, 1.0, 1.0]}, "max_acceleration", 0),
        ({"target_velocity": [0.0, 3.0, 0.0]}, "target_velocity", 1),
        ({"min_velocity": [0.5, -1.0, -1.0]}, "min_velocity", 0),
        ({"target_acceleration": [0.0, 0.0, 5.0]}, "target_acceleration", 2),
    ],
)
def test_invalid_values_name_field_dof_and_value(overrides: dict[str, object], field: str, dof: int) -> None:
    with pytest.raises(lissom.InvalidInputError) as err:
        problem(**overrides)
    assert (err.value.field, err.value.dof) == (field, dof)
    assert f"{field}[{dof}]" in str(err.value)
    assert isinstance(err.value.value, float)


def test_setters_check_shape_and_plan_validates() -> None:
    p = problem()
    with pytest.raises(lissom.InvalidInputError, match="target_velocity"):
        p.target_velocity = [1.0, 2.0]
    p.target_velocity = [0.0, 5.0, 0.0]  # outside the limit: caught by validate/plan
    with pytest.raises(lissom.InvalidInputError, match=r"target_velocity\[1\]"):
        p.validate()
    with pytest.raises(lissom.InvalidInputError, match=r"target_velocity\[1\]"):
        otg.plan(p)
    with pytest.raises(lissom.InvalidInputError):
        otg.validate(p)


def test_plan_and_sample() -> None:
    p = problem(current_velocity=[0.2, 0.0, -0.3], target_velocity=[0.0, 0.1, 0.0])
    traj = otg.plan(p)
    assert traj.dofs == 3 and traj.duration_s > 0
    assert traj.independent_min_durations_s.shape == (3,)
    assert traj.duration_s == pytest.approx(traj.independent_min_durations_s.max())
    pos, vel, acc = traj.at(0.0)
    np.testing.assert_allclose(pos, p.current_position)
    np.testing.assert_allclose(vel, p.current_velocity)
    pos, vel, acc = traj.at(traj.duration_s)
    np.testing.assert_allclose(pos, p.target_position, atol=1e-9)
    np.testing.assert_allclose(vel, p.target_velocity, atol=1e-9)
    times = np.linspace(0, traj.duration_s, 11)
    P, V, A = traj.sample(times)
    assert P.shape == V.shape == A.shape == (11, 3)
    for k, t in enumerate(times):
        np.testing.assert_array_equal(traj.at(float(t))[0], P[k])
    P4, V4, A4, J4 = traj.sample_with_jerk(times.tolist())
    np.testing.assert_array_equal(P4, P)
    assert np.all(np.abs(J4) <= p.max_jerk * (1 + 1e-12))
    assert traj.at_with_jerk(0.1)[3].shape == (3,)
    ext = traj.position_extrema()
    assert set(ext) == {"min", "t_min_s", "max", "t_max_s"}
    assert all(v.shape == (3,) for v in ext.values())
    assert traj.segments(0)[0].ndim == 1
    assert len(traj.knots(0)[0]) == len(traj.segments(0)[0]) + 1
    assert "Trajectory(dofs=3" in repr(traj)


def test_sampling_rejects_bad_times() -> None:
    traj = otg.plan(problem())
    with pytest.raises(lissom.InvalidInputError, match="t_s"):
        traj.at(float("nan"))
    with pytest.raises(lissom.InvalidInputError, match=r"times_s\[1\]"):
        traj.sample([0.0, float("inf")])
    with pytest.raises(lissom.InvalidInputError, match="times_s"):
        traj.sample(np.zeros((2, 2)))
    with pytest.raises(lissom.InvalidInputError, match="dof"):
        traj.segments(3)


def test_large_sample_releases_the_gil_and_matches() -> None:
    traj = otg.plan(problem())
    times = np.linspace(-1.0, traj.duration_s + 1.0, 20_000)
    P, _, _ = traj.sample(times)
    np.testing.assert_array_equal(P[::997], traj.sample(times[::997])[0])


def test_plan_batch_matches_plan() -> None:
    rng = np.random.default_rng(3)
    n, dofs = 64, 3
    arrays = {
        "current_position": rng.uniform(-1, 1, (n, dofs)),
        "target_position": rng.uniform(-1, 1, (n, dofs)),
        "current_velocity": rng.uniform(-0.5, 0.5, (n, dofs)),
        "max_velocity": np.array([1.0, 2.0, 1.5]),
        "max_acceleration": rng.uniform(1, 3, (n, dofs)),
        "max_jerk": 10.0 * np.ones(dofs),
    }
    durations, codes = otg.plan_batch(**arrays)
    assert durations.shape == (n,) and durations.dtype == np.float64
    assert codes.shape == (n,) and codes.dtype == np.int32
    assert np.all(codes == 0)
    for i in range(0, n, 7):
        one = {k: (v[i] if v.ndim == 2 else v) for k, v in arrays.items()}
        assert otg.plan(otg.Problem(**one)).duration_s == durations[i]
    d2, c2 = otg.plan_batch(**arrays, threads=2)
    np.testing.assert_array_equal(d2, durations)
    d3, c3, trajs = otg.plan_batch(**arrays, trajectories=True)
    np.testing.assert_array_equal(d3, durations)
    assert [t.duration_s for t in trajs] == durations.tolist()


def test_plan_batch_reports_invalid_rows_and_shapes() -> None:
    cp = np.zeros((3, 2))
    tp = np.array([[1.0, 1.0], [np.nan, 0.0], [1.0, 9.0]])
    durations, codes = otg.plan_batch(
        current_position=cp, target_position=tp, max_velocity=[1, 1], max_acceleration=[1, 1], max_jerk=[1, 1]
    )
    assert codes.tolist() == [0, otg.ResultCode.INVALID_INPUT, 0]
    assert np.isnan(durations[1]) and durations[0] > 0
    with pytest.raises(lissom.InvalidInputError, match="target_position"):
        otg.plan_batch(
            current_position=cp,
            target_position=np.zeros((2, 2)),
            max_velocity=1.0 * np.ones(2),
            max_acceleration=np.ones(2),
            max_jerk=np.ones(2),
        )
    with pytest.raises(lissom.InvalidInputError, match="current_position"):
        otg.plan_batch(
            current_position=np.zeros(2),
            target_position=np.zeros(2),
            max_velocity=np.ones(2),
            max_acceleration=np.ones(2),
            max_jerk=np.ones(2),
        )
    md_d, md_c = otg.plan_batch(
        current_position=cp,
        target_position=np.ones((3, 2)),
        max_velocity=np.ones(2),
        max_acceleration=np.ones(2),
        max_jerk=np.ones(2),
        minimum_duration_s=[0, 10, 20],
    )
    assert md_c.tolist() == [0, 0, 0]
    assert md_d[1] >= 10 and md_d[2] >= 20


def test_generator_basics() -> None:
    g = otg.Generator()
    assert (g.dofs, g.cycle_s) == (7, 0.01)
    p = problem()
    g = otg.Generator(dofs=3, cycle_s=0.01)
    with pytest.raises(lissom.PlanningError):
        g.pass_to_input(p)
    r = g.update(p)
    assert r.code == otg.ResultCode.WORKING and r.ok and not r.finished
    assert r.new_calculation and r.time_s == pytest.approx(0.01)
    assert (
        r.new_position.shape == r.new_velocity.shape == r.new_acceleration.shape == r.new_jerk.shape == (3,)
    )
    g.pass_to_input(p)
    np.testing.assert_array_equal(p.current_position, r.new_position)
    with pytest.raises(lissom.InvalidInputError, match="DoFs"):
        otg.Generator(dofs=2).update(p)
    bad = p.copy()
    bad.max_jerk = [1.0, -1.0, 1.0]
    with pytest.raises(lissom.InvalidInputError, match=r"max_jerk\[1\]"):
        g.update(bad)
    assert "UpdateResult(code=0" in repr(r)


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"dofs": 0}, "dofs"),
        ({"dofs": 17}, "dofs"),
        ({"dofs": 2.5}, "dofs"),
        ({"cycle_s": 0.0}, "cycle_s"),
        ({"cycle_s": float("nan")}, "cycle_s"),
    ],
)
def test_generator_rejects_bad_arguments(kw: dict[str, float], field: str) -> None:
    with pytest.raises(lissom.InvalidInputError) as err:
        otg.Generator(**kw)  # type: ignore[arg-type]
    assert err.value.field == field


def test_velocity_interface_needs_no_position_target() -> None:
    p = otg.Problem(
        current_position=[0.0, 0.0],
        current_velocity=[1.0, -1.0],
        target_velocity=[0.0, 0.5],
        max_acceleration=[1.0, 1.0],
        max_jerk=[1.0, 1.0],
        control_interface="velocity",
    )
    traj = otg.plan(p)
    _, v, a = traj.at(traj.duration_s)
    np.testing.assert_allclose(v, [0.0, 0.5], atol=1e-9)
    np.testing.assert_allclose(a, [0.0, 0.0], atol=1e-9)


def test_discrete_durations_are_whole_cycles() -> None:
    traj = otg.plan(problem(duration_discretization="discrete", cycle_s=0.004))
    cycles = traj.duration_s / 0.004
    assert abs(cycles - round(cycles)) < 1e-9
