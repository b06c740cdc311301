//! Load-time validation of component values.

use std::fmt;

/// Checks a component's values when a scene loads, so that bad input is an error pointing into
/// the scene file instead of a NaN in the image. The default accepts everything.
pub trait Validate {
    /// `Err` says what is wrong and what would be right, and names the field at fault when
    /// there is one (the scene loader points its caret there):
    ///
    /// ```
    /// use raystage_core::validate::{InField, Invalid, check_positive};
    /// fn check(radius: f64) -> Result<(), Invalid> {
    ///     check_positive("disk radius", radius).in_field("radius")
    /// }
    /// assert_eq!(check(-1.0).unwrap_err().field, Some("radius"));
    /// ```
    fn validate(&self) -> Result<(), Invalid> {
        Ok(())
    }
}

/// Why [`Validate`] rejected a value.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Invalid {
    /// The field at fault, as spelt in scene files (`"radius"`); `None` when the problem is
    /// the value as a whole (a degenerate triangle).
    pub field: Option<&'static str>,
    /// What is wrong and what would be right.
    pub message: String,
}

impl Invalid {
    /// A problem with the value as a whole.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            field: None,
            message: message.into(),
        }
    }

    /// A problem with one field.
    pub fn field(field: &'static str, message: impl Into<String>) -> Self {
        Self {
            field: Some(field),
            message: message.into(),
        }
    }
}

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Invalid {}

impl From<String> for Invalid {
    fn from(message: String) -> Self {
        Self::new(message)
    }
}

impl From<&str> for Invalid {
    fn from(message: &str) -> Self {
        Self::new(message)
    }
}

impl From<Invalid> for String {
    fn from(e: Invalid) -> Self {
        e.message
    }
}

/// Names the field a failed check is about: `check_positive("disk radius", r).in_field("radius")`.
pub trait InField<T> {
    /// The same result, its error (a message or an [`Invalid`]) attached to `field`.
    fn in_field(self, field: &'static str) -> Result<T, Invalid>;
}

impl<T, E: Into<Invalid>> InField<T> for Result<T, E> {
    fn in_field(self, field: &'static str) -> Result<T, Invalid> {
        self.map_err(|e| Invalid {
            field: Some(field),
            ..e.into()
        })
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
