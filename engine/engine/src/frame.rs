//! Per-frame context and per-tile buffers for tile stages.

use raystage_core::{Ray, RenderSettings, Rgb};

use crate::{Counters, Resources, SceneHit};

/// Tile width in pixels.
pub const TILE_WIDTH: u32 = 16;
/// Tile height in pixels (also the height of the bands that threads take).
pub const TILE_HEIGHT: u32 = 8;

/// What every tile stage sees: settings and what world stages wrote. Read-only, shared by all
/// threads.
pub struct FrameContext<'a> {
    /// Render settings.
    pub settings: &'a RenderSettings,
    /// Resources written by Extract and Accelerate stages.
    pub resources: &'a Resources,
    /// Samples per pixel.
    pub spp: u32,
}

/// A rectangle of the image and its buffers. Sample `s` of the tile's pixel `i` (row-major
/// inside the tile) lives at index `i * spp + s`.
pub struct Tile {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Image width (for global pixel indices).
    pub image_width: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Camera rays, one per sample (Generate).
    pub rays: Vec<Ray>,
    /// Closest hit of each camera ray (Cast).
    pub hits: Vec<Option<SceneHit>>,
    /// Colour of each sample (Shade); non-finite samples are marked in `valid`.
    pub samples: Vec<Rgb>,
    /// Whether each sample's colour is finite.
    pub valid: Vec<bool>,
    /// Pixel colours (Resolve).
    pub pixels: Vec<Rgb>,
    /// Work counters.
    pub counters: Counters,
}

impl Tile {
    /// An empty tile for an image of the given width.
    #[must_use]
    pub fn new(image_width: u32, spp: u32) -> Self {
        Self {
            x0: 0,
            y0: 0,
            width: 0,
            height: 0,
            image_width,
            spp,
            rays: Vec::new(),
            hits: Vec::new(),
            samples: Vec::new(),
            valid: Vec::new(),
            pixels: Vec::new(),
            counters: Counters::default(),
        }
    }

    /// Moves the tile to a new rectangle, keeping buffer capacity.
    pub fn reset(&mut self, x0: u32, y0: u32, width: u32, height: u32) {
        self.x0 = x0;
        self.y0 = y0;
        self.width = width;
        self.height = height;
        self.rays.clear();
        self.hits.clear();
        self.samples.clear();
        self.valid.clear();
        self.pixels.clear();
    }

    /// Number of pixels.
    #[must_use]
    pub fn pixel_count(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// Image coordinates of the tile's pixel `i`.
    #[inline]
    #[must_use]
    pub fn pixel_xy(&self, i: usize) -> (u32, u32) {
        let w = self.width as usize;
        (self.x0 + (i % w) as u32, self.y0 + (i / w) as u32)
    }

    /// Row-major index in the whole image of the tile's pixel `i` (keys random streams).
    #[inline]
    #[must_use]
    pub fn global_pixel(&self, i: usize) -> u64 {
        let (x, y) = self.pixel_xy(i);
        u64::from(y) * u64::from(self.image_width) + u64::from(x)
    }
}
