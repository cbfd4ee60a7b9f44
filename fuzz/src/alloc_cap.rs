//! The memory cap of every fuzz target: a finding is any input that makes penumbra hold more
//! than [`CAP`] bytes at once (issue 26: no allocation over 2 GiB). AFL++'s own `-m` limits
//! address space, which a Rust program with threads reserves far beyond what it touches; this
//! counts the bytes actually asked for and aborts, so AFL++ records the input as a crash.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

pub const CAP: usize = 2 << 30;

pub struct CappedAllocator;

static LIVE: AtomicUsize = AtomicUsize::new(0);

fn charge(size: usize) {
    let live = LIVE.fetch_add(size, Ordering::Relaxed) + size;
    if live > CAP {
        // A static message (formatting would allocate); stderr is unbuffered, and a failed
        // write changes nothing about the abort that follows.
        use std::io::Write;
        let _ = std::io::stderr().write_all(b"penumbra-fuzz: the input made penumbra hold more than 2 GiB at once\n");
        std::process::abort();
    }
}

// SAFETY: every call is forwarded to the system allocator unchanged; only the count is added.
unsafe impl GlobalAlloc for CappedAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        charge(layout.size());
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        charge(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > layout.size() {
            charge(new_size - layout.size());
        } else {
            LIVE.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
