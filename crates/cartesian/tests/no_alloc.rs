//! `CartesianGenerator::update` (steady cycles, moving and jumping targets, half turns, and
//! every error path) must not allocate.
//!
//! A counting global allocator counts allocations made on the thread under test while
//! counting is switched on (other test-harness threads may allocate freely).

mod common;

use common::{limits, random_moving_state, Rng};
use lissom_cartesian::{CartesianGenerator, CartesianState, Pose, Real, Vec3};
use lissom_frames::so3;
use lissom_test_support::{count_allocations as counted, CountingAllocator};
use nalgebra::Translation3;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn update_does_not_allocate() {
    let l = limits();
    let mut rng = Rng::new(9);
    // Everything the loop needs is made before counting starts.
    let targets: Vec<CartesianState> = (0..20).map(|_| random_moving_state(&mut rng, &l)).collect();
    let half_turn = CartesianState::at_rest(Pose::from_parts(
        Translation3::new(0.0, 0.0, 0.0),
        so3::exp(&Vec3::new(0.0, 0.0, std::f64::consts::PI)),
    ));
    let mut generator = CartesianGenerator::new(l).expect("limits");
    let mut nan_state = CartesianState::at_rest(Pose::identity());
    nan_state.twist_in_base[2] = Real::NAN;
    let (cycles, allocations) = counted(|| {
        let mut current = CartesianState::at_rest(Pose::identity());
        let mut cycles = 0;
        for target in targets.iter().chain(std::iter::once(&half_turn)) {
            for _ in 0..30 {
                if let Ok(update) = generator.update(&current, target, 0.01) {
                    current = update.state;
                    cycles += 1;
                }
            }
        }
        // Error paths: bad state, bad cycle time.
        let bad = generator.update(&nan_state, &half_turn, 0.01).is_err()
            && generator.update(&current, &half_turn, -1.0).is_err();
        (cycles, bad)
    });
    assert_eq!(cycles, (630, true));
    assert_eq!(allocations, 0, "update allocated {allocations} times");
}
