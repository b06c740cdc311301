//! Mitsuba's `point` emitter: an isotropic point of radiant intensity.

use std::sync::Arc;

use raystage_core::validate::{InField, Invalid, check_point};
use raystage_core::{DVec2, DVec3, Rgb, Validate};
use serde::{Deserialize, Serialize};

use super::{
    Emitter, EmitterComponent, EmitterContext, EmitterHit, EmitterKind, EmitterSample, Reference,
};

/// Point emitter component (an entity of its own): `intensity` (W sr^-1, linear RGB) from
/// `position` in every direction.
///
/// ```ron
/// { "PointEmitter": (position: (0, 4, 2), intensity: (10, 10, 10)) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointEmitter {
    /// Where it is.
    pub position: DVec3,
    /// Radiant intensity.
    pub intensity: Rgb,
}

impl Validate for PointEmitter {
    fn validate(&self) -> Result<(), Invalid> {
        check_point("point emitter position", self.position).in_field("position")?;
        crate::validate_color("intensity", self.intensity).in_field("intensity")
    }
}

#[derive(Debug)]
struct Point {
    position: DVec3,
    intensity: Rgb,
}

impl EmitterComponent for PointEmitter {
    fn build(&self, _cx: &mut EmitterContext<'_, '_>) -> Result<Arc<dyn Emitter>, String> {
        Ok(Arc::new(Point {
            position: self.position,
            intensity: self.intensity,
        }))
    }
}

impl Emitter for Point {
    fn kind(&self) -> EmitterKind {
        EmitterKind::Delta
    }

    fn sample(&self, r: &Reference, _u: DVec2) -> Option<EmitterSample> {
        let v = self.position - r.p;
        let d2 = v.length_squared();
        if !(d2 > 0.0 && d2.is_finite()) {
            return None;
        }
        let dist = d2.sqrt();
        Some(EmitterSample {
            wi: v / dist,
            dist,
            p: self.position,
            p_error: DVec3::ZERO,
            n: DVec3::ZERO,
            pdf: 1.0,
            weight: self.intensity / d2,
            delta: true,
        })
    }

    fn eval(&self, _hit: &EmitterHit) -> Rgb {
        Rgb::ZERO
    }

    fn pdf(&self, _r: &Reference, _hit: &EmitterHit) -> f64 {
        0.0
    }
}
