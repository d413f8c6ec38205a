"""Arbitrary floats into Problem, plan, plan_batch and Generator: never a crash, always a
typed error (InvalidInputError for invalid input, PlanningError for no solution)."""

from __future__ import annotations

import math
import os

import lissom
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lissom import otg

# Seeded like every random test here: derandomized (the examples follow from the test itself),
# with the counts scaled by LISSOM_FUZZ_SCALE (default 1) for long runs.
_SCALE = float(os.environ.get("LISSOM_FUZZ_SCALE", "1"))


def _fuzz(examples: int):  # noqa: ANN202 - a hypothesis settings decorator
    return settings(
        max_examples=max(1, round(examples * _SCALE)),
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow],
    )


NASTY = st.sampled_from(
    [
        0.0,
        -0.0,
        1.0,
        -1.0,
        1e-300,
        -1e-300,
        5e-324,
        1e-12,
        1e12,
        1e300,
        -1e300,
        1.7e308,
        -1.7e308,
        math.inf,
        -math.inf,
        math.nan,
    ]
)
FLOATS = st.one_of(NASTY, st.floats(allow_nan=True, allow_infinity=True), st.floats(-10, 10))
FIELDS = [
    "current_position",
    "current_velocity",
    "current_acceleration",
    "target_position",
    "target_velocity",
    "target_acceleration",
    "max_velocity",
    "max_acceleration",
    "max_jerk",
    "min_velocity",
    "min_acceleration",
]
OPTIONS = st.fixed_dictionaries(
    {
        "control_interface": st.sampled_from(["position", "velocity"]),
        "synchronization": st.sampled_from(["time", "time_if_necessary", "phase", "none"]),
        "duration_discretization": st.sampled_from(["continuous", "discrete"]),
        "cycle_s": st.one_of(st.none(), FLOATS),
        "minimum_duration_s": st.one_of(st.none(), FLOATS),
    }
)
TYPED = (lissom.InvalidInputError, lissom.PlanningError)


@st.composite
def problems(draw: st.DrawFn) -> dict[str, object]:
    dofs = draw(st.integers(1, 4))
    kw: dict[str, object] = {}
    for name in FIELDS:
        if name in ("min_velocity", "min_acceleration") and draw(st.booleans()):
            continue
        kw[name] = draw(st.lists(FLOATS, min_size=dofs, max_size=dofs))
    kw["enabled"] = draw(st.lists(st.booleans(), min_size=dofs, max_size=dofs))
    kw.update(draw(OPTIONS))
    return kw


def _plan(kw: dict[str, object]) -> None:
    try:
        p = otg.Problem(**kw)  # type: ignore[arg-type]
    except lissom.InvalidInputError:
        return
    try:
        traj = otg.plan(p)
    except TYPED:
        return
    assert traj.duration_s >= 0.0
    traj.sample([0.0, traj.duration_s / 2, traj.duration_s])
    try:
        g = otg.Generator(dofs=p.dofs, cycle_s=0.001)
        for _ in range(3):
            r = g.update(p)
            assert r.code in {int(c) for c in otg.ResultCode}
            if r.ok:
                r.pass_to_input(p)
    except TYPED:
        pass


@_fuzz(400)
@given(problems())
def test_arbitrary_floats_never_crash(kw: dict[str, object]) -> None:
    _plan(kw)


@_fuzz(300)
@given(problems(), st.integers(0, 3), st.sampled_from(FIELDS[:6]), FLOATS)
def test_valid_problems_with_one_bad_value(kw: dict[str, object], dof: int, field: str, value: float) -> None:
    """A sane problem with one field replaced: validation must name that field if it rejects."""
    dofs = len(kw["current_position"])  # type: ignore[arg-type]
    sane: dict[str, object] = {
        "current_position": [0.0] * dofs,
        "target_position": [1.0] * dofs,
        "max_velocity": [1.0] * dofs,
        "max_acceleration": [1.0] * dofs,
        "max_jerk": [1.0] * dofs,
    }
    row = [0.0] * dofs
    row[dof % dofs] = value
    sane[field] = row
    try:
        p = otg.Problem(**sane)  # type: ignore[arg-type]
    except lissom.InvalidInputError as e:
        assert e.field == field, (e, field)
        assert e.dof == dof % dofs
        return
    try:
        otg.plan(p)
    except lissom.PlanningError:
        pass


@_fuzz(150)
@given(st.integers(1, 5), st.integers(1, 3), st.data())
def test_plan_batch_never_crashes(n: int, dofs: int, data: st.DataObject) -> None:
    arrays = {
        name: np.array(data.draw(st.lists(FLOATS, min_size=n * dofs, max_size=n * dofs))).reshape(n, dofs)
        for name in FIELDS[:9]
    }
    try:
        durations, codes = otg.plan_batch(**arrays)  # type: ignore[arg-type]
    except lissom.InvalidInputError:
        return
    valid = {int(c) for c in otg.ResultCode} - {1}
    assert set(codes.tolist()) <= valid
    assert np.all(np.isnan(durations) == (codes != 0))


@given(st.one_of(st.integers(-5, 40), st.floats(), st.text(max_size=3), st.none()), FLOATS)
def test_generator_arguments_never_crash(dofs: object, cycle_s: float) -> None:
    try:
        otg.Generator(dofs=dofs, cycle_s=cycle_s)  # type: ignore[arg-type]
    except lissom.InvalidInputError:
        pass


@given(st.one_of(FLOATS, st.lists(FLOATS, max_size=4)))
def test_sampling_arbitrary_times_never_crashes(t: object) -> None:
    traj = otg.plan(
        otg.Problem(
            current_position=[0.0], target_position=[1.0], max_velocity=1, max_acceleration=1, max_jerk=1
        )
    )
    try:
        if isinstance(t, list):
            traj.sample(t)
        else:
            traj.at(t)  # type: ignore[arg-type]
    except lissom.InvalidInputError:
        pass
