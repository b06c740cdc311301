//! Mitsuba's `bitmap` texture: an image file looked up bilinearly with repeat wrapping.
//! PNG/JPEG (8 or 16 bits) are sRGB-encoded and decoded to linear unless `raw`; EXR, HDR
//! and PFM are linear ([`super::image_file`] reads them all).
//!
//! Checked against Mitsuba 3.9.1 by evaluating `bitmap` textures of small generated images
//! (EXR, 8- and 16-bit PNG, JPEG) at chosen uv: row 0 of the image is at v = 0 (v points
//! down the image), texel centres sit at `((x + 0.5) / w, (y + 0.5) / h)`, bilinear
//! interpolation wraps across the edges (`repeat`), `nearest` picks the texel containing
//! uv, and 8-bit values decode with the exact sRGB curve (16-bit ones agree to 3e-4
//! relative: Mitsuba approximates the curve there).

use std::sync::Arc;

use raystage_core::{DVec2, DVec3, Rgb, Transform};
use serde::{Deserialize, Serialize};

pub use super::image_file::{BitmapImage, srgb_to_linear};
use super::{ColorTexture, TextureCache};

/// An image texture.
///
/// ```ron
/// reflectance: Bitmap((path: "textures/spot.png"))
/// reflectance: Bitmap((path: "data/roughness.png", raw: true, filter: Nearest,
///                     to_uv: [Scale((2, 2, 1))]))
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bitmap {
    /// Image file (PNG, JPEG, EXR, HDR or PFM), relative to the scene file.
    pub path: String,
    /// Use 8- and 16-bit values as they are (linear data) instead of decoding sRGB; no
    /// effect on the float formats.
    #[serde(default)]
    pub raw: bool,
    /// Lookup filter.
    #[serde(default)]
    pub filter: Filter,
    /// Transform of the texture coordinates (applied to `(u, v, 0)`).
    #[serde(default)]
    pub to_uv: Transform,
}

/// How a bitmap is sampled between texels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Filter {
    /// Bilinear between the four nearest texel centres (Mitsuba's default).
    #[default]
    Bilinear,
    /// The nearest texel.
    Nearest,
}

impl BitmapImage {
    /// The texel at column `x`, row `y`, both wrapped (repeat).
    #[inline]
    fn wrapped(&self, x: i64, y: i64) -> Rgb {
        let (w, h) = (i64::from(self.width), i64::from(self.height));
        let (x, y) = (x.rem_euclid(w), y.rem_euclid(h));
        let t = self.texels[(y * w + x) as usize];
        DVec3::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2]))
    }
}

/// A built bitmap texture.
#[derive(Debug)]
pub struct BitmapTexture {
    image: Arc<BitmapImage>,
    filter: Filter,
    to_uv: glam::DAffine3,
}

impl Bitmap {
    /// Checks what needs no file.
    pub fn validate(&self) -> Result<(), String> {
        if self.path.is_empty() {
            return Err("a bitmap needs a path".into());
        }
        self.to_uv.validate()
    }

    /// Decodes the image (once per file and `raw`, through `cache`).
    pub fn build(&self, cache: &mut TextureCache) -> Result<BitmapTexture, String> {
        let image = super::image_file::cached_image(cache, &self.path, self.raw)?;
        Ok(BitmapTexture::new(
            image,
            self.filter,
            self.to_uv.try_affine()?,
        ))
    }
}

impl BitmapTexture {
    /// A texture over a decoded image.
    #[must_use]
    pub fn new(image: Arc<BitmapImage>, filter: Filter, to_uv: glam::DAffine3) -> Self {
        Self {
            image,
            filter,
            to_uv,
        }
    }
}

impl ColorTexture for BitmapTexture {
    fn eval(&self, uv: DVec2) -> Rgb {
        let p = self.to_uv.transform_point3(DVec3::new(uv.x, uv.y, 0.0));
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Rgb::ZERO;
        }
        // Wrap first so that texel indices stay small whatever uv is.
        let (u, v) = (p.x - p.x.floor(), p.y - p.y.floor());
        let (w, h) = (f64::from(self.image.width), f64::from(self.image.height));
        // Texel centres sit at half-integers.
        let (x, y) = (u * w - 0.5, v * h - 0.5);
        match self.filter {
            Filter::Nearest => self
                .image
                .wrapped((x + 0.5).floor() as i64, (y + 0.5).floor() as i64),
            Filter::Bilinear => {
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = (x - x0, y - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let im = &self.image;
                let top = im.wrapped(x0, y0) * (1.0 - fx) + im.wrapped(x0 + 1, y0) * fx;
                let bottom = im.wrapped(x0, y0 + 1) * (1.0 - fx) + im.wrapped(x0 + 1, y0 + 1) * fx;
                top * (1.0 - fy) + bottom * fy
            }
        }
    }
}

#[cfg(test)]
#[path = "bitmap_tests.rs"]
mod tests;
