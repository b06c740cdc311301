//! Per-scene render settings.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Where the N x N samples of a pixel go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum SampleMethod {
    /// Regular grid starting at the pixel's top-left corner: `(x + i/N, y + j/N)`.
    #[default]
    Uniform,
    /// N*N independent uniform positions in the pixel.
    Random,
}

/// Ambient occlusion settings (legacy section 4.7).
///
/// ```ron
/// occlusion: Some((samples: 25, radius: 1, method: Random))
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Occlusion {
    /// Directions per hit.
    pub samples: u32,
    /// Distance at which a blocker stops darkening.
    pub radius: f64,
    /// `Random`: fresh directions per hit; `Uniform`: the same directions at every hit.
    pub method: SampleMethod,
}

impl Default for Occlusion {
    fn default() -> Self {
        Self {
            samples: 25,
            radius: 1.0,
            method: SampleMethod::Random,
        }
    }
}

/// The `settings` block of a scene file.
///
/// ```ron
/// settings: (width: 320, height: 240, levels: 256, supersample: 2, recursion: 1,
///            ambient: (0.1, 0.1, 0.1), seed: 7, output: Some("out.png"))
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Output levels D per channel (256 = 8 bit; PPM maxval is D - 1).
    pub levels: u32,
    /// N: N x N samples per pixel.
    pub supersample: u32,
    /// Sample placement inside a pixel.
    pub sample_method: SampleMethod,
    /// Maximum reflection/refraction depth.
    pub recursion: u32,
    /// Added to every lit hit before the lights.
    pub ambient: DVec3,
    /// Sample cube lights for soft shadows (only where some light has a `half_size` > 0).
    pub soft_shadows: bool,
    /// Ambient occlusion, when present.
    pub occlusion: Option<Occlusion>,
    /// Seed of every random stream.
    pub seed: u64,
    /// Sampler for random pixel positions, soft-shadow light samples and occlusion directions
    /// (`Independent`, `Stratified` or `Sobol`); the `Uniform` pixel grid is unaffected.
    #[serde(skip_serializing_if = "is_independent")]
    pub sampler: crate::SamplerKind,
    /// `Paired` (default): stratified and Sobol samples are two interleaved, independently
    /// randomised patterns, whose spread calibrates the error estimate; `Single`: one pattern
    /// (slightly less error, and the estimate is an upper bound). Independent sampling ignores it.
    #[serde(skip_serializing_if = "is_paired")]
    pub randomisation: crate::Randomisation,
    /// Samples per pixel with `sample_method: Random`, instead of `supersample` squared
    /// (any count, e.g. 2 or 8); ignored by the `Uniform` grid.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples: Option<u32>,
    /// Output file (PPM or PNG by extension); the CLI's `-o` overrides it.
    pub output: Option<String>,
    /// The light-transport model, by its registered name (`Some("normals")`); `None` is
    /// [`DEFAULT_INTEGRATOR`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub integrator: Option<String>,
    /// How film values become 8- or 16-bit output (PPM, PNG): set by the engine from the
    /// chosen integrator, never by a scene file.
    #[serde(skip)]
    pub transfer: FilmTransfer,
}

/// How film values map to the levels of an 8- or 16-bit image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FilmTransfer {
    /// The film already holds display values (the legacy model): quantised as they are.
    #[default]
    Display,
    /// The film holds linear radiance: sRGB-encoded first (PFM output stays linear).
    Srgb,
}

impl FilmTransfer {
    /// The display value of film value `v`.
    #[inline]
    #[must_use]
    pub fn encode(self, v: f64) -> f64 {
        match self {
            Self::Display => v,
            Self::Srgb if v <= 0.003_130_8 => 12.92 * v,
            Self::Srgb => 1.055 * v.powf(1.0 / 2.4) - 0.055,
        }
    }
}

/// The integrator of a scene that names none: the legacy shading model.
pub const DEFAULT_INTEGRATOR: &str = "legacy";

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 320,
            height: 240,
            levels: 256,
            supersample: 1,
            sample_method: SampleMethod::Uniform,
            recursion: 0,
            ambient: DVec3::ZERO,
            soft_shadows: false,
            occlusion: None,
            seed: 0,
            sampler: crate::SamplerKind::Independent,
            randomisation: crate::Randomisation::Paired,
            samples: None,
            output: None,
            integrator: None,
            transfer: FilmTransfer::Display,
        }
    }
}

impl RenderSettings {
    /// The chosen integrator's name ([`DEFAULT_INTEGRATOR`] when the scene names none).
    #[must_use]
    pub fn integrator(&self) -> &str {
        self.integrator.as_deref().unwrap_or(DEFAULT_INTEGRATOR)
    }

    /// Samples per pixel: `samples` with random positions when given, else `N * N` (at
    /// least 1).
    #[must_use]
    pub fn samples_per_pixel(&self) -> u32 {
        if let (SampleMethod::Random, Some(n)) = (self.sample_method, self.samples) {
            return n.max(1);
        }
        self.supersample
            .max(1)
            .saturating_mul(self.supersample.max(1))
    }
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if passes a reference
fn is_independent(k: &crate::SamplerKind) -> bool {
    *k == crate::SamplerKind::Independent
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if passes a reference
fn is_paired(r: &crate::Randomisation) -> bool {
    *r == crate::Randomisation::Paired
}
