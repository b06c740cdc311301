//! Per-frame context and per-tile buffers for tile stages.

use raystage_core::{BundleHits, LANES, Ray, RayBundle, RenderSettings, Rgb, SampleSet};
use raystage_pipeline::{Buffers, ItemBuffer, SharedResources};

use crate::{Counters, SceneHit};

/// Tile width in pixels.
pub const TILE_WIDTH: u32 = 16;
/// Tile height in pixels (also the height of the bands that threads take).
pub const TILE_HEIGHT: u32 = 8;

/// What every tile stage sees: settings and what world stages wrote. Read-only, shared by all
/// threads.
pub struct FrameContext<'a> {
    /// Render settings.
    pub settings: &'a RenderSettings,
    /// Resources written by Extract and Accelerate stages, as far as the stage declares them.
    pub resources: SharedResources<'a>,
    /// Samples per pixel.
    pub spp: u32,
    /// The samples this pass takes (all `spp` from index 0, or a progressive pass's).
    pub samples: SampleSet,
    /// How the engine runs: statistics, capture, forced stages.
    pub modes: Modes,
}

/// Engine-wide switches for debugging and measuring (never part of a scene).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Modes {
    /// Count BVH nodes and primitive tests (slower: counted traversal).
    pub detailed_stats: bool,
    /// Keep per-pixel debug buffers for dumps ([`FrameCapture`]).
    pub capture: bool,
    /// Run every stage and every path inside stages even where the scene does not need them
    /// (the baseline that "leave out what a scene does not need" is measured against). The
    /// image is the same; only the work differs.
    pub force_all: bool,
    /// Leave out the per-pixel sums behind the error estimate (nothing will read it: no
    /// summary, error image or progressive stopping rule). The report's `error` is then
    /// `None`; progressive rendering keeps the sums regardless.
    pub no_error_estimate: bool,
    /// Shade every sample on its own, without the lane path that lights a pixel's primary
    /// hits together (the same image, bit for bit: the reference the lane path is tested
    /// against).
    pub per_sample_shading: bool,
    /// Flush the image file to the disk before renaming it into place, so that it survives
    /// a power cut or a kernel crash (a disk flush: about 3 ms, most of a small render's
    /// output time). Without it the rename still makes the file appear whole or not at all
    /// to every reader; only a crash of the whole machine can then lose it.
    pub sync_output: bool,
}

/// Per-pixel debug data, filled by the stages that run (first sample of each pixel for
/// geometry; all samples for counts).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CaptureBuffers {
    /// Distance to the first hit (`t * |d|`), `f32::INFINITY` for a miss (cast).
    pub depth: Vec<f32>,
    /// Geometric normal of the first hit, zero for a miss (cast).
    pub normal: Vec<[f32; 3]>,
    /// Object id of the first hit, -1 for a miss (cast).
    pub object: Vec<i32>,
    /// Lighting term of the first sample's primary hit (shade).
    pub direct: Vec<[f32; 3]>,
    /// Light samples taken for the pixel, all samples and bounces (shade).
    pub light_samples: Vec<u32>,
    /// Deepest reflection/refraction bounce reached (shade).
    pub reflection_depth: Vec<u8>,
    /// Mean over channels of the sample variance of the pixel (resolve).
    pub variance: Vec<f32>,
    /// Albedo of the first sample's primary hit (a path-tracing integrator).
    pub albedo: Vec<[f32; 3]>,
    /// Mean radiance of the paths that reached an emitter after 0, 1, 2, 3 and 4 or more
    /// bounces (a path-tracing integrator): emitters seen directly, direct light, ...
    pub bounces: Vec<[[f32; 3]; BOUNCE_IMAGES]>,
}

/// Number of per-bounce images in [`CaptureBuffers::bounces`] (the last holds the rest).
pub const BOUNCE_IMAGES: usize = 5;

impl CaptureBuffers {
    fn clear(&mut self) {
        self.depth.clear();
        self.normal.clear();
        self.object.clear();
        self.direct.clear();
        self.light_samples.clear();
        self.reflection_depth.clear();
        self.variance.clear();
        self.albedo.clear();
        self.bounces.clear();
    }
}

/// The full-frame [`CaptureBuffers`] after a run with [`Modes::capture`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameCapture {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Buffers in raster order; a buffer is empty when its stage did not run.
    pub buffers: CaptureBuffers,
}

/// A per-tile buffer of large records kept from tile to tile: [`Kept::set_len`] exposes old
/// records (a previous tile's) for its writer to overwrite, where a `Vec` cleared and refilled
/// made each one anew (a memset of its 16 lanes per bundle).
#[derive(Clone, Debug)]
pub struct Kept<T> {
    items: Vec<T>,
    len: usize,
}

impl<T> Default for Kept<T> {
    fn default() -> Self {
        Self {
            items: Vec::new(),
            len: 0,
        }
    }
}

impl<T> Kept<T> {
    /// No records.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// `n` records: old ones where there are some (their contents are whatever was last
    /// written: the caller overwrites them), new ones from `make` beyond.
    pub fn set_len(&mut self, n: usize, make: impl FnMut() -> T) {
        if self.items.len() < n {
            self.items.resize_with(n, make);
        }
        self.len = n;
    }
}

impl<T> std::ops::Deref for Kept<T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.items[..self.len]
    }
}

impl<T> std::ops::DerefMut for Kept<T> {
    fn deref_mut(&mut self) -> &mut [T] {
        &mut self.items[..self.len]
    }
}

/// A rectangle of the image and its buffers. Sample `s` of the tile's pixel `i` (row-major
/// inside the tile) has index `k = i * spp + s` in the per-sample buffers, and lives in lane
/// `k % LANES` of bundle `k / LANES` in the per-bundle ones (consecutive samples, across
/// pixels when `spp` is not a multiple of `LANES`: shapes test them in SIMD lanes).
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
    /// The tile's typed buffers ([`CameraRays`], [`PrimaryHits`], [`SampleRadiance`],
    /// [`PixelColors`], and any a plugin's stages declare), kept from tile to tile.
    pub buffers: Buffers,
    /// Work counters.
    pub counters: Counters,
    /// Debug buffers, present only in capture mode.
    pub capture: Option<Box<CaptureBuffers>>,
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
            buffers: Buffers::default(),
            counters: Counters::default(),
            capture: None,
        }
    }

    /// Moves the tile to a new rectangle, keeping buffer capacity.
    pub fn reset(&mut self, x0: u32, y0: u32, width: u32, height: u32) {
        self.x0 = x0;
        self.y0 = y0;
        self.width = width;
        self.height = height;
        self.buffers.clear();
        if let Some(c) = &mut self.capture {
            c.clear();
        }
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

    /// Samples in the tile: `pixel_count() * spp`.
    #[inline]
    #[must_use]
    pub fn sample_count(&self) -> usize {
        self.pixel_count() * self.spp as usize
    }

    /// Bundle and lane of sample index `k` (`i * spp + s`).
    #[inline]
    #[must_use]
    pub fn bundle_lane(k: usize) -> (usize, usize) {
        (k / LANES, k % LANES)
    }

    /// Camera ray of sample index `k` (after Generate).
    #[inline]
    #[must_use]
    pub fn ray(&self, k: usize) -> Ray {
        let (b, l) = Self::bundle_lane(k);
        self.buffers
            .get::<CameraRays>()
            .expect("camera rays were made")
            .0[b]
            .ray(l)
    }

    /// Closest hit of sample index `k`'s camera ray (after Cast).
    #[inline]
    #[must_use]
    pub fn hit(&self, k: usize) -> Option<SceneHit> {
        let (b, l) = Self::bundle_lane(k);
        SceneHit::from_lane(&self.buffers.get::<PrimaryHits>()?.0[b], l)
    }

    /// Row-major index in the whole image of the tile's pixel `i` (keys random streams).
    #[inline]
    #[must_use]
    pub fn global_pixel(&self, i: usize) -> u64 {
        let (x, y) = self.pixel_xy(i);
        u64::from(y) * u64::from(self.image_width) + u64::from(x)
    }
}

/// Camera rays in bundles (Generate): all of a bundle's rays start at the eye.
#[derive(Default)]
pub struct CameraRays(pub Kept<RayBundle>);

/// Closest hits of each camera-ray bundle (Cast), parallel to [`CameraRays`]; lanes at or
/// past the bundle's length have none.
#[derive(Default)]
pub struct PrimaryHits(pub Kept<BundleHits>);

/// Colour of each sample (Shade); non-finite samples are marked in `valid` and stored as
/// `+0`.
#[derive(Default)]
pub struct SampleRadiance {
    /// Colours, by sample index `i * spp + s`.
    pub samples: Vec<Rgb>,
    /// Whether each sample's colour is finite.
    pub valid: Vec<bool>,
}

/// Pixel colours of the tile (Resolve), row-major.
#[derive(Default)]
pub struct PixelColors(pub Vec<Rgb>);

impl ItemBuffer for CameraRays {
    fn clear(&mut self) {
        self.0.clear();
    }
}

impl ItemBuffer for PrimaryHits {
    fn clear(&mut self) {
        self.0.clear();
    }
}

impl ItemBuffer for SampleRadiance {
    fn clear(&mut self) {
        self.samples.clear();
        self.valid.clear();
    }
}

impl ItemBuffer for PixelColors {
    fn clear(&mut self) {
        self.0.clear();
    }
}
