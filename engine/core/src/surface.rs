//! How an object's surface responds to light in the legacy model.

use serde::{Deserialize, Serialize};

/// Surface component: mirror weight, transparency, and the legacy "full-bright" switch. Its
/// colour comes from a texture component on the same entity (white when there is none).
///
/// ```ron
/// { "Sphere": (center: (0, 0, 1), radius: 1), "Surface": (reflection: 0.4) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Surface {
    /// Mirror weight: reflected light is added with weight `0.75 * reflection`; at 1 or above
    /// the surface shows no colour of its own.
    pub reflection: f64,
    /// Transmitted fraction in [0, 1] (0: opaque).
    pub opacity: f64,
    /// Index of refraction of the interior (1: no bending).
    pub refraction: f64,
    /// Drawn without lighting (legacy `intensity: 1` on an object); still casts shadows.
    pub unlit: bool,
}

impl Default for Surface {
    fn default() -> Self {
        Self {
            reflection: 0.0,
            opacity: 0.0,
            refraction: 1.0,
            unlit: false,
        }
    }
}

impl crate::Validate for Surface {
    fn validate(&self) -> Result<(), String> {
        use crate::validate::{check_non_negative, check_positive};
        check_non_negative("reflection", self.reflection)?;
        if !(0.0..=1.0).contains(&self.opacity) {
            return Err(format!("opacity must be in [0, 1], got {}", self.opacity));
        }
        check_positive("refraction (index of refraction)", self.refraction)
    }
}
