//! Every render's estimate of its own error: the standard error of each pixel's mean, from
//! the sample variance of the pixel's samples.
//!
//! For pixel `i` with `n` finite samples of mean `m` and (unbiased) sample variance `s^2` per
//! channel, the mean's squared error is estimated as `s^2 / n`; over the image:
//!
//! - `rms`: `sqrt(mean over pixels and channels of s^2 / n)`, directly comparable with the RMSE
//!   against a reference;
//! - `mean`, `p95`: mean and 95th percentile of the per-pixel standard errors
//!   `sqrt(mean over channels of s^2 / n)`;
//! - `relative`: `sqrt(mean of (s^2 / n) / (m^2 + 0.01))`, comparable with the square root of the
//!   relative MSE `(x - ref)^2 / (ref^2 + 0.01)`.
//!
//! With independent samples `s^2 / n` is unbiased for the mean's variance. Stratified and
//! Sobol samples are not independent: their true error is smaller than the sample variance
//! says, so the estimate is then an upper bound (how much higher is in `docs/convergence.md`).
//! Pixels with fewer than two samples have no estimate and are left out (`unknown_pixels`).

use raystage_core::Rgb;
use serde::Serialize;

use crate::{Film, Tile};

/// The `+ 0.01` in the relative error's denominator (keeps black pixels from dominating).
pub const RELATIVE_EPSILON: f64 = 0.01;

/// Running sums of one pixel's finite samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelAccumulator {
    /// Sum of the samples.
    pub sum: Rgb,
    /// Sum of their squares (per channel).
    pub sum_sq: Rgb,
    /// Number of finite samples.
    pub n: u32,
}

impl PixelAccumulator {
    /// Adds another accumulator's samples.
    #[inline]
    pub fn merge(&mut self, o: &Self) {
        self.sum += o.sum;
        self.sum_sq += o.sum_sq;
        self.n += o.n;
    }

    /// Mean of the samples (black without samples, as `reduce-supersamples`).
    #[must_use]
    pub fn mean(&self) -> Rgb {
        if self.n > 0 {
            self.sum / f64::from(self.n)
        } else {
            Rgb::ZERO
        }
    }

    /// Estimated squared error of the mean per channel, `s^2 / n`; `None` below two samples.
    #[must_use]
    pub fn mean_variance(&self) -> Option<Rgb> {
        if self.n < 2 {
            return None;
        }
        let n = f64::from(self.n);
        let m = self.sum / n;
        let var = ((self.sum_sq - self.sum * m) / (n - 1.0)).max(Rgb::ZERO);
        Some(var / n)
    }
}

/// Per-pixel sums over everything rendered so far (all passes), in raster order. Present in
/// [`crate::Resources`] after every run that shaded samples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PixelStats {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// One accumulator per pixel.
    pub pixels: Vec<PixelAccumulator>,
}

impl PixelStats {
    /// Adds another run's sums pixel by pixel (same size).
    pub fn merge(&mut self, o: &Self) {
        assert_eq!(self.pixels.len(), o.pixels.len(), "image sizes differ");
        for (a, b) in self.pixels.iter_mut().zip(&o.pixels) {
            a.merge(b);
        }
    }

    /// The image of pixel means.
    #[must_use]
    pub fn mean_film(&self) -> Film {
        Film {
            width: self.width,
            height: self.height,
            pixels: self.pixels.iter().map(PixelAccumulator::mean).collect(),
        }
    }

    /// The image of per-channel standard errors of the pixel means (0 where unknown).
    #[must_use]
    pub fn std_error_film(&self) -> Film {
        Film {
            width: self.width,
            height: self.height,
            pixels: self
                .pixels
                .iter()
                .map(|p| p.mean_variance().map_or(Rgb::ZERO, |v| v.map(f64::sqrt)))
                .collect(),
        }
    }

    /// The summary; `None` when no pixel has two samples.
    #[must_use]
    pub fn estimate(&self) -> Option<ErrorEstimate> {
        let mut se = Vec::with_capacity(self.pixels.len());
        let (mut sq, mut rel, mut min_n, mut max_n) = (0.0, 0.0, u32::MAX, 0u32);
        for p in &self.pixels {
            min_n = min_n.min(p.n);
            max_n = max_n.max(p.n);
            let Some(v) = p.mean_variance() else {
                continue;
            };
            let m = p.mean();
            sq += v.element_sum() / 3.0;
            rel += (v / (m * m + RELATIVE_EPSILON)).element_sum() / 3.0;
            se.push((v.element_sum() / 3.0).sqrt());
        }
        if se.is_empty() {
            return None;
        }
        let k = se.len() as f64;
        let mean = se.iter().sum::<f64>() / k;
        se.sort_by(f64::total_cmp);
        let p95 = se[((se.len() - 1) as f64 * 0.95).round() as usize];
        Some(ErrorEstimate {
            rms: (sq / k).sqrt(),
            mean,
            p95,
            relative: (rel / k).sqrt(),
            pixels: se.len() as u64,
            unknown_pixels: (self.pixels.len() - se.len()) as u64,
            samples_min: min_n,
            samples_max: max_n,
        })
    }
}

/// A render's estimate of its own error (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ErrorEstimate {
    /// Root mean square over pixels and channels of the standard error of the pixel mean.
    pub rms: f64,
    /// Mean over pixels of the standard error.
    pub mean: f64,
    /// 95th percentile over pixels of the standard error.
    pub p95: f64,
    /// Root mean square relative error, `sqrt(mean((s^2/n) / (m^2 + 0.01)))`.
    pub relative: f64,
    /// Pixels with an estimate (at least two finite samples).
    pub pixels: u64,
    /// Pixels left out (fewer than two finite samples).
    pub unknown_pixels: u64,
    /// Fewest finite samples in a pixel.
    pub samples_min: u32,
    /// Most finite samples in a pixel.
    pub samples_max: u32,
}

impl std::fmt::Display for ErrorEstimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "estimated error: rms {:.3e}, mean {:.3e}, p95 {:.3e}, relative {:.3e}",
            self.rms, self.mean, self.p95, self.relative
        )
    }
}

/// Adds a tile's shaded samples to its band's accumulators (`at` maps the tile's pixel index
/// to the band's).
pub fn accumulate_tile(tile: &Tile, band: &mut [PixelAccumulator], at: impl Fn(usize) -> usize) {
    let spp = tile.spp as usize;
    if tile.samples.len() != tile.pixel_count() * spp {
        return; // shading did not run
    }
    for i in 0..tile.pixel_count() {
        let a = &mut band[at(i)];
        for s in i * spp..(i + 1) * spp {
            if tile.valid[s] {
                let c = tile.samples[s];
                a.sum += c;
                a.sum_sq += c * c;
                a.n += 1;
            }
        }
    }
}

/// How [`crate::Engine::run_progressive`] renders: passes of `pass_samples` samples per pixel
/// until the estimated error (`rms`) reaches `target_error`, the time budget would be exceeded
/// by another pass, or `max_passes` passes are done. At least one pass always runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProgressiveOptions {
    /// Samples per pixel in each pass (default: the scene's samples per pixel).
    pub pass_samples: Option<u32>,
    /// Stop when the estimated rms error is at most this.
    pub target_error: Option<f64>,
    /// Seconds for the whole run: no pass starts that would end past it (predicted from the
    /// previous pass).
    pub time_budget: Option<f64>,
    /// Most passes.
    pub max_passes: u32,
}

impl Default for ProgressiveOptions {
    fn default() -> Self {
        Self {
            pass_samples: None,
            target_error: None,
            time_budget: None,
            max_passes: 1 << 16,
        }
    }
}

/// One pass of a progressive run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PassRecord {
    /// Samples per pixel so far.
    pub samples_per_pixel: u32,
    /// Seconds since the run started, at the end of the pass.
    pub seconds: f64,
    /// Estimated rms error after the pass (`None` below two samples per pixel).
    pub error_rms: Option<f64>,
}

/// Why a progressive run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum StopReason {
    /// The estimated error reached the target.
    TargetError,
    /// Another pass would have exceeded the time budget.
    TimeBudget,
    /// `max_passes` passes, or the sampler's longest sequence (2^16 samples for Sobol).
    MaxPasses,
    /// A plain run: one pass.
    SinglePass,
}

/// What a progressive run reached.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProgressiveSummary {
    /// Samples per pixel in each pass.
    pub pass_samples: u32,
    /// The passes.
    pub passes: Vec<PassRecord>,
    /// Why it stopped.
    pub stop: StopReason,
}
