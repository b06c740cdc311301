//! Every render's estimate of its own error: the standard error of each pixel's mean.
//!
//! For pixel `i` with `n` finite samples of mean `m` and (unbiased) sample variance `s^2` per
//! channel, `u_i = s^2 / n` estimates the mean's squared error when the samples are
//! independent. Stratified and Sobol samples are not: their error is smaller than `s^2 / n`
//! says (1.1 to 3.5 times with one randomisation in `docs/convergence.md`). So with those
//! samplers (and [`Paired`](raystage_core::Randomisation::Paired), the default) every pixel's
//! samples are two independently randomised, interleaved replicates (see
//! [`raystage_core::sampler`]), with means `A` and `B` over `n_A` and `n_B` samples, and
//!
//! `v_i = (A - B)^2 n_A n_B / n^2`
//!
//! is the replicate estimate of the squared error of the pixel mean: unbiased for
//! `n_A = n_B` (then `(A - B)^2 / 4`), and for unequal halves when the error falls as `1 / n`.
//! One pixel's `v_i` has a single degree of freedom, far too noisy on its own, but sums over
//! the image are accurate, so the estimate is the sample variance **rescaled by the image's
//! measured ratio** `scale = sum v_i / sum u_i` (over pixels with both replicates). Over the
//! image:
//!
//! - `rms`: `sqrt(scale * mean over pixels and channels of s^2 / n)` (`= sqrt(mean v_i)` when
//!   every pixel has both replicates), directly comparable with the RMSE against a reference;
//! - `mean`, `p95`: mean and 95th percentile of the per-pixel standard errors
//!   `sqrt(scale * mean over channels of s^2 / n)` (also [`PixelStats::std_error_film`]): the
//!   sample variance's shape, at the replicates' level;
//! - `relative`: `sqrt(scale_rel * mean of (s^2 / n) / (m^2 + 0.01))`, `scale_rel` the same
//!   ratio with each pixel weighted by `1 / (m^2 + 0.01)`; comparable with the square root of
//!   the relative MSE `(x - ref)^2 / (ref^2 + 0.01)`.
//!
//! With independent samples (or [`Single`](raystage_core::Randomisation::Single)) the scale
//! is 1: `s^2 / n` is unbiased for independent samples and an upper bound for a single
//! stratified or Sobol pattern. Pixels with fewer than two samples have no estimate and are
//! left out (`unknown_pixels`).

use raystage_core::{Rgb, SampleSet};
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

// SAFETY: numbers only (`Rgb`s and a `u32`); zero bytes are the `Default` value.
unsafe impl crate::ZeroBits for PixelAccumulator {}

/// Running sums of one pixel's finite samples of replicate 1 (replicate 0 is the rest), kept
/// only for paired samples ([`SampleSet::paired`]): apart from [`PixelAccumulator`], so
/// that unpaired renders (the default) do not carry, zero and read them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReplicateSums {
    /// Sum of the samples of replicate 1.
    pub sum: Rgb,
    /// Number of finite samples of replicate 1.
    pub n: u32,
}

// SAFETY: numbers only (an `Rgb` and a `u32`); zero bytes are the `Default` value.
unsafe impl crate::ZeroBits for ReplicateSums {}

impl ReplicateSums {
    /// Adds another accumulator's samples.
    #[inline]
    pub fn merge(&mut self, o: &Self) {
        self.sum += o.sum;
        self.n += o.n;
    }

    /// Adds one finite sample of replicate 1.
    #[inline]
    pub fn add(&mut self, c: Rgb) {
        self.sum += c;
        self.n += 1;
    }

    /// The replicate estimate of the mean's squared error per channel,
    /// `(A - B)^2 n_A n_B / n^2`, with `all` the pixel's sums over both replicates; `None`
    /// unless both replicates have samples.
    #[must_use]
    pub fn variance(&self, all: &PixelAccumulator) -> Option<Rgb> {
        let n0 = all.n - self.n;
        if n0 == 0 || self.n == 0 {
            return None;
        }
        let (n0, n1, n) = (f64::from(n0), f64::from(self.n), f64::from(all.n));
        let d = (all.sum - self.sum) / n0 - self.sum / n1;
        Some(d * d * (n0 * n1 / (n * n)))
    }
}

impl PixelAccumulator {
    /// Adds another accumulator's samples.
    #[inline]
    pub fn merge(&mut self, o: &Self) {
        self.sum += o.sum;
        self.sum_sq += o.sum_sq;
        self.n += o.n;
    }

    /// Adds one finite sample.
    #[inline]
    pub fn add(&mut self, c: Rgb) {
        self.sum += c;
        self.sum_sq += c * c;
        self.n += 1;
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

    /// The sample-variance estimate of the mean's squared error per channel, `s^2 / n`
    /// (unbiased for independent samples, an upper bound for stratified and Sobol ones);
    /// `None` below two samples.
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
    /// Whether the samples are two replicates ([`SampleSet::paired`]): the estimate is then
    /// calibrated by them.
    pub paired: bool,
    /// One accumulator per pixel.
    pub pixels: crate::PixelBuf<PixelAccumulator>,
    /// One replicate-1 accumulator per pixel when `paired`; empty otherwise.
    pub replicates: crate::PixelBuf<ReplicateSums>,
}

impl PixelStats {
    /// Adds another run's sums pixel by pixel (same size).
    pub fn merge(&mut self, o: &Self) {
        assert_eq!(self.pixels.len(), o.pixels.len(), "image sizes differ");
        assert_eq!(self.replicates.len(), o.replicates.len(), "pairings differ");
        for (a, b) in self.pixels.iter_mut().zip(&o.pixels) {
            a.merge(b);
        }
        for (a, b) in self.replicates.iter_mut().zip(&o.replicates) {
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

    /// The measured ratios of the replicate estimate to the sample variance, `(scale,
    /// scale_rel)` (see the module documentation); `None` unless paired with some spread.
    #[must_use]
    pub fn scales(&self) -> Option<(f64, f64)> {
        if !self.paired {
            return None;
        }
        let (mut v, mut u, mut v_rel, mut u_rel) = (0.0, 0.0, 0.0, 0.0);
        for (p, r) in self.pixels.iter().zip(&self.replicates) {
            let (Some(a), Some(b)) = (r.variance(p), p.mean_variance()) else {
                continue;
            };
            let w = (p.mean() * p.mean() + RELATIVE_EPSILON).recip();
            v += a.element_sum();
            u += b.element_sum();
            v_rel += (a * w).element_sum();
            u_rel += (b * w).element_sum();
        }
        (u > 0.0 && u_rel > 0.0).then(|| (v / u, v_rel / u_rel))
    }

    /// The image of per-channel standard errors of the pixel means (0 where unknown): the
    /// sample variance times the measured scale.
    #[must_use]
    pub fn std_error_film(&self) -> Film {
        let scale = self.scales().map_or(1.0, |s| s.0);
        Film {
            width: self.width,
            height: self.height,
            pixels: self
                .pixels
                .iter()
                .map(|p| {
                    p.mean_variance()
                        .map_or(Rgb::ZERO, |v| (v * scale).map(f64::sqrt))
                })
                .collect(),
        }
    }

    /// The summary; `None` when no pixel has two samples.
    #[must_use]
    pub fn estimate(&self) -> Option<ErrorEstimate> {
        let scales = self.scales();
        let (scale, scale_rel) = scales.unwrap_or((1.0, 1.0));
        // Untouched zeros like the sums (`PixelBuf`): a vector this size faulted in 4 KiB at a
        // time.
        let mut se = crate::PixelBuf::<f64>::zeroed(self.pixels.len());
        let mut k = 0;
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
            se[k] = (scale * v.element_sum() / 3.0).sqrt();
            k += 1;
        }
        let se = &mut se[..k];
        if se.is_empty() {
            return None;
        }
        let k = se.len() as f64;
        let mean = se.iter().sum::<f64>() / k;
        // The order statistic alone (linear time; a full sort was a visible serial cost).
        let at = ((se.len() - 1) as f64 * 0.95).round() as usize;
        let p95 = *se.select_nth_unstable_by(at, f64::total_cmp).1;
        Some(ErrorEstimate {
            rms: (scale * sq / k).sqrt(),
            mean,
            p95,
            relative: (scale_rel * rel / k).sqrt(),
            pixels: se.len() as u64,
            unknown_pixels: (self.pixels.len() - se.len()) as u64,
            samples_min: min_n,
            samples_max: max_n,
            scale: scales.map(|s| s.0),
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
    /// Root mean square relative error, `sqrt(mean((s^2/n) / (m^2 + 0.01)))` (times the
    /// relative scale when paired).
    pub relative: f64,
    /// Pixels with an estimate (at least two finite samples).
    pub pixels: u64,
    /// Pixels left out (fewer than two finite samples).
    pub unknown_pixels: u64,
    /// Fewest finite samples in a pixel.
    pub samples_min: u32,
    /// Most finite samples in a pixel.
    pub samples_max: u32,
    /// With two replicates: the measured ratio of the replicate estimate to the sample
    /// variance `s^2 / n`, which the sample-variance figures were multiplied by (below 1:
    /// the samples beat independent ones). `None`: independent samples or one randomisation.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scale: Option<f64>,
}

impl std::fmt::Display for ErrorEstimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "estimated error: rms {:.3e}, mean {:.3e}, p95 {:.3e}, relative {:.3e}",
            self.rms, self.mean, self.p95, self.relative
        )?;
        if let Some(s) = self.scale {
            write!(f, " (sample variance x {s:.3}, from two replicates)")?;
        }
        Ok(())
    }
}

/// Adds a tile's shaded samples to its band's accumulators (`band_width` pixels a row, the
/// band's first row the tile's), and to `replicates`' when paired (empty otherwise); `set`
/// says which replicate each sample is in.
pub fn accumulate_tile(
    tile: &Tile,
    set: &SampleSet,
    band: &mut [PixelAccumulator],
    replicates: &mut [ReplicateSums],
    band_width: usize,
) {
    let spp = tile.spp as usize;
    let Some(shaded) = tile.buffers.get::<crate::SampleRadiance>() else {
        return; // shading did not run
    };
    if shaded.samples.len() != tile.pixel_count() * spp {
        return; // shading did not run
    }
    let (tw, th, x0) = (tile.width as usize, tile.height as usize, tile.x0 as usize);
    let paired = !replicates.is_empty();
    debug_assert_eq!(paired, set.paired(), "replicate sums exactly when paired");
    for ty in 0..th {
        let start = ty * band_width + x0;
        for tx in 0..tw {
            let i = ty * tw + tx;
            let samples = &shaded.samples[i * spp..(i + 1) * spp];
            let valid = &shaded.valid[i * spp..(i + 1) * spp];
            // Dropped samples add `+0`, which changes no sum (each starts at `+0`, and a sum
            // in round-to-nearest is never `-0` then): the sums are those of the finite
            // samples in order, without a branch per sample.
            let a = &mut band[start + tx];
            for (&c, &ok) in samples.iter().zip(valid) {
                let c = if ok { c } else { Rgb::ZERO };
                a.sum += c;
                a.sum_sq += c * c;
                a.n += u32::from(ok);
            }
            if paired {
                let r = &mut replicates[start + tx];
                for (s, (&c, &ok)) in samples.iter().zip(valid).enumerate() {
                    if set.replicate(s as u32) == 1 {
                        r.sum += if ok { c } else { Rgb::ZERO };
                        r.n += u32::from(ok);
                    }
                }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel(samples: &[(f64, usize)]) -> (PixelAccumulator, ReplicateSums) {
        let (mut a, mut r) = (PixelAccumulator::default(), ReplicateSums::default());
        for &(v, k) in samples {
            a.add(Rgb::splat(v));
            if k == 1 {
                r.add(Rgb::splat(v));
            }
        }
        (a, r)
    }

    #[test]
    fn replicate_variance_is_the_spread_of_the_two_means() {
        // A = 1 (samples 0, 2), B = 3 (samples 4, 2): (A - B)^2 / 4 = 1.
        let (p, r) = pixel(&[(0.0, 0), (4.0, 1), (2.0, 0), (2.0, 1)]);
        assert_eq!(r.variance(&p), Some(Rgb::splat(1.0)));
        assert_eq!(p.mean(), Rgb::splat(2.0));
        // Sample variance 8/3, over n = 4.
        assert!((p.mean_variance().unwrap().x - 2.0 / 3.0).abs() < 1e-12);
        let (p, r) = pixel(&[(1.0, 0), (2.0, 0)]);
        assert_eq!(r.variance(&p), None);
    }

    #[test]
    fn paired_estimate_rescales_the_sample_variance() {
        let (a, ra) = pixel(&[(0.0, 0), (4.0, 1), (2.0, 0), (2.0, 1)]);
        let (b, rb) = pixel(&[(1.0, 0), (1.0, 1), (5.0, 0), (5.0, 1)]); // A = B: no spread
        let mut stats = PixelStats {
            width: 2,
            height: 1,
            paired: false,
            pixels: vec![a, b].into(),
            replicates: Vec::new().into(),
        };
        let plain = stats.estimate().unwrap();
        assert_eq!(plain.scale, None);
        stats.paired = true;
        stats.replicates = vec![ra, rb].into();
        let e = stats.estimate().unwrap();
        // sum v = 1 + 0, sum s^2/n = 2/3 + 4/3 per channel: scale 1/2, rms sqrt(mean v).
        let s = e.scale.unwrap();
        assert!((s - 0.5).abs() < 1e-12, "{s}");
        assert!((e.rms - 0.5f64.sqrt()).abs() < 1e-12, "{e}");
        assert!((e.rms - plain.rms * s.sqrt()).abs() < 1e-12);
        let film = stats.std_error_film();
        assert!((film.pixels[0].x - (1.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }
}
