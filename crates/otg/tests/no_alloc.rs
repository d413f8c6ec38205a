//! `Generator::update` (steady cycles, replanning, and every error path) must not allocate.
//!
//! A counting global allocator counts allocations made on the thread under test while
//! counting is switched on (other test-harness threads may allocate freely).

mod common;

use common::{full_state, Rng};
use lissom_otg::{plan, validate, Generator, Output, ResultCode, Trajectory, MAX_DOFS};
use lissom_test_support::{count_allocations, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Run `f` and return how many allocations it made on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    count_allocations(f).1
}

#[test]
fn the_counter_sees_allocations() {
    let n = allocations(|| {
        let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
        drop(v);
    });
    assert_eq!(n, 1);
}

#[test]
fn update_never_allocates() {
    let mut rng = Rng::new(7);
    let mut problems: Vec<_> = (0..12).map(|k| full_state(&mut rng, 7, k % 3 == 0)).collect();
    // Position limits: loose on every DoF, and on DoF 0 close ahead of a fast start (an
    // unavoidable crossing) or just past the target (active limits).
    for (k, problem) in problems.iter_mut().enumerate().filter(|(k, _)| k % 2 == 1) {
        let (mut lo, mut hi) = ([-1e3; MAX_DOFS], [1e3; MAX_DOFS]);
        problem.target_velocity[0] = 0.0;
        problem.target_acceleration[0] = 0.0;
        if k % 4 == 1 {
            problem.current_velocity[0] = problem.max_velocity[0] * 0.9;
            problem.current_acceleration[0] = 0.0;
            hi[0] = problem.current_position[0] + 1e-3;
            problem.target_position[0] = problem.current_position[0] - 1.0;
        } else {
            hi[0] = problem.current_position[0].max(problem.target_position[0]) + 0.01;
            lo[0] = problem.current_position[0].min(problem.target_position[0]) - 0.01;
        }
        problem.min_position = Some(lo);
        problem.max_position = Some(hi);
    }
    let mut generator = Generator::new(7, 0.01).expect("valid generator");
    let mut output = Output::default();
    let mut trajectory = Trajectory::new();
    let mut codes = Vec::with_capacity(10_000);
    let n = allocations(|| {
        for problem in &problems {
            let mut input = *problem;
            // First cycle plans; fed back, the next ones only sample.
            for _ in 0..20 {
                codes.push(generator.update(&input, &mut output));
                output.pass_to_input(&mut input);
            }
            // Not fed back: every cycle is a new problem and replans.
            for _ in 0..5 {
                codes.push(generator.update(problem, &mut output));
            }
            // Replan every cycle: the target moves and the state is fed back.
            for _ in 0..15 {
                input.target_position[0] += 1e-4;
                codes.push(generator.update(&input, &mut output));
                output.pass_to_input(&mut input);
            }
            // Error paths: invalid values, wrong DoF count, validation and plan directly.
            let mut bad = input;
            bad.max_jerk[3] = f64::NAN;
            codes.push(generator.update(&bad, &mut output));
            let _ = validate(&bad);
            bad.dofs = 3;
            codes.push(generator.update(&bad, &mut output));
            let _ = plan(problem, &mut trajectory);
        }
    });
    assert_eq!(n, 0, "update allocated {n} times");
    assert!(codes.contains(&ResultCode::Working));
    assert!(codes.contains(&ResultCode::InvalidInput));
    assert!(codes.contains(&ResultCode::PositionLimitUnavoidable));
}

#[test]
fn planning_through_waypoints_never_allocates() {
    let mut rng = Rng::new(8);
    let problems: Vec<_> = (0..4).map(|k| full_state(&mut rng, 7, k % 2 == 0)).collect();
    let waypoints: Vec<f64> = (0..3 * 7).map(|_| rng.uniform(-5.0, 5.0)).collect();
    let mut trajectory = Box::new(lissom_otg::WaypointTrajectory::new());
    let mut results = Vec::with_capacity(16);
    let n = allocations(|| {
        for problem in &problems {
            results.push(lissom_otg::plan_waypoints(problem, &waypoints, &mut trajectory).is_ok());
            // Error paths: a ragged slice and a NaN waypoint.
            results.push(lissom_otg::plan_waypoints(problem, &waypoints[..5], &mut trajectory).is_ok());
            let mut bad = [0.0; 7];
            bad[3] = f64::NAN;
            results.push(lissom_otg::plan_waypoints(problem, &bad, &mut trajectory).is_ok());
        }
    });
    assert_eq!(n, 0, "plan_waypoints allocated {n} times");
    assert_eq!(results.iter().filter(|&&ok| ok).count(), problems.len());
}
