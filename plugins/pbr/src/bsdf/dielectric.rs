//! Mitsuba's `dielectric`: a smooth interface between two dielectrics (glass, water), which
//! reflects or refracts by Fresnel's equations, from either side.

use std::sync::Arc;

use raystage_core::validate::{InField, Invalid};
use raystage_core::{DVec2, DVec3, Rgb, Validate};
use serde::{Deserialize, Serialize};

use super::conductor::one;
use super::{
    Bsdf, BsdfComponent, BsdfFlags, BsdfSample, BuildContext, ShadingPoint, fresnel, reflect,
};
use crate::texture::{ColorSource, Spectrum};

/// Smooth dielectric component: an interface between an interior of index `int_ior` (on the
/// side the normal points away from) and an exterior of index `ext_ior`. A path picks
/// reflection or refraction with the Fresnel reflectance as probability, so each sample's
/// weight is `specular_reflectance`, or `specular_transmittance` divided by the square of
/// the relative index crossed (radiance is compressed into a smaller solid angle entering a
/// denser medium; Mitsuba's radiance mode).
///
/// ```ron
/// { "Sphere": (center: (0, 0, 1), radius: 1), "Dielectric": (int_ior: 1.33) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dielectric {
    /// Interior index of refraction (Mitsuba's default: BK7 glass, 1.5046).
    #[serde(default = "bk7")]
    pub int_ior: f64,
    /// Exterior index of refraction (Mitsuba's default: air, 1.000277).
    #[serde(default = "air")]
    pub ext_ior: f64,
    /// A factor on reflection (default 1; physically, keep it at most 1).
    #[serde(default = "one")]
    pub specular_reflectance: Spectrum,
    /// A factor on transmission (default 1).
    #[serde(default = "one")]
    pub specular_transmittance: Spectrum,
}

pub(crate) fn bk7() -> f64 {
    1.5046
}

pub(crate) fn air() -> f64 {
    1.000_277
}

impl Default for Dielectric {
    fn default() -> Self {
        Self {
            int_ior: bk7(),
            ext_ior: air(),
            specular_reflectance: one(),
            specular_transmittance: one(),
        }
    }
}

pub use raystage_core::named_materials::{NAMED_IORS, named_ior};

/// `Err` unless `ior` is a finite index > 0.
pub(crate) fn check_ior(field: &'static str, ior: f64) -> Result<(), Invalid> {
    if ior.is_finite() && ior > 0.0 {
        Ok(())
    } else {
        Err(Invalid::field(
            field,
            format!("an index of refraction must be a finite number > 0, got {ior}"),
        ))
    }
}

/// The checks of an interface's parameters (`Dielectric`, `ThinDielectric`).
pub(crate) fn validate_interface(
    int_ior: f64,
    ext_ior: f64,
    specular_reflectance: &Spectrum,
    specular_transmittance: &Spectrum,
) -> Result<(), Invalid> {
    check_ior("int_ior", int_ior)?;
    check_ior("ext_ior", ext_ior)?;
    specular_reflectance
        .validate(None)
        .in_field("specular_reflectance")?;
    specular_transmittance
        .validate(None)
        .in_field("specular_transmittance")
}

impl Validate for Dielectric {
    fn validate(&self) -> Result<(), Invalid> {
        validate_interface(
            self.int_ior,
            self.ext_ior,
            &self.specular_reflectance,
            &self.specular_transmittance,
        )
    }
}

impl BsdfComponent for Dielectric {
    fn build(&self, cx: &mut BuildContext<'_>) -> Result<Arc<dyn Bsdf>, String> {
        self.validate()?;
        Ok(Arc::new(DielectricBsdf::new(
            self.int_ior / self.ext_ior,
            self.specular_reflectance.build(cx.textures)?,
            self.specular_transmittance.build(cx.textures)?,
        )))
    }
}

/// The built BSDF.
#[derive(Debug)]
pub struct DielectricBsdf {
    eta: f64,
    specular_reflectance: ColorSource,
    specular_transmittance: ColorSource,
}

impl DielectricBsdf {
    /// A smooth interface of relative index `eta` (interior over exterior).
    #[must_use]
    pub fn new(
        eta: f64,
        specular_reflectance: ColorSource,
        specular_transmittance: ColorSource,
    ) -> Self {
        Self {
            eta,
            specular_reflectance,
            specular_transmittance,
        }
    }
}

impl Bsdf for DielectricBsdf {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            smooth: false,
            delta: true,
        }
    }

    fn sample(&self, sp: &ShadingPoint, wi: DVec3, u1: f64, _u2: DVec2) -> Option<BsdfSample> {
        // Exactly in the plane, both lobes degenerate to the plane itself.
        if !(wi.z.abs() > 0.0) {
            return None;
        }
        let f = fresnel::dielectric(wi.z, self.eta);
        // Strict: r = 0 never reflects and r = 1 (total internal reflection) always does.
        if u1 < f.r {
            Some(BsdfSample {
                wo: reflect(wi),
                pdf: f.r,
                weight: self.specular_reflectance.eval(sp.uv),
                eta: 1.0,
                delta: true,
            })
        } else {
            let t = 1.0 - f.r;
            if !(t > 0.0) {
                return None;
            }
            let wo = fresnel::refract(wi, f.cos_t, f.eta_ti).normalize();
            Some(BsdfSample {
                wo,
                pdf: t,
                weight: self.specular_transmittance.eval(sp.uv) * (f.eta_ti * f.eta_ti),
                eta: f.eta_it,
                delta: true,
            })
        }
    }

    fn eval(&self, _sp: &ShadingPoint, _wi: DVec3, _wo: DVec3) -> Rgb {
        Rgb::ZERO
    }

    fn pdf(&self, _sp: &ShadingPoint, _wi: DVec3, _wo: DVec3) -> f64 {
        0.0
    }

    fn albedo(&self, sp: &ShadingPoint) -> Rgb {
        self.specular_transmittance.eval(sp.uv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_and_names() {
        assert!(Dielectric::default().validate().is_ok());
        for bad in [0.0, -1.5, f64::NAN, f64::INFINITY] {
            let d = Dielectric {
                int_ior: bad,
                ..Dielectric::default()
            };
            assert_eq!(d.validate().unwrap_err().field, Some("int_ior"), "{bad}");
        }
        assert_eq!(named_ior("bk7"), Some(bk7()));
        assert_eq!(named_ior("air"), Some(air()));
        assert_eq!(named_ior("glass"), None);
        let d: Dielectric = ron::from_str("(int_ior: 1.33, ext_ior: 1.0)").unwrap();
        assert_eq!(d.int_ior, 1.33);
        assert!(ron::from_str::<Dielectric>("(eta: 1.33)").is_err());
    }
}
