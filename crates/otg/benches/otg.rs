//! Criterion benchmarks of the OTG core: `plan` for 1, 3, 6 and 7 DoFs (full states and
//! rest-to-rest), and `Generator::update` in steady state and when it replans every cycle.
//!
//! Run with `cargo bench -p lissom-otg` (or `make bench-rust`).

#[path = "../tests/common/mod.rs"]
mod common;

use common::{full_state, Rng};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use lissom_otg::{plan, Generator, Input, Output, Trajectory};
use std::hint::black_box;

/// Problems are cycled through so that a benchmark sees many shapes, not one cached case.
const PROBLEMS: usize = 512;

fn problems(dofs: usize, rest: bool, seed: u64) -> Vec<Input> {
    let mut rng = Rng::new(seed);
    (0..PROBLEMS).map(|_| full_state(&mut rng, dofs, rest)).collect()
}

fn bench_plan(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan");
    for (dofs, rest) in [(7, false), (7, true), (6, false), (3, false), (1, false)] {
        let inputs = problems(dofs, rest, 1);
        let name = if rest { "rest_to_rest" } else { "full_state" };
        let mut trajectory = Trajectory::new();
        let mut k = 0;
        group.bench_with_input(BenchmarkId::new(name, dofs), &inputs, |b, inputs| {
            b.iter(|| {
                k = (k + 1) % inputs.len();
                black_box(plan(black_box(&inputs[k]), &mut trajectory)).ok();
            })
        });
    }
    group.finish();
}

fn bench_update(c: &mut Criterion) {
    let mut group = c.benchmark_group("update_7dof");
    let inputs = problems(7, false, 2);
    let mut output = Output::default();

    let mut generator = Generator::new(7, 0.001).expect("valid generator");
    let steady = inputs[0];
    generator.update(&steady, &mut output);
    group.bench_function("steady", |b| {
        b.iter(|| {
            // Long trajectories: stay inside them by restarting the clock now and then.
            if output.time_s > 0.9 * output.trajectory.duration_s() {
                generator.reset();
            }
            black_box(generator.update(black_box(&steady), &mut output))
        })
    });

    let mut generator = Generator::new(7, 0.001).expect("valid generator");
    let mut k = 0;
    let mut moving = inputs.clone();
    group.bench_function("replan_every_cycle", |b| {
        b.iter(|| {
            k = (k + 1) % moving.len();
            moving[k].target_position[0] += 1e-4;
            black_box(generator.update(black_box(&moving[k]), &mut output))
        })
    });
    group.finish();
}

criterion_group!(benches, bench_plan, bench_update);
criterion_main!(benches);
