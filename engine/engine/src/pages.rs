//! Large per-pixel buffers: allocated zeroed and untouched, so that their pages fault in where
//! the tile loop first writes them, on every thread, rather than all at once on one; and on
//! Linux advised as huge pages. A page fault is a trip into the kernel, about 2 us each on
//! the bench machine; a 640x480 film is some 1,800 of them in 4 KiB pages. The advice never
//! changes the contents, and a refusal (another system, huge pages turned off) changes
//! nothing. (Making a buffer's pages
//! in one call, `MADV_POPULATE_WRITE`, measured no cheaper than faulting them: the cost is
//! in allocating and zeroing each page, not in the trip.)

/// Asks for the whole 2 MiB pages inside `len` bytes at `p` to be backed by transparent huge
/// pages, before they are first written (the kernel then faults each in whole).
pub(crate) fn advise_huge_pages(p: *mut u8, len: usize) {
    #[cfg(target_os = "linux")]
    {
        const HUGE_PAGE: usize = 2 << 20;
        let start = (p as usize).next_multiple_of(HUGE_PAGE);
        let end = (p as usize + len) / HUGE_PAGE * HUGE_PAGE;
        if end > start {
            // SAFETY: the range lies inside an allocation of the caller's that nothing else
            // refers to yet; madvise changes only how its pages are made.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (p, len);
}

/// Types for which all-zero bytes are a valid value (the value `Default` gives).
///
/// # Safety
/// Every bit of the type's representation must be allowed to be zero: plain numbers and
/// structures of them, no references, `NonZero`s or enums without a zero discriminant.
pub(crate) unsafe trait ZeroBits: Sized {}

// SAFETY: three `f64`s; zero bytes are `+0.0`.
unsafe impl ZeroBits for raystage_core::Rgb {}

/// `n` zero values from `alloc_zeroed` (calloc: fresh pages are not written), their whole
/// huge pages advised ([`advise_huge_pages`]).
pub(crate) fn zeroed_vec<T: ZeroBits>(n: usize) -> Vec<T> {
    let Ok(layout) = std::alloc::Layout::array::<T>(n) else {
        panic!("a buffer of {n} elements overflows the address space")
    };
    if layout.size() == 0 {
        return Vec::new();
    }
    // SAFETY: `layout` has a non-zero size; all-zero bytes are a valid `T` (`ZeroBits`); the
    // vector owns an allocation of exactly the layout it frees with (`n` elements of `T`).
    unsafe {
        let p = std::alloc::alloc_zeroed(layout);
        if p.is_null() {
            std::alloc::handle_alloc_error(layout);
        }
        advise_huge_pages(p, layout.size());
        Vec::from_raw_parts(p.cast::<T>(), n, n)
    }
}
