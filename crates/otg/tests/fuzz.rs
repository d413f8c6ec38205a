//! Property test: `validate`, `plan` and `Generator::update` never panic, whatever the floats.
//!
//! Two input distributions: arbitrary bit patterns (NaN, infinities, subnormals, huge values:
//! mostly rejected by validation), and plausible but extreme problems that reach the solver.

use lissom_otg::{
    plan, validate, ControlInterface, DurationDiscretization, Generator, Input, Output, ResultCode,
    Synchronization, Trajectory, MAX_DOFS,
};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Seeded like every random test here (`LISSOM_FUZZ_SEED`, default 1), with the case count from
/// `LISSOM_FUZZ_CASES` (default `cases`): a failure reproduces, and a long run is one variable away.
fn config(cases: u32) -> ProptestConfig {
    let env = |name: &str| std::env::var(name).ok();
    ProptestConfig {
        cases: env("LISSOM_FUZZ_CASES").and_then(|s| s.parse().ok()).unwrap_or(cases),
        rng_seed: RngSeed::Fixed(env("LISSOM_FUZZ_SEED").and_then(|s| s.parse().ok()).unwrap_or(1)),
        ..ProptestConfig::default()
    }
}

fn any_float() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => proptest::num::f64::ANY,
        2 => -10.0..10.0f64,
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(1e-300),
        1 => Just(f64::MAX),
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(1e12),
    ]
}

/// Magnitudes over the range users hit and beyond, either sign.
fn extreme_float() -> impl Strategy<Value = f64> {
    (-15.0..6.0f64, any::<bool>(), 0..8u8).prop_map(|(exp, negative, special)| match special {
        0 => 0.0,
        _ => {
            let x = 10f64.powf(exp);
            if negative {
                -x
            } else {
                x
            }
        }
    })
}

fn positive_extreme() -> impl Strategy<Value = f64> {
    (-4.0..5.0f64).prop_map(|e| 10f64.powf(e))
}

fn options() -> impl Strategy<Value = (ControlInterface, Synchronization, DurationDiscretization)> {
    (
        prop_oneof![Just(ControlInterface::Position), Just(ControlInterface::Velocity)],
        prop_oneof![
            Just(Synchronization::Time),
            Just(Synchronization::TimeIfNecessary),
            Just(Synchronization::Phase),
            Just(Synchronization::None),
        ],
        prop_oneof![Just(DurationDiscretization::Continuous), Just(DurationDiscretization::Discrete)],
    )
}

type Fields = [[f64; MAX_DOFS]; 11];

/// `Fields` from a flat vector (strategies over vectors keep their value trees on the heap;
/// nested arrays of strategies overflow the test thread's stack).
fn fields(flat: &[f64]) -> Fields {
    let mut f = [[0.0; MAX_DOFS]; 11];
    for (k, x) in flat.iter().enumerate().take(11 * MAX_DOFS) {
        f[k / MAX_DOFS][k % MAX_DOFS] = *x;
    }
    f
}

fn build(
    dofs: usize,
    f: Fields,
    enabled: [bool; MAX_DOFS],
    opts: (ControlInterface, Synchronization, DurationDiscretization),
    cycle_s: f64,
    minimum: Option<f64>,
    asymmetric: bool,
) -> Input {
    let mut input = Input::new(dofs);
    input.current_position = f[0];
    input.current_velocity = f[1];
    input.current_acceleration = f[2];
    input.target_position = f[3];
    input.target_velocity = f[4];
    input.target_acceleration = f[5];
    input.max_velocity = f[6];
    input.max_acceleration = f[7];
    input.max_jerk = f[8];
    if asymmetric {
        input.min_velocity = Some(f[9]);
        input.min_acceleration = Some(f[10]);
        // Position limits around the target, from the same arbitrary floats.
        let (mut lo, mut hi) = ([0.0; MAX_DOFS], [0.0; MAX_DOFS]);
        for i in 0..MAX_DOFS {
            lo[i] = f[3][i] - f[9][i].abs();
            hi[i] = f[3][i] + f[10][i].abs();
        }
        input.min_position = Some(lo);
        input.max_position = Some(hi);
    }
    input.enabled = enabled;
    (input.control_interface, input.synchronization, input.duration_discretization) = opts;
    input.cycle_s = cycle_s;
    input.minimum_duration_s = minimum;
    input
}

fn exercise(input: &Input) {
    let valid = validate(input);
    let mut trajectory = Trajectory::new();
    let planned = plan(input, &mut trajectory);
    if valid.is_err() {
        assert!(planned.is_err(), "plan accepted an input that validate rejects: {input:?}");
    }
    if planned.is_ok() || planned.is_err_and(|e| e.trajectory_usable()) {
        let d = trajectory.duration_s();
        assert!(d.is_finite() && d >= 0.0, "duration {d} for {input:?}");
        let mut s = [[0.0; MAX_DOFS]; 4];
        let [p, v, a, j] = &mut s;
        trajectory.at(d, p, v, a, j);
    }
    let cycle = if input.cycle_s.is_finite() && input.cycle_s > 0.0 { input.cycle_s } else { 0.001 };
    if let Ok(mut generator) = Generator::new(input.dofs, cycle) {
        let mut output = Output::default();
        let mut next = *input;
        for _ in 0..3 {
            let code = generator.update(&next, &mut output);
            if (code as i32) < 0 {
                assert_ne!(code, ResultCode::Finished);
                break;
            }
            output.pass_to_input(&mut next);
        }
    }
}

proptest! {
    #![proptest_config(config(2000))]

    #[test]
    fn arbitrary_floats_never_panic(
        dofs in 0usize..=MAX_DOFS + 2,
        flat in proptest::collection::vec(any_float(), 11 * MAX_DOFS),
        enabled in proptest::collection::vec(any::<bool>(), MAX_DOFS),
        opts in options(),
        cycle_s in any_float(),
        minimum in proptest::option::of(any_float()),
        asymmetric in any::<bool>(),
    ) {
        let mut on = [true; MAX_DOFS];
        on.iter_mut().zip(&enabled).for_each(|(o, e)| *o = *e);
        exercise(&build(dofs, fields(&flat), on, opts, cycle_s, minimum, asymmetric));
    }
}

proptest! {
    #![proptest_config(config(300))]

    #[test]
    fn extreme_but_plausible_problems_never_panic(
        dofs in 1usize..=4,
        states in proptest::collection::vec(extreme_float(), 6 * MAX_DOFS),
        limits in proptest::collection::vec(positive_extreme(), 3 * MAX_DOFS),
        opts in options(),
        cycle_s in prop_oneof![Just(0.001), Just(0.004), Just(0.01)],
        minimum in proptest::option::of(0.0..20.0f64),
    ) {
        let mut flat = states;
        flat.extend(limits);
        let mut f = fields(&flat);
        // Keep targets inside the limits so that most problems reach the solver.
        let [_, _, _, _, vf, af, vmax, amax, jmax, _, _] = &mut f;
        for (((v, a), (&vm, &am)), &jm) in
            vf.iter_mut().zip(af.iter_mut()).zip(vmax.iter().zip(amax.iter())).zip(jmax.iter())
        {
            *v = v.clamp(-0.9 * vm, 0.9 * vm);
            let bound = 0.9 * am.min((2.0 * jm * (vm - v.abs())).sqrt());
            *a = a.clamp(-bound, bound);
        }
        exercise(&build(dofs, f, [true; MAX_DOFS], opts, cycle_s, minimum, false));
    }
}

/// Found by `arbitrary_floats_never_panic`: a displacement of 1.8e308 at a velocity limit of
/// 1e-300 cannot be made in any finite time. The linear-regime step used to loop forever on
/// the infinite duration; planning must end with an error instead.
#[test]
fn a_goal_out_of_reach_in_finite_time_is_an_error() {
    let mut input = Input::new(1);
    input.current_position[0] = 2.2250738585072014e-308;
    input.current_velocity[0] = -3.11782644642867e-52;
    input.current_acceleration[0] = -3.539942372052852;
    input.target_position[0] = f64::MAX;
    input.target_velocity[0] = 1e-300;
    input.target_acceleration[0] = -3.37239684046123e-9;
    input.max_velocity[0] = 1e-300;
    input.max_acceleration[0] = f64::MAX;
    input.max_jerk[0] = f64::MAX;
    input.synchronization = Synchronization::None;
    let mut trajectory = Trajectory::new();
    assert!(plan(&input, &mut trajectory).is_err());
}
