//! Paging advice for large buffers (Linux): huge pages for memory that many threads fill. A
//! page fault is a trip into the kernel, about 2 us each on the bench machine; a 640x480 film
//! is some 1,800 of them in 4 KiB pages. Advice only: the contents never depend on it, and a
//! refusal (another system, huge pages turned off) changes nothing. (Making a buffer's pages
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
