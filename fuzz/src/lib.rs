//! Shared oracles of the fuzz targets: an allocation recorder and bit-exact comparisons.
//!
//! The recorder is the global allocator of every target that links this crate. It keeps the
//! largest single allocation request since the last [`largest_allocation`] call, so that a target
//! can assert that a loader "allocates no more than the file's size allows" (SPEC §9 R1), not
//! only that it does not crash. libFuzzer runs a target on one thread, so one atomic suffices.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use fqi_transitions::TransitionSet;

static LARGEST: AtomicUsize = AtomicUsize::new(0);

/// Forwards to [`System`], recording the largest request.
struct Recording;

// SAFETY: every call is forwarded unchanged to `System`.
unsafe impl GlobalAlloc for Recording {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        LARGEST.fetch_max(layout.size(), Ordering::Relaxed);
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LARGEST.fetch_max(new_size, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Recording = Recording;

/// Runs `f` and returns its result with the largest single allocation it requested.
pub fn largest_allocation<T>(f: impl FnOnce() -> T) -> (T, usize) {
    LARGEST.store(0, Ordering::Relaxed);
    let out = f();
    (out, LARGEST.load(Ordering::Relaxed))
}

/// Every stored number of a set as bits (`==` on `f64` equates `0.0` and `-0.0`).
pub fn bits(set: &TransitionSet) -> Vec<u64> {
    let mut out: Vec<u64> = set.states().iter().map(|v| v.to_bits()).collect();
    out.extend(set.rewards().iter().map(|v| v.to_bits()));
    out.extend(set.next_states().iter().map(|v| v.to_bits()));
    out.extend(set.plant_params().values().map(|v| v.to_bits()));
    out
}

/// Asserts that two sets are equal, floats bit for bit.
#[track_caller]
pub fn assert_identical(a: &TransitionSet, b: &TransitionSet) {
    assert_eq!(a, b, "the sets differ");
    assert!(bits(a) == bits(b), "the sets differ in the bits of a float");
}
