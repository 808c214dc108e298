//! The fuzz targets' bodies ([`bodies`], shared with the workspace's regression test
//! `tests/fuzz_regressions.rs`) and [`Capped`], the allocator every target installs.

use std::alloc::{GlobalAlloc, Layout, System};

#[path = "bodies.rs"]
mod bodies;
pub use bodies::*;

/// The largest single allocation a target may make. The stable (`-s none`) build has no
/// sanitizer to enforce libFuzzer's `-malloc_limit_mb`; this stands in for it, so a length
/// from the input that sizes an allocation shows up as a crash, not as a slow run.
pub const ALLOC_LIMIT: usize = 256 << 20;

/// The system allocator, aborting on any single request over [`ALLOC_LIMIT`].
#[derive(Debug)]
pub struct Capped;

fn over_limit(size: usize) -> ! {
    eprintln!("kairos-fuzz: allocation of {size} bytes exceeds the {ALLOC_LIMIT}-byte limit");
    std::process::abort()
}

// SAFETY: every call is forwarded unchanged to `System`, which upholds GlobalAlloc's contract;
// the only addition is an abort before an oversized request.
unsafe impl GlobalAlloc for Capped {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > ALLOC_LIMIT {
            over_limit(layout.size());
        }
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if layout.size() > ALLOC_LIMIT {
            over_limit(layout.size());
        }
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > ALLOC_LIMIT {
            over_limit(new_size);
        }
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
