//! `CartesianGenerator::update` (steady cycles, moving and jumping targets, half turns, and
//! every error path) must not allocate.
//!
//! A counting global allocator counts allocations made on the thread under test while
//! counting is switched on (other test-harness threads may allocate freely).

// A `GlobalAlloc` implementation is unsafe by definition. This one only counts and forwards
// every call to the system allocator unchanged.
#![allow(unsafe_code)]

mod common;

use common::{limits, random_moving_state, Rng};
use lissom_cartesian::{CartesianGenerator, CartesianState, Pose, Real, Vec3};
use lissom_frames::so3;
use nalgebra::Translation3;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: thread-local storage may already be gone while a thread shuts down.
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
}

// SAFETY: every method forwards to `System` with the caller's arguments, so the allocator's
// contract is exactly `System`'s; the bookkeeping touches only const-initialized thread-locals,
// which never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded unchanged.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn counted<R>(f: impl FnOnce() -> R) -> (R, usize) {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|on| on.set(true));
    let r = f();
    COUNTING.with(|on| on.set(false));
    (r, COUNT.with(|c| c.get()))
}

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
