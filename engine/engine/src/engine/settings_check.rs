//! Settings that make rendering impossible, checked when scenes load and before every run.

use raystage_core::RenderSettings;

use crate::EngineError;

/// Largest image the engine accepts, in pixels: the float film takes 24 bytes a pixel, so
/// 2^28 pixels is 6 GiB, a quarter of the machines this runs on.
pub const MAX_PIXELS: u64 = 1 << 28;

/// Checks settings that make rendering impossible (no pixels, a film too large for memory,
/// sample counts out of range); scene files are checked with this when they load.
pub fn validate_settings(s: &RenderSettings) -> Result<(), String> {
    check_settings(s).map_err(|e| match e {
        EngineError::Settings(m) => m,
        other => other.to_string(),
    })
}

pub(super) fn check_settings(s: &RenderSettings) -> Result<(), EngineError> {
    let err = |m: String| Err(EngineError::Settings(m));
    if s.width == 0 || s.height == 0 {
        return err(format!(
            "resolution {}x{} has no pixels; width and height must be >= 1",
            s.width, s.height
        ));
    }
    let pixels = u64::from(s.width) * u64::from(s.height);
    if pixels > MAX_PIXELS {
        return err(format!(
            "resolution {}x{} is {pixels} pixels; the limit is {MAX_PIXELS} (the film would not fit in memory)",
            s.width, s.height
        ));
    }
    if s.supersample == 0 || s.supersample > 256 {
        return err(format!(
            "supersample {} must be in 1..=256 (N x N samples per pixel)",
            s.supersample
        ));
    }
    if let Some(n) = s.samples
        && (n == 0 || n > raystage_core::sampler::MAX_SOBOL_SAMPLES)
    {
        return err(format!(
            "samples {n} must be in 1..={} (samples per pixel with random positions)",
            raystage_core::sampler::MAX_SOBOL_SAMPLES
        ));
    }
    if !(2..=65536).contains(&s.levels) {
        return err(format!(
            "levels {} must be in 2..=65536 (256 = 8 bit)",
            s.levels
        ));
    }
    if s.recursion > 1000 {
        return err(format!("recursion {} must be at most 1000", s.recursion));
    }
    if let Some(o) = &s.occlusion {
        if o.samples == 0 || o.samples > 4096 {
            return err(format!(
                "occlusion samples {} must be in 1..=4096",
                o.samples
            ));
        }
        if !(o.radius.is_finite() && o.radius > 0.0) {
            return err(format!(
                "occlusion radius {} must be a finite number > 0",
                o.radius
            ));
        }
    }
    if !(s.ambient.is_finite() && s.ambient.cmpge(glam::DVec3::ZERO).all()) {
        return err(format!("ambient {} must be finite and >= 0", s.ambient));
    }
    Ok(())
}
