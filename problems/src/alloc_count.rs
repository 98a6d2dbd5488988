//! Counting heap allocations, to prove that a solve allocates nothing.
//!
//! [`CountingAllocator`] wraps the system allocator and counts every `alloc`,
//! `alloc_zeroed` and `realloc` (frees are not counted), per thread and in total. It does
//! nothing until a binary installs it as its global allocator:
//!
//! ```ignore
//! use handforce_problems::alloc_count::{self, CountingAllocator};
//!
//! #[global_allocator]
//! static ALLOCATOR: CountingAllocator = CountingAllocator;
//!
//! fn main() {
//!     assert!(alloc_count::installed());
//!     let (value, allocations) = alloc_count::count(|| vec![1.0f64; 10].iter().sum::<f64>());
//!     assert_eq!((value, allocations), (10.0, 1));
//! }
//! ```
//!
//! [`allocations`] reads the calling thread's counter, so test threads running side by side
//! do not see each other's allocations; [`total_allocations`] counts every thread. Without
//! the allocator installed both stay 0 ([`installed`] says which). The counting costs one
//! relaxed atomic add and one thread-local add per allocation, nothing per free.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

/// The system allocator with allocation counters; install with `#[global_allocator]`.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAllocator;

static TOTAL: AtomicU64 = AtomicU64::new(0);

thread_local! {
    // const-initialised and without a destructor: reading it never allocates
    static THREAD: Cell<u64> = const { Cell::new(0) };
}

#[inline]
fn record() {
    TOTAL.fetch_add(1, Ordering::Relaxed);
    // `try_with`: an allocation during thread teardown is counted in the total only
    let _ = THREAD.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every call is forwarded unchanged to `System`, which upholds the contract.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record();
        // SAFETY: the caller's contract for `alloc` is passed on.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        record();
        // SAFETY: as for `alloc`.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record();
        // SAFETY: `ptr` was allocated by `System` (through this wrapper) with `layout`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` (through this wrapper) with `layout`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Allocations (and reallocations) made by the calling thread since it started; 0 when
/// [`CountingAllocator`] is not the global allocator.
pub fn allocations() -> u64 {
    THREAD.with(Cell::get)
}

/// Allocations made by every thread since the process started; 0 when
/// [`CountingAllocator`] is not the global allocator.
pub fn total_allocations() -> u64 {
    TOTAL.load(Ordering::Relaxed)
}

/// Whether [`CountingAllocator`] is the global allocator (checked by allocating one byte).
pub fn installed() -> bool {
    let before = allocations();
    drop(std::hint::black_box(Box::new(0u8)));
    allocations() > before
}

static INSTALLED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();

/// [`installed`], checked once per process (cheap after the first call).
pub fn is_counting() -> bool {
    *INSTALLED.get_or_init(installed)
}

/// Run `f` and return its result with the number of allocations the calling thread made
/// inside it.
pub fn count<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let before = allocations();
    let r = f();
    let after = allocations();
    (r, after - before)
}
