//! The floating-point image that the tile loop fills.

use raystage_core::Rgb;

/// Linear, unclamped pixel colours in raster order (row 0 at the top).
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` colours.
    pub pixels: crate::PixelBuf<Rgb>,
}

impl Film {
    /// A black film, in zeroed memory that nothing has written ([`crate::PixelBuf::zeroed`]):
    /// its pages fault in where the tile loop first writes them, on every thread, instead
    /// of all here on one (`vec![Rgb::ZERO; n]` writes every byte: 5 ms of serial page
    /// faults for 640x480 on the bench machine).
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            pixels: crate::PixelBuf::zeroed(width as usize * height as usize),
        }
    }

    /// The colour at (`x`, `y`).
    #[must_use]
    pub fn get(&self, x: u32, y: u32) -> Rgb {
        self.pixels[y as usize * self.width as usize + x as usize]
    }
}

/// Image size of the current run, `(width, height)`: present in resources during every run,
/// for dumps that need it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageSize(pub u32, pub u32);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn new_films_are_black_whatever_their_size() {
        // Empty, small (an ordinary allocation), and large enough for whole huge pages.
        for (w, h) in [(0, 0), (0, 7), (3, 2), (1024, 1024)] {
            let mut film = Film::new(w, h);
            assert_eq!(film.pixels.len(), w as usize * h as usize);
            assert!(film.pixels.iter().all(|p| *p == Rgb::ZERO), "{w}x{h}");
            // Writable everywhere, and a clone equal (the allocation is an ordinary one).
            for (i, p) in film.pixels.iter_mut().enumerate() {
                *p = Rgb::splat(i as f64);
            }
            let copy = film.clone();
            assert_eq!(copy, film);
            if let Some(last) = film.pixels.last() {
                assert_eq!(last.x, (w * h - 1) as f64);
            }
        }
    }
}
