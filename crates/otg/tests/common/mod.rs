//! Seeded problem generation shared by the integration tests and the benchmarks.
//!
//! The generator is the workspace's shared SplitMix64 (`lissom-test-support`).
#![allow(dead_code)]

use lissom_otg::{Input, MAX_DOFS};

pub use lissom_test_support::Rng;

/// A strictly valid full-state problem: positions U[-5, 5], limits U[0.1, 10], velocities
/// within 0.9 of the limits, accelerations with headroom (the distribution of ruckig-notes
/// section 5). `rest` zeroes every velocity and acceleration.
pub fn full_state(rng: &mut Rng, dofs: usize, rest: bool) -> Input {
    let mut input = Input::new(dofs);
    for i in 0..dofs.min(MAX_DOFS) {
        let vmax = rng.uniform(0.1, 10.0);
        let amax = rng.uniform(0.1, 10.0);
        let jmax = rng.uniform(0.1, 10.0);
        input.max_velocity[i] = vmax;
        input.max_acceleration[i] = amax;
        input.max_jerk[i] = jmax;
        input.current_position[i] = rng.uniform(-5.0, 5.0);
        input.target_position[i] = rng.uniform(-5.0, 5.0);
        if rest {
            continue;
        }
        let v0 = rng.uniform(-0.9, 0.9) * vmax;
        let vf = rng.uniform(-0.9, 0.9) * vmax;
        input.current_velocity[i] = v0;
        input.target_velocity[i] = vf;
        input.current_acceleration[i] = headroom(rng, v0, vmax, amax, jmax, false);
        input.target_acceleration[i] = headroom(rng, vf, vmax, amax, jmax, true);
    }
    input
}

/// An acceleration of random sign that leaves (or, `arriving`, reaches) velocity `v` without
/// crossing the velocity limits.
fn headroom(rng: &mut Rng, v: f64, vmax: f64, amax: f64, jmax: f64, arriving: bool) -> f64 {
    let positive = rng.unit() < 0.5;
    let room = if positive != arriving { vmax - v } else { v + vmax };
    let bound = amax.min((2.0 * jmax * room.max(0.0)).sqrt());
    let magnitude = rng.uniform(0.0, 0.95) * bound;
    if positive {
        magnitude
    } else {
        -magnitude
    }
}
