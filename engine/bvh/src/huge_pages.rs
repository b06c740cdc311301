//! Huge-page backed memory: fresh anonymous mappings, 2 MiB aligned, advised as
//! transparent huge pages before they are first written. Used by the BVH's arrays
//! ([`crate::buf`]) and by the engine's large per-pixel buffers. A mapping is zeroed memory
//! (the kernel's fresh pages), so a zero-filled buffer needs no writing.

use std::alloc::{Layout, handle_alloc_error};

/// One transparent huge page on x86-64 Linux.
pub const HUGE_PAGE: usize = 2 << 20;

/// Huge-page backed arrays exist on Linux only (`mmap` + `madvise(MADV_HUGEPAGE)`);
/// elsewhere every array is an ordinary allocation.
pub const HUGE_PAGES_AVAILABLE: bool = cfg!(target_os = "linux");

/// `bytes` (a multiple of [`HUGE_PAGE`]) of fresh, zeroed, 2 MiB aligned
/// anonymous memory, its first `advise` bytes marked `MADV_HUGEPAGE` before
/// anything touches them. The mapping is made one page larger and trimmed to
/// the aligned part. Call only where [`HUGE_PAGES_AVAILABLE`]; free with [`unmap_huge`].
#[cfg(target_os = "linux")]
#[must_use]
pub fn map_huge(bytes: usize, advise: usize) -> *mut u8 {
    debug_assert!(bytes > 0 && bytes.is_multiple_of(HUGE_PAGE) && advise <= bytes);
    let total = bytes + HUGE_PAGE;
    // SAFETY: an anonymous private mapping at an address the kernel picks
    // aliases no existing memory.
    let base = unsafe {
        libc::mmap(
            std::ptr::null_mut(),
            total,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        )
    };
    if base == libc::MAP_FAILED {
        handle_alloc_error(Layout::from_size_align(bytes, HUGE_PAGE).expect("layout"));
    }
    let base = base as usize;
    let start = base.next_multiple_of(HUGE_PAGE);
    // SAFETY: both ranges lie inside the mapping just made and nothing else
    // refers to them; madvise changes only the paging policy of our range.
    // Failures of either are harmless (a little unused address space; no
    // huge pages), so the results are ignored.
    unsafe {
        if start > base {
            libc::munmap(base as *mut libc::c_void, start - base);
        }
        let end = start + bytes;
        if base + total > end {
            libc::munmap(end as *mut libc::c_void, base + total - end);
        }
        if advise > 0 {
            libc::madvise(start as *mut libc::c_void, advise, libc::MADV_HUGEPAGE);
        }
    }
    start as *mut u8
}

/// Releases a [`map_huge`] mapping.
///
/// # Safety
/// `p` and `bytes` are a [`map_huge`] call's result and argument, and nothing uses the
/// memory any more.
#[cfg(target_os = "linux")]
pub unsafe fn unmap_huge(p: *mut u8, bytes: usize) {
    // SAFETY: `p..p + bytes` is a mapping made by `map_huge` that the caller
    // owns and no longer uses (the caller's contract).
    unsafe { libc::munmap(p.cast(), bytes) };
}

/// Not available: see [`HUGE_PAGES_AVAILABLE`].
#[cfg(not(target_os = "linux"))]
#[must_use]
pub fn map_huge(_bytes: usize, _advise: usize) -> *mut u8 {
    unreachable!("HUGE_PAGES_AVAILABLE is false")
}

/// Not available: see [`HUGE_PAGES_AVAILABLE`].
///
/// # Safety
/// Never callable (there is no mapping to release).
#[cfg(not(target_os = "linux"))]
pub unsafe fn unmap_huge(_p: *mut u8, _bytes: usize) {
    unreachable!("HUGE_PAGES_AVAILABLE is false")
}
