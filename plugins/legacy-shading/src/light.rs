//! Lights of the legacy model: points, or cubes sampled for soft shadows.

use raystage_core::DVec3;
use serde::{Deserialize, Serialize};

/// Light component. Lights are never seen, only sampled.
///
/// `half_size` is the half edge length of the **cube** that soft-shadow samples are drawn from
/// (0: a point light; scene version 1 and the legacy format call it `radius`). Lambert shading
/// without distance falloff, scaled by `color * intensity`.
///
/// ```ron
/// { "Light": (position: (0, -15, 15), half_size: 1, color: (1, 1, 1), intensity: 0.9) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    /// Centre.
    pub position: DVec3,
    /// Half edge length of the sampling cube; 0 for a point light.
    #[serde(default)]
    pub half_size: f64,
    /// Colour.
    #[serde(default = "white")]
    pub color: DVec3,
    /// Multiplier.
    #[serde(default = "one")]
    pub intensity: f64,
}

fn white() -> DVec3 {
    DVec3::ONE
}
fn one() -> f64 {
    1.0
}

impl raystage_core::Validate for Light {
    fn validate(&self) -> Result<(), raystage_core::Invalid> {
        use raystage_core::validate::{InField, check_color, check_non_negative, check_point};
        check_point("light position", self.position).in_field("position")?;
        check_non_negative("light half_size", self.half_size).in_field("half_size")?;
        check_color("light color", self.color).in_field("color")?;
        check_non_negative("light intensity", self.intensity).in_field("intensity")
    }
}
