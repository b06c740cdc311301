//! Mitsuba's `diffuse`: an ideal Lambertian reflector, one-sided.

use std::f64::consts::FRAC_1_PI;
use std::sync::Arc;

use raystage_core::validate::{InField, Invalid};
use raystage_core::{DVec2, DVec3, Rgb, Validate};
use serde::{Deserialize, Serialize};

use super::{Bsdf, BsdfComponent, BsdfFlags, BsdfSample, BuildContext, ShadingPoint};
use crate::texture::{ColorSource, Spectrum};
use crate::warp;

/// Diffuse BSDF component: reflects `reflectance` (a colour or texture, each channel in
/// [0, 1]) of the incident light equally in every direction, from its front side.
///
/// ```ron
/// { "Sphere": (center: (0, 0, 1), radius: 1), "Diffuse": (reflectance: Rgb((0.8, 0.2, 0.2))) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Diffuse {
    /// Albedo (Mitsuba's default 0.5).
    #[serde(default = "half")]
    pub reflectance: Spectrum,
}

fn half() -> Spectrum {
    Spectrum::Rgb(Rgb::splat(0.5))
}

impl Default for Diffuse {
    fn default() -> Self {
        Self {
            reflectance: half(),
        }
    }
}

impl Validate for Diffuse {
    fn validate(&self) -> Result<(), Invalid> {
        self.reflectance.validate(Some(1.0)).in_field("reflectance")
    }
}

/// The built BSDF.
#[derive(Debug)]
pub struct DiffuseBsdf {
    reflectance: ColorSource,
}

impl DiffuseBsdf {
    /// A diffuse BSDF of the given reflectance.
    #[must_use]
    pub fn new(reflectance: ColorSource) -> Self {
        Self { reflectance }
    }
}

impl BsdfComponent for Diffuse {
    fn build(&self, cx: &mut BuildContext<'_>) -> Result<Arc<dyn Bsdf>, String> {
        Ok(Arc::new(DiffuseBsdf::new(
            self.reflectance.build(cx.textures)?,
        )))
    }
}

impl Bsdf for DiffuseBsdf {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            smooth: true,
            delta: false,
        }
    }

    fn sample(&self, sp: &ShadingPoint, wi: DVec3, _u1: f64, u2: DVec2) -> Option<BsdfSample> {
        if !(wi.z > 0.0) {
            return None;
        }
        let wo = warp::square_to_cosine_hemisphere(u2);
        let pdf = warp::cosine_hemisphere_pdf(wo);
        if !(pdf > 0.0) {
            return None;
        }
        Some(BsdfSample {
            wo,
            pdf,
            // f cos / pdf = (R / pi) cos / (cos / pi).
            weight: self.reflectance.eval(sp.uv),
            eta: 1.0,
            delta: false,
        })
    }

    fn eval(&self, sp: &ShadingPoint, wi: DVec3, wo: DVec3) -> Rgb {
        if wi.z > 0.0 && wo.z > 0.0 {
            self.reflectance.eval(sp.uv) * (FRAC_1_PI * wo.z)
        } else {
            Rgb::ZERO
        }
    }

    fn pdf(&self, _sp: &ShadingPoint, wi: DVec3, wo: DVec3) -> f64 {
        if wi.z > 0.0 {
            warp::cosine_hemisphere_pdf(wo)
        } else {
            0.0
        }
    }

    fn albedo(&self, sp: &ShadingPoint) -> Rgb {
        self.reflectance.eval(sp.uv)
    }
}
