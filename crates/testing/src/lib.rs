//! Test support shared by the workspace's test suites, benches and fuzz targets.
//!
//! - An allocator that records the largest single allocation request, so that a test can assert
//!   that a loader "allocates no more than the file's size allows", not only that it does not
//!   crash. [`record_allocations!`] installs [`Recording`] as the global allocator of the test
//!   binary that invokes it. It forwards every call unchanged to [`System`] and keeps, per thread,
//!   the largest request since the last [`largest_allocation`] on that thread, so tests that run
//!   in parallel do not see each other's allocations.
//! - With the `criterion` feature, `ThreadCpuTime`: a criterion measurement that reads the
//!   benchmark thread's own CPU time.
//!
//! # Example
//! ```standalone_crate
//! fqi_testing::record_allocations!();
//!
//! let (v, largest) = fqi_testing::largest_allocation(|| vec![1u8; 5000]);
//! assert_eq!(v.len(), 5000);
//! assert!(largest >= 5000);
//! ```

#![deny(missing_docs)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

/// The recording allocator: [`System`], plus the per-thread record of the largest request.
#[derive(Debug)]
pub struct Recording;

fn record(size: usize) {
    // `try_with`: the allocator may run while the thread's locals are being torn down.
    let _ = LARGEST.try_with(|c| c.set(c.get().max(size)));
}

// SAFETY: every call is forwarded unchanged to `System`, which upholds `GlobalAlloc`'s
// contract; recording the size touches only a thread-local `Cell` and never allocates.
unsafe impl GlobalAlloc for Recording {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: the caller upholds `GlobalAlloc::alloc`'s contract, forwarded as is.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: as in `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` through this allocator, with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(new_size);
        // SAFETY: `ptr` came from `System` through this allocator, with this layout; the
        // caller upholds the contract on `new_size`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[cfg(feature = "criterion")]
mod clock;
#[cfg(feature = "criterion")]
pub use clock::ThreadCpuTime;

/// Installs [`Recording`] as the global allocator of the binary: invoke it once, at the top of
/// a test crate (a binary has one global allocator).
#[macro_export]
macro_rules! record_allocations {
    () => {
        #[global_allocator]
        static RECORDING_ALLOCATOR: $crate::Recording = $crate::Recording;
    };
}

/// Runs `f` and returns its result with the largest single allocation request it made on this
/// thread (0 if it made none).
///
/// # Panics
/// If [`Recording`] is not the global allocator (see [`record_allocations!`]): without it every
/// bound would hold trivially.
///
/// ```should_panic,standalone_crate
/// // No `record_allocations!()` in this binary.
/// let _ = fqi_testing::largest_allocation(|| vec![1u8; 5000]);
/// ```
pub fn largest_allocation<T>(f: impl FnOnce() -> T) -> (T, usize) {
    LARGEST.with(|c| c.set(0));
    drop(std::hint::black_box(Vec::<u8>::with_capacity(1)));
    assert!(
        LARGEST.with(Cell::get) > 0,
        "fqi_testing::Recording is not the global allocator: invoke fqi_testing::record_allocations!()"
    );
    LARGEST.with(|c| c.set(0));
    let out = f();
    (out, LARGEST.with(Cell::get))
}
