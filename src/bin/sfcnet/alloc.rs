//! The CLI's allocator: mimalloc, wrapped to count live bytes, so that `sfcnet bench` reports
//! the exact peak heap use of each measurement (RSS is blurred by memory the allocator keeps).
//!
//! Why mimalloc: burn allocates a fresh tensor for nearly every operation, and glibc's malloc
//! hands large freed blocks back to the kernel and faults them in again (about 14k page faults
//! per two-pass detection of a 10k-point cloud); mimalloc reuses them, which made that
//! detection about 12 % faster (`docs/learned-design.md`, "Allocator").

use mimalloc::MiMalloc as Inner;
use std::alloc::{GlobalAlloc, Layout};
use std::cell::Cell;
use std::sync::atomic::{AtomicIsize, Ordering};

static CURRENT: AtomicIsize = AtomicIsize::new(0);
static PEAK: AtomicIsize = AtomicIsize::new(0);

/// Bytes a thread may allocate or free before it adds them to the shared counters.
///
/// Why: one shared atomic updated on every allocation made two threads fight over its cache
/// line; `perf` put 18 % of a four-pass detection in the allocator's two entry points, nearly
/// all of it the counters (mimalloc itself is a separate symbol). Batching per thread bounds
/// the error of the reported peak by this much per thread, far below the MiB the bench prints.
const FLUSH_BYTES: isize = 256 << 10;

thread_local! {
    // A const-initialised `Cell` has no destructor and never allocates, so the allocator may
    // touch it at any time, thread exit included.
    static UNFLUSHED: Cell<isize> = const { Cell::new(0) };
}

/// Adds `delta` bytes to this thread's share, and to the shared counters once it is large.
fn count(delta: isize) {
    let flush = UNFLUSHED
        .try_with(|u| {
            let v = u.get() + delta;
            if v.abs() >= FLUSH_BYTES {
                u.set(0);
                v
            } else {
                u.set(v);
                0
            }
        })
        // The thread's storage is gone (thread teardown): count directly.
        .unwrap_or(delta);
    if flush > 0 {
        let now = CURRENT.fetch_add(flush, Ordering::Relaxed) + flush;
        if now > PEAK.load(Ordering::Relaxed) {
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
    } else if flush < 0 {
        CURRENT.fetch_add(flush, Ordering::Relaxed);
    }
}

/// mimalloc, counting live bytes and their peak.
pub struct Counting;

// SAFETY: every call is forwarded unchanged to mimalloc; only counters are added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: same contract as the caller's.
        let p = unsafe { Inner.alloc(layout) };
        if !p.is_null() {
            count(layout.size() as isize);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { Inner.dealloc(ptr, layout) };
        count(-(layout.size() as isize));
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: same contract as the caller's.
        let p = unsafe { Inner.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            count(new_size as isize - layout.size() as isize);
        }
        p
    }
}

/// Sets the peak to the current level and returns that level in bytes (each thread's share
/// not yet added, at most [`FLUSH_BYTES`] per thread, is not in it).
pub fn reset_peak() -> usize {
    let now = CURRENT.load(Ordering::Relaxed).max(0);
    PEAK.store(now, Ordering::Relaxed);
    now as usize
}

/// Peak live heap bytes since the last reset (to within [`FLUSH_BYTES`] per thread).
pub fn peak() -> usize {
    PEAK.load(Ordering::Relaxed).max(0) as usize
}
