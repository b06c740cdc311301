//! Colours that vary over a surface: a constant, a bitmap or a checkerboard (Mitsuba's
//! `rgb`, `bitmap` and `checkerboard`), looked up by texture coordinates.

pub mod bitmap;
pub mod checkerboard;
pub mod image_file;

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use raystage_core::{DVec2, Rgb};
use raystage_engine::SceneSource;
use serde::{Deserialize, Serialize};

pub use bitmap::{Bitmap, BitmapImage};
pub use checkerboard::Checkerboard;

/// A colour parameter of a BSDF or emitter: a constant or a texture.
///
/// ```ron
/// reflectance: Rgb((0.8, 0.2, 0.2))
/// reflectance: Bitmap((path: "textures/wood.png"))
/// reflectance: Checkerboard((color0: (0.4, 0.4, 0.4), color1: (0.2, 0.2, 0.2),
///                            to_uv: [Scale((8, 8, 1))]))
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Spectrum {
    /// A constant linear RGB value.
    Rgb(Rgb),
    /// An image.
    Bitmap(Bitmap),
    /// Two colours in a checkerboard over `uv`.
    Checkerboard(Checkerboard),
}

impl Spectrum {
    /// What [`Spectrum::validate`] checks, and the texture ready for lookups.
    pub fn build(&self, cache: &mut TextureCache) -> Result<ColorSource, String> {
        match self {
            Self::Rgb(c) => Ok(ColorSource::Constant(*c)),
            Self::Bitmap(b) => Ok(ColorSource::Texture(Arc::new(b.build(cache)?))),
            Self::Checkerboard(c) => Ok(ColorSource::Texture(Arc::new(c.build()?))),
        }
    }

    /// Checks the values that need no file: finite, non-negative colours; `max` (if any)
    /// bounds each channel of constants (a reflectance above 1 creates energy).
    pub fn validate(&self, max: Option<f64>) -> Result<(), String> {
        let check = |c: Rgb| -> Result<(), String> {
            if !c.is_finite() || c.min_element() < 0.0 {
                return Err(format!("a colour must be finite and >= 0, got {c}"));
            }
            if let Some(m) = max
                && c.max_element() > m
            {
                return Err(format!("a reflectance must be <= {m} per channel, got {c}"));
            }
            Ok(())
        };
        match self {
            Self::Rgb(c) => check(*c),
            Self::Bitmap(b) => b.validate(),
            Self::Checkerboard(c) => {
                check(c.color0)?;
                check(c.color1)?;
                c.to_uv.validate()
            }
        }
    }
}

/// A texture's lookup.
pub trait ColorTexture: Send + Sync + std::fmt::Debug {
    /// The colour at texture coordinates `uv` (Mitsuba's convention: v down).
    fn eval(&self, uv: DVec2) -> Rgb;
}

/// A built colour parameter: constants skip the lookup.
#[derive(Clone, Debug)]
pub enum ColorSource {
    /// Everywhere the same.
    Constant(Rgb),
    /// Looked up per hit.
    Texture(Arc<dyn ColorTexture>),
}

impl ColorSource {
    /// The colour at `uv`.
    #[inline]
    #[must_use]
    pub fn eval(&self, uv: DVec2) -> Rgb {
        match self {
            Self::Constant(c) => *c,
            Self::Texture(t) => t.eval(uv),
        }
    }
}

/// Decoded images by resolved path, so that materials sharing a file decode it once; paths
/// resolve against the scene's directory.
#[derive(Default)]
pub struct TextureCache {
    /// Where the scene file is.
    pub source: SceneSource,
    /// Images decoded so far (key: the resolved path and whether it is raw (linear) data).
    pub images: HashMap<(PathBuf, bool), Arc<BitmapImage>>,
}

impl TextureCache {
    /// A cache resolving paths against `source`.
    #[must_use]
    pub fn new(source: SceneSource) -> Self {
        Self {
            source,
            images: HashMap::new(),
        }
    }

    /// Resolves `name`, or says where it looked.
    pub fn resolve(&self, name: &str) -> Result<PathBuf, String> {
        self.source.resolve(name).map_err(|tried| {
            let list: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
            format!("`{name}` not found; tried {}", list.join(", then "))
        })
    }
}
