//! Mitsuba's `bitmap` texture: an image file looked up bilinearly with repeat wrapping;
//! 8-bit images are sRGB-encoded and decoded to linear (unless `raw`).

use std::path::Path;
use std::sync::Arc;

use raystage_core::{DVec2, DVec3, Rgb, Transform};
use serde::{Deserialize, Serialize};

use super::{ColorTexture, TextureCache};

/// An image texture.
///
/// ```ron
/// Bitmap(path: "textures/spot.png")
/// Bitmap(path: "data/roughness.png", raw: true, filter: Nearest, to_uv: [Scale((2, 2, 1))])
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bitmap {
    /// Image file (PNG or JPEG), relative to the scene file.
    pub path: String,
    /// Use 8-bit values as they are (linear data) instead of decoding sRGB.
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

/// Decoded linear RGB texels, row 0 at the top.
#[derive(Debug)]
pub struct BitmapImage {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major linear RGB.
    pub texels: Vec<[f32; 3]>,
}

/// sRGB transfer function to linear.
#[must_use]
pub fn srgb_to_linear(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

impl BitmapImage {
    /// Decodes an image file; 8- and 16-bit values are sRGB-decoded unless `raw`.
    pub fn load(path: &Path, raw: bool) -> Result<Self, String> {
        let img = image::ImageReader::open(path)
            .and_then(|r| r.with_guessed_format())
            .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?
            .decode()
            .map_err(|e| format!("cannot decode `{}`: {e}", path.display()))?
            .to_rgb32f();
        let (width, height) = img.dimensions();
        let decode = |v: f32| {
            if raw {
                v
            } else {
                srgb_to_linear(f64::from(v)) as f32
            }
        };
        let texels = img
            .pixels()
            .map(|p| [decode(p[0]), decode(p[1]), decode(p[2])])
            .collect();
        Ok(Self {
            width,
            height,
            texels,
        })
    }

    fn texel(&self, x: i64, y: i64) -> Rgb {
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
        let path = cache.resolve(&self.path)?;
        let key = (path.canonicalize().unwrap_or(path.clone()), self.raw);
        let image = match cache.images.get(&key) {
            Some(i) => Arc::clone(i),
            None => {
                let i = Arc::new(BitmapImage::load(&path, self.raw)?);
                cache.images.insert(key, Arc::clone(&i));
                i
            }
        };
        Ok(BitmapTexture {
            image,
            filter: self.filter,
            to_uv: self.to_uv.try_affine()?,
        })
    }
}

impl ColorTexture for BitmapTexture {
    fn eval(&self, uv: DVec2) -> Rgb {
        let p = self.to_uv.transform_point3(DVec3::new(uv.x, uv.y, 0.0));
        let (w, h) = (f64::from(self.image.width), f64::from(self.image.height));
        // Texel centres sit at half-integers.
        let (x, y) = (p.x * w - 0.5, p.y * h - 0.5);
        if !(x.is_finite() && y.is_finite()) {
            return Rgb::ZERO;
        }
        match self.filter {
            Filter::Nearest => self
                .image
                .texel((x + 0.5).floor() as i64, (y + 0.5).floor() as i64),
            Filter::Bilinear => {
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = (x - x0, y - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let top = self.image.texel(x0, y0) * (1.0 - fx) + self.image.texel(x0 + 1, y0) * fx;
                let bottom = self.image.texel(x0, y0 + 1) * (1.0 - fx)
                    + self.image.texel(x0 + 1, y0 + 1) * fx;
                top * (1.0 - fy) + bottom * fy
            }
        }
    }
}
