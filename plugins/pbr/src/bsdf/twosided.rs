//! Mitsuba's `twosided`: a one-sided BSDF mirrored onto the back of the surface.

use std::sync::Arc;

use raystage_core::{DVec2, DVec3, Rgb, Validate};
use serde::{Deserialize, Serialize};

use super::{Bsdf, BsdfFlags, BsdfSample, ShadingPoint};

/// Two-sided marker component: the entity's BSDF acts the same on both sides of the surface
/// (`diffuse`, `conductor`, `roughconductor` are otherwise black from the back).
///
/// ```ron
/// { "Rectangle": (), "Diffuse": (reflectance: Rgb((0.7, 0.7, 0.7))), "TwoSided": () }
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TwoSided {}

impl Validate for TwoSided {}

/// `inner` on the front, and mirrored through the surface on the back.
#[derive(Debug)]
pub struct TwoSidedBsdf {
    inner: Arc<dyn Bsdf>,
}

impl TwoSidedBsdf {
    /// Wraps `inner`.
    #[must_use]
    pub fn new(inner: Arc<dyn Bsdf>) -> Self {
        Self { inner }
    }
}

fn flip(w: DVec3) -> DVec3 {
    DVec3::new(w.x, w.y, -w.z)
}

impl Bsdf for TwoSidedBsdf {
    fn flags(&self) -> BsdfFlags {
        self.inner.flags()
    }

    fn sample(&self, sp: &ShadingPoint, wi: DVec3, u1: f64, u2: DVec2) -> Option<BsdfSample> {
        if wi.z >= 0.0 {
            self.inner.sample(sp, wi, u1, u2)
        } else {
            let mut s = self.inner.sample(sp, flip(wi), u1, u2)?;
            s.wo = flip(s.wo);
            Some(s)
        }
    }

    fn eval(&self, sp: &ShadingPoint, wi: DVec3, wo: DVec3) -> Rgb {
        if wi.z >= 0.0 {
            self.inner.eval(sp, wi, wo)
        } else {
            self.inner.eval(sp, flip(wi), flip(wo))
        }
    }

    fn pdf(&self, sp: &ShadingPoint, wi: DVec3, wo: DVec3) -> f64 {
        if wi.z >= 0.0 {
            self.inner.pdf(sp, wi, wo)
        } else {
            self.inner.pdf(sp, flip(wi), flip(wo))
        }
    }

    fn albedo(&self, sp: &ShadingPoint) -> Rgb {
        self.inner.albedo(sp)
    }
}
