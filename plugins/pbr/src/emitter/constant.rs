//! Mitsuba's `constant` emitter: the same radiance from every direction at infinity.

use std::f64::consts::PI;
use std::sync::Arc;

use raystage_core::validate::{InField, Invalid};
use raystage_core::{DVec2, DVec3, Rgb, Validate};
use serde::{Deserialize, Serialize};

use super::{
    Emitter, EmitterComponent, EmitterContext, EmitterHit, EmitterKind, EmitterSample, Reference,
};
use crate::warp;

/// Constant environment component (an entity of its own): every ray that escapes the scene
/// sees `radiance`.
///
/// ```ron
/// { "ConstantEmitter": (radiance: (1, 1, 1)) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstantEmitter {
    /// Radiance from every direction.
    pub radiance: Rgb,
}

impl Validate for ConstantEmitter {
    fn validate(&self) -> Result<(), Invalid> {
        crate::validate_color("radiance", self.radiance).in_field("radiance")
    }
}

#[derive(Debug)]
struct Constant {
    radiance: Rgb,
}

impl EmitterComponent for ConstantEmitter {
    fn build(&self, _cx: &mut EmitterContext<'_, '_>) -> Result<Arc<dyn Emitter>, String> {
        Ok(Arc::new(Constant {
            radiance: self.radiance,
        }))
    }
}

impl Emitter for Constant {
    fn kind(&self) -> EmitterKind {
        EmitterKind::Environment
    }

    fn sample(&self, _r: &Reference, u: DVec2) -> Option<EmitterSample> {
        let pdf = 1.0 / (4.0 * PI);
        Some(EmitterSample {
            wi: warp::square_to_uniform_sphere(u),
            dist: f64::INFINITY,
            p: DVec3::ZERO,
            p_error: DVec3::ZERO,
            n: DVec3::ZERO,
            pdf,
            weight: self.radiance / pdf,
            delta: false,
        })
    }

    fn eval(&self, _hit: &EmitterHit) -> Rgb {
        self.radiance
    }

    fn pdf(&self, _r: &Reference, _hit: &EmitterHit) -> f64 {
        1.0 / (4.0 * PI)
    }
}
