//! [`PageBuf`]: the one array type for large data that rays touch at random or that is written
//! once per frame: the mesh BVH's nodes and triangles, the film, the quantised image, the error
//! estimate's sums. On Linux a large one is a mapping of its own, 2 MiB aligned and rounded up
//! to whole 2 MiB pages, advised `MADV_HUGEPAGE` before anything touches it, so the kernel
//! backs it with transparent huge pages when it has them (THP `enabled` set to `madvise` or
//! `always`; otherwise it uses 4 KiB pages). Smaller arrays and other systems get ordinary
//! allocations. The contents never depend on any of it.
//!
//! Why, for the two uses:
//! - Random rays touch the whole BVH, so with 4 KiB pages they also walk the TLB
//!   (engine/bvh/BENCH_NOTES.md has the figures). A growing array ([`PageBuf::push`]) is
//!   mapped from one huge page on, and only the pages its capacity fills whole are advised:
//!   a partly used last page keeps 4 KiB pages, so no more memory is touched than is used.
//! - Fresh memory is paid for page by page where it is first written. On the bench machine (a
//!   virtual machine) a 4 KiB page fault costs 1.5-2.3 us, and a 2 MiB huge page about
//!   0.17 ms when the memory was recently in use: 512 times the memory for the price of some
//!   80 small faults. So [`PageBuf::zeroed`] maps a buffer from 1 MiB on and advises every
//!   page, the partly used last one too (one fault instead of up to 511): the 640x480 film
//!   (24-byte colours) is 4 faults instead of 3 huge pages and some 350 small ones, the
//!   quantised image 1 instead of 450. Fresh mappings are zero, so a buffer of zeros is not
//!   written (`vec![Rgb::ZERO; n]` was 5 ms of serial faults), and its pages fault in on the
//!   threads that first write them. (Making a buffer's pages in one call,
//!   `MADV_POPULATE_WRITE`, measured no cheaper than faulting them: the cost is in allocating
//!   and zeroing each page, not in the trip.)

use std::alloc::{Layout, handle_alloc_error};
use std::ptr::NonNull;

/// One transparent huge page on x86-64 Linux.
const HUGE_PAGE: usize = 2 << 20;

/// Huge-page mappings exist on Linux only (`mmap` + `madvise(MADV_HUGEPAGE)`).
const HUGE_PAGES_AVAILABLE: bool = cfg!(target_os = "linux");

/// [`PageBuf::zeroed`] maps buffers of at least this many bytes: a huge page costs about as
/// much as 80 small faults (320 KiB of them), so from 1 MiB on it is cheaper, and it wastes
/// at most half of what it maps.
const ZEROED_MAPPED_FROM: usize = 1 << 20;

/// Types for which all-zero bytes are a valid value (the value `Default` gives).
///
/// # Safety
/// Every bit of the type's representation must be allowed to be zero: plain numbers and
/// structures of them, no references, `NonZero`s or enums without a zero discriminant.
pub unsafe trait ZeroBits: Copy {}

// SAFETY: three `f64`s (`Rgb`); zero bytes are `+0.0`.
unsafe impl ZeroBits for glam::DVec3 {}
// SAFETY: an integer.
unsafe impl ZeroBits for u16 {}
// SAFETY: zero bytes are `+0.0`.
unsafe impl ZeroBits for f64 {}

/// An array of `Copy` values used like a slice (it dereferences to `[T]`), whose large
/// instances are huge-page mappings of their own (module docs). Make one with
/// [`PageBuf::zeroed`] (fixed length, untouched zeros), [`PageBuf::with_capacity`] and
/// [`PageBuf::push`] (growing), or from any vector (`From<Vec<T>>`, `collect`), which keeps
/// the vector's memory.
pub struct PageBuf<T: Copy> {
    ptr: NonNull<T>,
    len: usize,
    cap: usize,
    /// Bytes of the [`map_huge`] mapping at `ptr`; 0 when the memory is a `Vec<T>`'s of
    /// capacity `cap`.
    mapped: usize,
}

// SAFETY: `PageBuf` owns its elements like a `Vec<T>`.
unsafe impl<T: Copy + Send> Send for PageBuf<T> {}
// SAFETY: shared access only reads, like `&[T]`.
unsafe impl<T: Copy + Sync> Sync for PageBuf<T> {}

impl<T: ZeroBits> PageBuf<T> {
    /// `n` zero values, untouched: at least 1 MiB of them is a huge-page mapping of its own
    /// on Linux, every page advised; less (or any elsewhere) comes from `alloc_zeroed`
    /// (calloc, whose fresh pages are not written either).
    ///
    /// # Panics
    /// If `n` values overflow the address space.
    #[must_use]
    pub fn zeroed(n: usize) -> Self {
        let Ok(layout) = Layout::array::<T>(n) else {
            panic!("a buffer of {n} elements overflows the address space")
        };
        if HUGE_PAGES_AVAILABLE && layout.size() >= ZEROED_MAPPED_FROM {
            let bytes = layout.size().div_ceil(HUGE_PAGE) * HUGE_PAGE;
            let mut b = Self::mapping(bytes, bytes);
            b.len = n;
            return b;
        }
        if layout.size() == 0 {
            return Vec::new().into();
        }
        // SAFETY: `layout` has a non-zero size; all-zero bytes are a valid `T` (`ZeroBits`);
        // the vector owns an allocation of exactly the layout it frees with (`n` of `T`).
        let v = unsafe {
            let p = std::alloc::alloc_zeroed(layout);
            if p.is_null() {
                handle_alloc_error(layout);
            }
            Vec::from_raw_parts(p.cast::<T>(), n, n)
        };
        v.into()
    }
}

impl<T: Copy> PageBuf<T> {
    /// An empty array with room for `cap` elements; from one huge page on, a mapping (module
    /// docs).
    #[must_use]
    pub fn with_capacity(cap: usize) -> Self {
        let mut b = Self::from(Vec::new());
        b.grow_to(cap);
        b
    }

    /// Appends one element, growing the array (by doubling) when it is full.
    #[inline]
    pub fn push(&mut self, x: T) {
        if self.len == self.cap {
            self.grow_to(self.len + 1);
        }
        // SAFETY: `len < cap` after the growth above.
        unsafe { self.ptr.as_ptr().add(self.len).write(x) };
        self.len += 1;
    }

    /// Whether the memory is a huge-page mapping of its own (module docs).
    #[must_use]
    pub fn is_mapped(&self) -> bool {
        self.mapped != 0
    }

    /// `bytes` of fresh mapping (a multiple of [`HUGE_PAGE`]), its first `advise` advised;
    /// no elements yet.
    fn mapping(bytes: usize, advise: usize) -> Self {
        let p = map_huge(bytes, advise);
        Self {
            ptr: NonNull::new(p.cast::<T>()).expect("map_huge returns a mapping"),
            len: 0,
            cap: bytes / size_of::<T>(),
            mapped: bytes,
        }
    }

    /// Room for at least `want` elements: at least double the capacity, at least 4.
    fn grow_to(&mut self, want: usize) {
        if want <= self.cap {
            return;
        }
        let want = want.max(self.cap.saturating_mul(2)).max(4);
        let bytes = want
            .checked_mul(size_of::<T>())
            .expect("array size overflows");
        let mut new = if HUGE_PAGES_AVAILABLE && bytes >= HUGE_PAGE {
            // Huge pages only for the pages that `want` elements fill whole: a partly used
            // last page would be zeroed and kept whole.
            Self::mapping(
                bytes.div_ceil(HUGE_PAGE) * HUGE_PAGE,
                bytes / HUGE_PAGE * HUGE_PAGE,
            )
        } else {
            Self::from(Vec::with_capacity(want))
        };
        // SAFETY: the old memory holds `len` initialised elements and the new one has room
        // for them (`want > cap >= len`); the two allocations do not overlap.
        unsafe { std::ptr::copy_nonoverlapping(self.ptr.as_ptr(), new.ptr.as_ptr(), self.len) };
        new.len = self.len;
        // The old memory is freed as `new`'s previous value drops.
        std::mem::swap(self, &mut new);
    }
}

impl<T: Copy> From<Vec<T>> for PageBuf<T> {
    fn from(v: Vec<T>) -> Self {
        let mut v = std::mem::ManuallyDrop::new(v);
        Self {
            ptr: NonNull::new(v.as_mut_ptr()).expect("a vector's pointer is never null"),
            len: v.len(),
            cap: v.capacity(),
            mapped: 0,
        }
    }
}

impl<T: Copy> Default for PageBuf<T> {
    /// An empty array.
    fn default() -> Self {
        Vec::new().into()
    }
}

impl<T: Copy> FromIterator<T> for PageBuf<T> {
    fn from_iter<I: IntoIterator<Item = T>>(iter: I) -> Self {
        iter.into_iter().collect::<Vec<T>>().into()
    }
}

impl<T: Copy> Drop for PageBuf<T> {
    fn drop(&mut self) {
        if self.mapped != 0 {
            // SAFETY: made by `map_huge` with these bytes (`mapping`); being dropped, the
            // array is used no more.
            unsafe { unmap_huge(self.ptr.as_ptr().cast(), self.mapped) };
        } else {
            // SAFETY: `ptr` and `cap` are the parts of a vector (`From<Vec<T>>`); `T: Copy`
            // needs no drop, so the length handed back does not matter.
            unsafe { drop(Vec::from_raw_parts(self.ptr.as_ptr(), 0, self.cap)) };
        }
    }
}

impl<T: Copy> std::ops::Deref for PageBuf<T> {
    type Target = [T];
    #[inline(always)]
    fn deref(&self) -> &[T] {
        // SAFETY: `ptr` is valid for `len` initialised elements (a vector's, a mapping's
        // pushed ones, or a mapping's zeros, which are valid `T`s by `ZeroBits`).
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> std::ops::DerefMut for PageBuf<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T] {
        // SAFETY: as in `deref`, and `&mut self` is unique.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> Clone for PageBuf<T> {
    /// A copy with the capacity of the length (so mapped from one huge page on, as
    /// [`PageBuf::with_capacity`]).
    fn clone(&self) -> Self {
        let mut b = Self::with_capacity(self.len);
        // SAFETY: `b` has room for `len` elements; the buffers are distinct.
        unsafe { std::ptr::copy_nonoverlapping(self.ptr.as_ptr(), b.ptr.as_ptr(), self.len) };
        b.len = self.len;
        b
    }
}

impl<T: Copy + PartialEq> PartialEq for PageBuf<T> {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

impl<T: Copy + Eq> Eq for PageBuf<T> {}

impl<T: Copy + std::fmt::Debug> std::fmt::Debug for PageBuf<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        (**self).fmt(f)
    }
}

impl<'a, T: Copy> IntoIterator for &'a PageBuf<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<'a, T: Copy> IntoIterator for &'a mut PageBuf<T> {
    type Item = &'a mut T;
    type IntoIter = std::slice::IterMut<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter_mut()
    }
}

/// `bytes` (a multiple of [`HUGE_PAGE`]) of fresh, zeroed, 2 MiB aligned anonymous memory,
/// its first `advise` bytes marked `MADV_HUGEPAGE` before anything touches them. The mapping
/// is made one page larger and trimmed to the aligned part. Free with [`unmap_huge`].
#[cfg(target_os = "linux")]
fn map_huge(bytes: usize, advise: usize) -> *mut u8 {
    debug_assert!(bytes > 0 && bytes.is_multiple_of(HUGE_PAGE) && advise <= bytes);
    let total = bytes + HUGE_PAGE;
    // SAFETY: an anonymous private mapping at an address the kernel picks aliases no
    // existing memory.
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
    // SAFETY: both ranges lie inside the mapping just made and nothing else refers to them;
    // madvise changes only the paging policy of our range. Failures of either are harmless
    // (a little unused address space; no huge pages), so the results are ignored.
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
unsafe fn unmap_huge(p: *mut u8, bytes: usize) {
    // SAFETY: `p..p + bytes` is a mapping made by `map_huge` that the caller owns and no
    // longer uses (the caller's contract).
    unsafe { libc::munmap(p.cast(), bytes) };
}

/// Not available: see [`HUGE_PAGES_AVAILABLE`].
#[cfg(not(target_os = "linux"))]
fn map_huge(_bytes: usize, _advise: usize) -> *mut u8 {
    unreachable!("HUGE_PAGES_AVAILABLE is false")
}

/// Not available: see [`HUGE_PAGES_AVAILABLE`].
///
/// # Safety
/// Never callable (there is no mapping to release).
#[cfg(not(target_os = "linux"))]
unsafe fn unmap_huge(_p: *mut u8, _bytes: usize) {
    unreachable!("HUGE_PAGES_AVAILABLE is false")
}

#[cfg(test)]
#[path = "pages/tests.rs"]
mod tests;
