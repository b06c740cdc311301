//! Mitsuba's `area` emitter: a shape's front side emits a constant radiance.

use std::sync::Arc;

use raystage_core::validate::{InField, Invalid};
use raystage_core::{DVec2, Rgb, Validate};
use serde::{Deserialize, Serialize};

use super::surface::SurfaceSampler;
use super::{
    Emitter, EmitterComponent, EmitterContext, EmitterHit, EmitterKind, EmitterSample, Reference,
};

/// Area emitter component, on a shape's entity: its front side (the side its normal points
/// to) emits `radiance` (linear RGB, W m^-2 sr^-1) in every direction.
///
/// ```ron
/// { "Rectangle": (to_world: [Translate((0, 0.99, 0))]),
///   "AreaEmitter": (radiance: (18.4, 14.0, 6.75)) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaEmitter {
    /// Emitted radiance.
    pub radiance: Rgb,
}

impl Validate for AreaEmitter {
    fn validate(&self) -> Result<(), Invalid> {
        crate::validate_color("radiance", self.radiance).in_field("radiance")
    }
}

/// A built area emitter.
#[derive(Debug)]
pub struct Area {
    radiance: Rgb,
    surface: Arc<dyn SurfaceSampler>,
}

impl EmitterComponent for AreaEmitter {
    fn build(&self, cx: &mut EmitterContext<'_, '_>) -> Result<Arc<dyn Emitter>, String> {
        let surface = cx.surface.clone().ok_or(
            "an AreaEmitter needs a shape whose surface can be sampled (Sphere, Mesh, \
             Rectangle, Cube, or a plugin shape that registers a surface sampler)",
        )?;
        Ok(Arc::new(Area {
            radiance: self.radiance,
            surface,
        }))
    }
}

impl Emitter for Area {
    fn kind(&self) -> EmitterKind {
        EmitterKind::Surface
    }

    fn sample(&self, r: &Reference, u: DVec2) -> Option<EmitterSample> {
        let s = self.surface.sample(r.p, u)?;
        let v = s.p - r.p;
        let dist = v.length();
        let wi = v / dist;
        // Only the front side emits.
        if !(s.n.dot(wi) < 0.0) || !(s.pdf > 0.0) {
            return None;
        }
        Some(EmitterSample {
            wi,
            dist,
            p: s.p,
            p_error: s.p_error,
            n: s.n,
            pdf: s.pdf,
            weight: self.radiance / s.pdf,
            delta: false,
        })
    }

    fn eval(&self, hit: &EmitterHit) -> Rgb {
        if hit.n.dot(hit.wi) < 0.0 {
            self.radiance
        } else {
            Rgb::ZERO
        }
    }

    fn pdf(&self, r: &Reference, hit: &EmitterHit) -> f64 {
        if hit.n.dot(hit.wi) < 0.0 {
            self.surface.pdf(r.p, hit.p, hit.n, hit.wi, hit.dist)
        } else {
            0.0
        }
    }
}
