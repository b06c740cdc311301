//! A growable array of `Copy` records for the BVH's node and leaf arrays that
//! asks Linux for transparent huge pages once it is large (random rays touch
//! the whole structure, so with 4 KiB pages they also walk the TLB;
//! BENCH_NOTES.md has the figures).
//!
//! On x86-64 Linux, arrays of at least one huge page (2 MiB) are mapped
//! directly (`mmap`), 2 MiB aligned, their size rounded up to whole 2 MiB
//! pages; the pages that the requested capacity fills whole are marked
//! `madvise(MADV_HUGEPAGE)` before they are first written, so the kernel backs
//! them with huge pages when it has them (THP `enabled` set to `madvise` or
//! `always`; otherwise it uses 4 KiB pages). The partly filled last page keeps
//! 4 KiB pages, so no more memory is touched than is used. Smaller arrays and
//! other systems get ordinary allocations. The contents and the results never
//! depend on any of it.

use std::alloc::{Layout, alloc, dealloc, handle_alloc_error};
use std::ptr::NonNull;

use crate::huge_pages::{HUGE_PAGE, HUGE_PAGES_AVAILABLE, map_huge, unmap_huge};

/// The array. Only what the BVH needs: push, slice access, clone.
pub(crate) struct Buf<T: Copy> {
    ptr: NonNull<T>,
    len: usize,
    cap: usize,
}

// SAFETY: `Buf` owns its elements like a `Vec<T>`.
unsafe impl<T: Copy + Send> Send for Buf<T> {}
// SAFETY: shared access only reads, like `&[T]`.
unsafe impl<T: Copy + Sync> Sync for Buf<T> {}

impl<T: Copy> Buf<T> {
    /// An empty array with room for `cap` elements.
    pub(crate) fn with_capacity(cap: usize) -> Self {
        let mut b = Buf {
            ptr: NonNull::dangling(),
            len: 0,
            cap: 0,
        };
        b.grow_to(cap);
        b
    }

    /// Bytes reserved for `cap` elements and whether they are huge-page backed.
    fn bytes(cap: usize) -> (usize, bool) {
        let bytes = cap
            .checked_mul(size_of::<T>())
            .expect("BVH array size overflows");
        if HUGE_PAGES_AVAILABLE && bytes >= HUGE_PAGE {
            (bytes.div_ceil(HUGE_PAGE) * HUGE_PAGE, true)
        } else {
            (bytes, false)
        }
    }

    fn grow_to(&mut self, want: usize) {
        assert!(size_of::<T>() > 0, "zero-sized BVH records");
        if want <= self.cap {
            return;
        }
        let want = want.max(self.cap * 2).max(4);
        let (bytes, huge) = Self::bytes(want);
        let p = if huge {
            // Huge pages only for the pages that `want` elements fill whole: a
            // partly used last page would be zeroed and kept whole.
            let full = want * size_of::<T>() / HUGE_PAGE * HUGE_PAGE;
            map_huge(bytes, full)
        } else {
            let layout = Layout::from_size_align(bytes, align_of::<T>()).expect("BVH array layout");
            // SAFETY: `layout` has a non-zero size (at least 4 elements).
            let p = unsafe { alloc(layout) };
            if p.is_null() {
                handle_alloc_error(layout)
            }
            p
        };
        let p = NonNull::new(p.cast::<T>()).expect("non-null allocation");
        // SAFETY: the old buffer holds `len` initialised elements and the new
        // one has room for them; the two allocations do not overlap.
        unsafe { std::ptr::copy_nonoverlapping(self.ptr.as_ptr(), p.as_ptr(), self.len) };
        self.free();
        self.ptr = p;
        self.cap = bytes / size_of::<T>();
    }

    fn free(&mut self) {
        if self.cap == 0 {
            return;
        }
        // `bytes(cap)` reproduces the allocation: `cap` was derived from it.
        let (bytes, huge) = Self::bytes(self.cap);
        if huge {
            // SAFETY: made by `map_huge` with these bytes; the buffer is being replaced or
            // dropped, so nothing uses it any more.
            unsafe { unmap_huge(self.ptr.as_ptr().cast(), bytes) };
        } else {
            let layout = Layout::from_size_align(bytes, align_of::<T>()).expect("BVH array layout");
            // SAFETY: allocated in `grow_to` with this layout.
            unsafe { dealloc(self.ptr.as_ptr().cast(), layout) };
        }
    }

    /// Appends one element.
    #[inline]
    pub(crate) fn push(&mut self, x: T) {
        if self.len == self.cap {
            self.grow_to(self.len + 1);
        }
        // SAFETY: `len < cap` after the growth above.
        unsafe { self.ptr.as_ptr().add(self.len).write(x) };
        self.len += 1;
    }
}

impl<T: Copy> std::ops::Deref for Buf<T> {
    type Target = [T];
    #[inline(always)]
    fn deref(&self) -> &[T] {
        // SAFETY: `ptr` is valid for `len` initialised elements (dangling and
        // aligned when `len` is 0).
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> std::ops::DerefMut for Buf<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T] {
        // SAFETY: as in `deref`, and `&mut self` is unique.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> Drop for Buf<T> {
    fn drop(&mut self) {
        self.free();
    }
}

impl<T: Copy> Clone for Buf<T> {
    fn clone(&self) -> Self {
        let mut b = Buf::with_capacity(self.len);
        // SAFETY: `b` has room for `len` elements; the buffers are distinct.
        unsafe { std::ptr::copy_nonoverlapping(self.ptr.as_ptr(), b.ptr.as_ptr(), self.len) };
        b.len = self.len;
        b
    }
}

impl<T: Copy + std::fmt::Debug> std::fmt::Debug for Buf<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_grow_clone() {
        let mut b = Buf::<u64>::with_capacity(3);
        for i in 0..300_000u64 {
            b.push(i * 7);
        }
        assert_eq!(b.len(), 300_000);
        assert!(b.iter().enumerate().all(|(i, &x)| x == i as u64 * 7));
        let c = b.clone();
        assert_eq!(&c[..], &b[..]);
        b[5] = 1;
        assert_eq!(b[5], 1);
        assert_eq!(c[5], 35);
        let e = Buf::<u32>::with_capacity(0);
        assert!(e.is_empty());
        let _ = e.clone();
    }
}
