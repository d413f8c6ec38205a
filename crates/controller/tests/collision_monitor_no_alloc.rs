//! `CollisionClearance` does not allocate in its per-cycle methods: a counting global
//! allocator around many `set_human`, `clearance_m` and `swept_clearance_m` calls.

mod common;

use common::*;
use lissom_controller::*;
use lissom_test_support::{count_allocations, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

// One test only in this binary, so no other test thread allocates while we count.
#[test]
fn clearance_queries_do_not_allocate() {
    let m = model();
    let ground = lissom_collision::WorldBox::axis_aligned(
        nalgebra::Point3::new(0.0, 0.0, -0.6),
        nalgebra::Vector3::new(2.0, 2.0, 0.5),
    )
    .expect("box");
    let mut monitor =
        CollisionClearance::new(&m, &[lissom_collision::Obstacle::Box(ground)]).expect("monitor");
    let goal = [0.6, 0.3, 0.2, -0.9, 0.1, 0.7, 0.3];
    let mut hands = Vec::new();
    for k in 0..50 {
        // From far away to on the path, so the sweeps bisect and refine their margins.
        let s = k as Real / 49.0;
        hands.push(flange_in_base(&goal) + Vec3::new(0.6 * (1.0 - s), 0.0, 0.0));
    }
    let people: Vec<Human> = hands.iter().map(|&hand| person(0.0, hand.x + 0.2, hand)).collect();
    let mut q = Q0;
    let mut low = Real::INFINITY;
    let ((), allocations) = count_allocations(|| {
        for (k, h) in people.iter().enumerate() {
            monitor.set_human(h);
            let s = k as Real / 49.0;
            for i in 0..7 {
                q[i] = Q0[i] + s * (goal[i] - Q0[i]);
            }
            low = low.min(monitor.clearance_m(&m, &q));
            low = low.min(monitor.swept_clearance_m(&m, &q, &goal));
            if k % 10 == 9 {
                monitor.clear_human();
                low = low.min(monitor.swept_clearance_m(&m, &Q0, &goal));
            }
        }
    });
    // The calls did real work: the person ended up on the path.
    assert!(low < 0.05, "never close ({low})");
    assert_eq!(allocations, 0, "{} allocations in the clearance queries", allocations);
}
