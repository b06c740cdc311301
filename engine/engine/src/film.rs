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
    pub pixels: Vec<Rgb>,
}

impl Film {
    /// A black film.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            pixels: vec![Rgb::ZERO; width as usize * height as usize],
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
