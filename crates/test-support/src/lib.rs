//! Helpers every crate's tests need, in one place (a dev-dependency only; nothing in the
//! control cycle depends on it):
//!
//! * [`CountingAllocator`] and [`count_allocations`]: the allocation test behind the
//!   "no allocation per cycle" invariant. A test binary installs the allocator with
//!   `#[global_allocator] static GLOBAL: CountingAllocator = CountingAllocator;` and wraps the
//!   code under test in [`count_allocations`]. Only allocations made on the calling thread
//!   while it runs are counted, so other test threads of the same binary may allocate freely.
//! * [`Rng`]: SplitMix64, a tiny seeded generator, so that random tests are reproducible
//!   across platforms without a `rand` dependency.

// A `GlobalAlloc` implementation is unsafe by definition. This one only counts and forwards
// every call to the system allocator unchanged.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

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

/// A global allocator that forwards to the system allocator and counts the allocations
/// (including reallocations) made inside [`count_allocations`] on its thread.
pub struct CountingAllocator;

// SAFETY: every method forwards to `System` with the caller's arguments, so the allocator's
// contract is exactly `System`'s; the bookkeeping touches only const-initialized thread-locals,
// which never allocate.
unsafe impl GlobalAlloc for CountingAllocator {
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

/// Run `f` and return its result with the number of allocations it made on this thread
/// (0 unless the binary installed [`CountingAllocator`] as its global allocator).
pub fn count_allocations<R>(f: impl FnOnce() -> R) -> (R, usize) {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|on| on.set(true));
    let r = f();
    COUNTING.with(|on| on.set(false));
    (r, COUNT.with(Cell::get))
}

/// SplitMix64: small, fast, and good enough to draw test problems.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator with this seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[global_allocator]
    static GLOBAL: CountingAllocator = CountingAllocator;

    #[test]
    fn counts_allocations_of_this_thread_only() {
        let (v, n) = count_allocations(|| vec![1u8; 64]);
        assert_eq!(v.len(), 64);
        assert_eq!(n, 1);
        let ((), n) = count_allocations(|| {
            std::hint::black_box(std::thread::spawn(|| vec![0u8; 8]).join().ok());
        });
        // Spawning allocates on this thread; the vector on the other thread is not counted.
        assert!(n >= 1);
        let ((), none) = count_allocations(|| {
            std::hint::black_box(1 + 1);
        });
        assert_eq!(none, 0);
    }

    #[test]
    fn generator_is_seeded_and_uniform_in_range() {
        let (mut a, mut b) = (Rng::new(7), Rng::new(7));
        let xs: Vec<f64> = (0..1000).map(|_| a.uniform(-2.0, 3.0)).collect();
        assert!(xs.iter().all(|&x| (-2.0..3.0).contains(&x)));
        assert!(xs.iter().zip((0..1000).map(|_| b.uniform(-2.0, 3.0))).all(|(x, y)| *x == y));
        let mean = xs.iter().sum::<f64>() / 1000.0;
        assert!((mean - 0.5).abs() < 0.2, "mean {mean}");
    }
}
