//! Load-time validation of component values.

/// Checks a component's values when a scene loads, so that bad input is an error pointing into
/// the scene file instead of a NaN in the image. The default accepts everything.
pub trait Validate {
    /// `Err(message)` says what is wrong and what would be right.
    fn validate(&self) -> Result<(), String> {
        Ok(())
    }
}

/// Largest coordinate magnitude a scene may use: beyond it, products of coordinates overflow
/// the error bounds that keep spawned rays off their surfaces.
pub const MAX_COORDINATE: f64 = 1e18;

/// `Err` unless every component of `v` is finite and at most [`MAX_COORDINATE`] in magnitude.
pub fn check_point(what: &str, v: glam::DVec3) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("{what} must be finite, got {v}"));
    }
    if v.abs().max_element() > MAX_COORDINATE {
        return Err(format!(
            "{what} must lie within +-{MAX_COORDINATE:e}, got {v}"
        ));
    }
    Ok(())
}

/// `Err` unless `x` is finite and strictly positive.
pub fn check_positive(what: &str, x: f64) -> Result<(), String> {
    if x.is_finite() && x > 0.0 && x <= MAX_COORDINATE {
        Ok(())
    } else {
        Err(format!("{what} must be a finite number > 0, got {x}"))
    }
}

/// `Err` unless every component is finite and >= 0 (colours, intensities).
pub fn check_color(what: &str, c: glam::DVec3) -> Result<(), String> {
    if c.is_finite() && c.cmpge(glam::DVec3::ZERO).all() {
        Ok(())
    } else {
        Err(format!(
            "{what} must be finite and >= 0 in every channel, got {c}"
        ))
    }
}

/// `Err` unless `x` is finite and >= 0.
pub fn check_non_negative(what: &str, x: f64) -> Result<(), String> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(format!("{what} must be a finite number >= 0, got {x}"))
    }
}
