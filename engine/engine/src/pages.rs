//! Large per-pixel buffers (the film, the quantised image, the error estimate's sums):
//! [`PixelBuf`], zeroed memory that nothing writes before the render does, in whole huge
//! pages on Linux.
//!
//! Why: fresh memory is paid for page by page where it is first written. On the bench
//! machine (a virtual machine) a 4 KiB page fault costs 1.5-2.3 us, and a 2 MiB huge page
//! about 0.17 ms when the memory was recently in use: 512 times the memory for the price of
//! some 80 small faults. So a large buffer is its own mapping, 2 MiB aligned and rounded up
//! to whole huge pages, advised `MADV_HUGEPAGE` before anything touches it. The 640x480
//! film (24-byte colours) is then 4 faults instead of 3 huge pages and some 350 small ones
//! (the unaligned ends of an ordinary allocation), and the quantised image 1 instead of 450.
//! Fresh mappings are zero, so a buffer of zeros is not written (`vec![Rgb::ZERO; n]` was
//! 5 ms of serial faults), and its pages fault in on the threads that first write them. The
//! advice never changes the contents; a refusal (huge pages off) only brings the small
//! faults back. (Making a buffer's pages in one call, `MADV_POPULATE_WRITE`, measured no
//! cheaper than faulting them: the cost is in allocating and zeroing each page, not in the
//! trip.)

use std::ptr::NonNull;

use raystage_bvh::huge_pages::{HUGE_PAGE, HUGE_PAGES_AVAILABLE, map_huge, unmap_huge};

/// Buffers of at least this many bytes get a mapping of their own ([`PixelBuf::zeroed`]): a
/// huge page costs about as much as 80 small faults (320 KiB of them), so from 1 MiB on it
/// is cheaper, and it wastes at most half of what it maps.
const MAPPED_FROM: usize = 1 << 20;

/// Types for which all-zero bytes are a valid value (the value `Default` gives).
///
/// # Safety
/// Every bit of the type's representation must be allowed to be zero: plain numbers and
/// structures of them, no references, `NonZero`s or enums without a zero discriminant.
pub unsafe trait ZeroBits: Copy {}

// SAFETY: three `f64`s; zero bytes are `+0.0`.
unsafe impl ZeroBits for raystage_core::Rgb {}
// SAFETY: an integer.
unsafe impl ZeroBits for u16 {}
// SAFETY: zero bytes are `+0.0`.
unsafe impl ZeroBits for f64 {}

/// A fixed-length buffer of `T` for per-pixel data, used like a slice (it dereferences to
/// `[T]`). [`PixelBuf::zeroed`] makes large ones as their own huge-page mapping (see the
/// module); any vector converts into one (`From<Vec<T>>`, `collect`), so code that builds
/// pixels by other means needs no mapping.
pub struct PixelBuf<T: Copy> {
    ptr: NonNull<T>,
    len: usize,
    /// Where the memory came from, which says how to free it.
    backing: Backing,
}

#[derive(Clone, Copy)]
enum Backing {
    /// A `Vec<T>` of this capacity (`ptr`, `len` are its own).
    Vec { cap: usize },
    /// A [`map_huge`] mapping of this many bytes.
    Mapped { bytes: usize },
}

// SAFETY: `PixelBuf` owns its elements like a `Vec<T>`.
unsafe impl<T: Copy + Send> Send for PixelBuf<T> {}
// SAFETY: shared access only reads, like `&[T]`.
unsafe impl<T: Copy + Sync> Sync for PixelBuf<T> {}

impl<T: ZeroBits> PixelBuf<T> {
    /// `n` zero values, untouched: a buffer of at least 1 MiB is a huge-page mapping of its
    /// own on Linux, a smaller one (or any elsewhere) comes from `alloc_zeroed` (calloc,
    /// whose fresh pages are not written either).
    ///
    /// # Panics
    /// If `n` values overflow the address space.
    #[must_use]
    pub fn zeroed(n: usize) -> Self {
        let Ok(layout) = std::alloc::Layout::array::<T>(n) else {
            panic!("a buffer of {n} elements overflows the address space")
        };
        if HUGE_PAGES_AVAILABLE && layout.size() >= MAPPED_FROM {
            let bytes = layout.size().div_ceil(HUGE_PAGE) * HUGE_PAGE;
            // Every page advised, the partly used last one too: faulted whole, it is one
            // fault instead of up to 511.
            let p = map_huge(bytes, bytes);
            let ptr = NonNull::new(p.cast::<T>()).expect("map_huge returns a mapping");
            return Self {
                ptr,
                len: n,
                backing: Backing::Mapped { bytes },
            };
        }
        if layout.size() == 0 {
            return Vec::new().into();
        }
        // SAFETY: `layout` has a non-zero size; all-zero bytes are a valid `T` (`ZeroBits`);
        // the vector owns an allocation of exactly the layout it frees with (`n` of `T`).
        let v = unsafe {
            let p = std::alloc::alloc_zeroed(layout);
            if p.is_null() {
                std::alloc::handle_alloc_error(layout);
            }
            Vec::from_raw_parts(p.cast::<T>(), n, n)
        };
        v.into()
    }
}

impl<T: Copy> PixelBuf<T> {
    /// Whether the buffer is a huge-page mapping of its own (for tests).
    #[cfg(test)]
    pub(crate) fn is_mapped(&self) -> bool {
        matches!(self.backing, Backing::Mapped { .. })
    }
}

impl<T: Copy> From<Vec<T>> for PixelBuf<T> {
    fn from(v: Vec<T>) -> Self {
        let mut v = std::mem::ManuallyDrop::new(v);
        let (len, cap) = (v.len(), v.capacity());
        Self {
            ptr: NonNull::new(v.as_mut_ptr()).expect("a vector's pointer is never null"),
            len,
            backing: Backing::Vec { cap },
        }
    }
}

impl<T: Copy> Default for PixelBuf<T> {
    /// An empty buffer.
    fn default() -> Self {
        Vec::new().into()
    }
}

impl<T: Copy> FromIterator<T> for PixelBuf<T> {
    fn from_iter<I: IntoIterator<Item = T>>(iter: I) -> Self {
        iter.into_iter().collect::<Vec<T>>().into()
    }
}

impl<T: Copy> Drop for PixelBuf<T> {
    fn drop(&mut self) {
        match self.backing {
            // SAFETY: `ptr`, `len` and `cap` are the parts of the vector `from` took apart.
            Backing::Vec { cap } => unsafe {
                drop(Vec::from_raw_parts(self.ptr.as_ptr(), self.len, cap));
            },
            // SAFETY: made by `map_huge` with these bytes in `zeroed`; being dropped, the
            // buffer is used no more.
            Backing::Mapped { bytes } => unsafe { unmap_huge(self.ptr.as_ptr().cast(), bytes) },
        }
    }
}

impl<T: Copy> std::ops::Deref for PixelBuf<T> {
    type Target = [T];
    #[inline(always)]
    fn deref(&self) -> &[T] {
        // SAFETY: `ptr` is valid for `len` initialised elements (a vector's, or a mapping's
        // zeros, which are valid `T`s by `ZeroBits`).
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> std::ops::DerefMut for PixelBuf<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T] {
        // SAFETY: as in `deref`, and `&mut self` is unique.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> Clone for PixelBuf<T> {
    fn clone(&self) -> Self {
        self.to_vec().into()
    }
}

impl<T: Copy + PartialEq> PartialEq for PixelBuf<T> {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

impl<T: Copy + Eq> Eq for PixelBuf<T> {}

impl<T: Copy + std::fmt::Debug> std::fmt::Debug for PixelBuf<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        (**self).fmt(f)
    }
}

impl<'a, T: Copy> IntoIterator for &'a PixelBuf<T> {
    type Item = &'a T;
    type IntoIter = std::slice::Iter<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<'a, T: Copy> IntoIterator for &'a mut PixelBuf<T> {
    type Item = &'a mut T;
    type IntoIter = std::slice::IterMut<'a, T>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter_mut()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeroed_buffers_of_every_size_are_zero_writable_and_compare_by_contents() {
        // Empty, small (an ordinary allocation), just below and above the mapping's
        // threshold, and over several huge pages with a partly used last one.
        for n in [
            0usize,
            1,
            1000,
            MAPPED_FROM / 2 - 1,
            MAPPED_FROM / 2 + 3,
            1_234_567,
        ] {
            let mut b = PixelBuf::<u16>::zeroed(n);
            assert_eq!(b.len(), n);
            assert_eq!(b.is_mapped(), HUGE_PAGES_AVAILABLE && 2 * n >= MAPPED_FROM);
            assert!(b.iter().all(|&v| v == 0), "{n}");
            for (i, v) in (&mut b).into_iter().enumerate() {
                *v = i as u16;
            }
            let c = b.clone();
            assert_eq!(c, b);
            assert!(!c.is_mapped());
            if let Some(last) = b.last_mut() {
                *last = last.wrapping_add(1);
                assert_ne!(c, b);
            }
        }
    }

    #[test]
    fn vectors_and_iterators_convert_without_copying_their_meaning() {
        let v = vec![1u16, 2, 3];
        let b: PixelBuf<u16> = v.clone().into();
        assert_eq!(&b[..], &v[..]);
        let c: PixelBuf<u16> = v.iter().map(|x| x * 2).collect();
        assert_eq!(&c[..], &[2, 4, 6]);
        assert_eq!(format!("{c:?}"), "[2, 4, 6]");
        assert_eq!((&c).into_iter().count(), 3);
    }
}
