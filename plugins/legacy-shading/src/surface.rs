//! How an object's surface responds to light in the legacy model.

use serde::{Deserialize, Serialize};

/// Surface component: mirror weight, transmitted fraction, index of refraction, and the legacy
/// "full-bright" switch. Its colour comes from a texture component on the same entity (white
/// when there is none).
///
/// Scene version 1 (and the legacy format) called `transmission` "opacity", although 0 is
/// opaque, and `ior` "refraction"; version 2 spells out what they mean.
///
/// ```ron
/// { "Sphere": (center: (0, 0, 1), radius: 1), "Surface": (reflection: 0.4) }
/// { "Sphere": (center: (0, 0, 1), radius: 1), "Surface": (transmission: 0.9, ior: 1.5) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Surface {
    /// Mirror weight: reflected light is added with weight `0.75 * reflection`; at 1 or above
    /// the surface shows no colour of its own.
    pub reflection: f64,
    /// Transmitted fraction in [0, 1] (0: opaque): the colour is mixed as
    /// `(1 - transmission) * surface + transmission * refracted`.
    pub transmission: f64,
    /// Index of refraction of the interior (1: no bending).
    pub ior: f64,
    /// Drawn without lighting (legacy `intensity: 1` on an object); still casts shadows.
    pub unlit: bool,
}

impl Default for Surface {
    fn default() -> Self {
        Self {
            reflection: 0.0,
            transmission: 0.0,
            ior: 1.0,
            unlit: false,
        }
    }
}

impl raystage_core::Validate for Surface {
    fn validate(&self) -> Result<(), raystage_core::Invalid> {
        use raystage_core::validate::{InField, check_non_negative, check_positive};
        check_non_negative("reflection", self.reflection).in_field("reflection")?;
        if !(0.0..=1.0).contains(&self.transmission) {
            return Err(raystage_core::Invalid::field(
                "transmission",
                format!("transmission must be in [0, 1], got {}", self.transmission),
            ));
        }
        check_positive("ior (index of refraction)", self.ior).in_field("ior")
    }
}
