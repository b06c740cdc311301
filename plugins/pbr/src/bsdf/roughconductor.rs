//! Mitsuba's `roughconductor`: a rough metal, microfacets of the GGX distribution each a
//! conductor mirror (Walter et al. 2007), with sampling of the visible normals.

use std::sync::Arc;

use raystage_core::validate::{InField, Invalid};
use raystage_core::{DVec2, DVec3, Rgb, Validate};
use serde::{Deserialize, Serialize};

use super::conductor::{one, resolve_ior};
use super::microfacet::{ALPHA_MIN, Ggx, reflect_about};
use super::{Bsdf, BsdfComponent, BsdfFlags, BsdfSample, BuildContext, ShadingPoint, fresnel};
use crate::texture::{ColorSource, Spectrum};

/// Microfacet normal distributions by Mitsuba's names; only GGX is implemented.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Distribution {
    /// Trowbridge-Reitz (GGX).
    #[default]
    #[serde(rename = "GGX")]
    Ggx,
    /// Beckmann: named so that a scene asking for it gets a clear error, not GGX instead.
    Beckmann,
}

/// Rough conductor component: the [`super::conductor::Conductor`] Fresnel reflectance on
/// GGX microfacets of roughness `alpha`, one-sided.
///
/// `eta`, `k` and `material` follow the smooth conductor's rules (Mitsuba's default is the
/// perfect mirror `eta` 0, `k` 1). `alpha` is GGX's (not squared), in `[0, 1]`; values
/// below [`ALPHA_MIN`] (1e-4, Mitsuba's floor) act as it. Mitsuba's default `distribution`
/// is `beckmann`, which is not supported: a converter must write `distribution: GGX` only
/// for scenes that ask for `ggx`. `sample_visible: false` is accepted and changes nothing
/// but noise: visible normals are always sampled.
///
/// ```ron
/// { "Sphere": (center: (0, 0, 1), radius: 1),
///   "RoughConductor": (material: "Al", alpha: 0.2, distribution: GGX) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughConductor {
    /// GGX roughness (Mitsuba's default 0.1).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Real part of the index of refraction per channel (default 0, or the preset's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta: Option<Rgb>,
    /// Imaginary part per channel (default 1, or the preset's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<Rgb>,
    /// A named conductor of [`super::conductor::CONDUCTORS`], or `"none"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// A factor on the reflectance (default 1).
    #[serde(default = "one")]
    pub specular_reflectance: Spectrum,
    /// The microfacet distribution: `GGX` (the only one implemented).
    #[serde(default)]
    pub distribution: Distribution,
    /// Sample the visible normals (always done; `false` is accepted for Mitsuba scenes).
    #[serde(default = "yes")]
    pub sample_visible: bool,
}

fn default_alpha() -> f64 {
    0.1
}

fn yes() -> bool {
    true
}

impl Default for RoughConductor {
    fn default() -> Self {
        Self {
            alpha: default_alpha(),
            eta: None,
            k: None,
            material: None,
            specular_reflectance: one(),
            distribution: Distribution::Ggx,
            sample_visible: true,
        }
    }
}

/// `Err` unless `alpha` is a roughness this crate renders: finite, in `[0, 1]` (values
/// below [`ALPHA_MIN`] are raised to it).
pub(crate) fn check_alpha(alpha: f64) -> Result<(), Invalid> {
    if alpha.is_finite() && (0.0..=1.0).contains(&alpha) {
        Ok(())
    } else {
        Err(Invalid::field(
            "alpha",
            format!(
                "alpha must be a number in [0, 1] (values below {ALPHA_MIN} act as {ALPHA_MIN}), got {alpha}"
            ),
        ))
    }
}

impl Validate for RoughConductor {
    fn validate(&self) -> Result<(), Invalid> {
        check_alpha(self.alpha)?;
        if self.distribution != Distribution::Ggx {
            return Err(Invalid::field(
                "distribution",
                "the Beckmann distribution is not supported; use GGX",
            ));
        }
        resolve_ior(self.eta, self.k, self.material.as_deref())?;
        self.specular_reflectance
            .validate(None)
            .in_field("specular_reflectance")
    }
}

impl BsdfComponent for RoughConductor {
    fn build(&self, cx: &mut BuildContext<'_>) -> Result<Arc<dyn Bsdf>, String> {
        self.validate()?;
        let (eta, k) = resolve_ior(self.eta, self.k, self.material.as_deref())?;
        Ok(Arc::new(RoughConductorBsdf::new(
            Ggx::isotropic(self.alpha),
            eta,
            k,
            self.specular_reflectance.build(cx.textures)?,
        )))
    }
}

/// The built BSDF.
#[derive(Debug)]
pub struct RoughConductorBsdf {
    ggx: Ggx,
    eta: Rgb,
    k: Rgb,
    specular_reflectance: ColorSource,
}

impl RoughConductorBsdf {
    /// A rough conductor of microfacet distribution `ggx` and complex index `eta + i k`.
    #[must_use]
    pub fn new(ggx: Ggx, eta: Rgb, k: Rgb, specular_reflectance: ColorSource) -> Self {
        Self {
            ggx,
            eta,
            k,
            specular_reflectance,
        }
    }

    /// The half vector of a reflection pair, or `None` when it is not one.
    fn half(wi: DVec3, wo: DVec3) -> Option<DVec3> {
        if !(wi.z > 0.0 && wo.z > 0.0) {
            return None;
        }
        let h = wi + wo;
        let len = h.length();
        // wo = -wi cannot happen with both above the surface, but a NaN can.
        (len > 0.0).then(|| h / len)
    }
}

impl Bsdf for RoughConductorBsdf {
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
        let m = self.ggx.sample_visible(wi, u2);
        let wo = reflect_about(wi, m).normalize();
        let dot = wi.dot(m);
        if !(wo.z > 0.0 && dot > 0.0) {
            return None;
        }
        let pdf = self.ggx.visible_pdf(wi, m) / (4.0 * dot);
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        // eval / pdf = F D G1(wi) G1(wo) / (4 wi.z) / (G1(wi) D / (4 wi.z)) = F G1(wo).
        let f = fresnel::conductor(dot, self.eta, self.k);
        let weight = self.specular_reflectance.eval(sp.uv) * f * self.ggx.g1(wo, m);
        Some(BsdfSample {
            wo,
            pdf,
            weight,
            eta: 1.0,
            delta: false,
        })
    }

    fn eval(&self, sp: &ShadingPoint, wi: DVec3, wo: DVec3) -> Rgb {
        let Some(m) = Self::half(wi, wo) else {
            return Rgb::ZERO;
        };
        let d = self.ggx.d(m);
        if !(d > 0.0) {
            return Rgb::ZERO;
        }
        let dot = wi.dot(m);
        // G1(wi) / wi.z stays finite at grazing wi, where G1 and wi.z both vanish.
        let g = self.ggx.g1_over_cos(wi, m) * self.ggx.g1(wo, m);
        let f = fresnel::conductor(dot, self.eta, self.k);
        self.specular_reflectance.eval(sp.uv) * f * (d * g * 0.25)
    }

    fn pdf(&self, _sp: &ShadingPoint, wi: DVec3, wo: DVec3) -> f64 {
        let Some(m) = Self::half(wi, wo) else {
            return 0.0;
        };
        let dot = wo.dot(m);
        if !(dot > 0.0) {
            return 0.0;
        }
        self.ggx.visible_pdf(wi, m) / (4.0 * dot)
    }

    fn albedo(&self, sp: &ShadingPoint) -> Rgb {
        self.specular_reflectance.eval(sp.uv) * fresnel::conductor(1.0, self.eta, self.k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation() {
        let ok = RoughConductor::default();
        assert!(ok.validate().is_ok());
        for alpha in [-0.1, 1.5, f64::NAN, f64::INFINITY] {
            let bad = RoughConductor {
                alpha,
                ..RoughConductor::default()
            };
            assert_eq!(bad.validate().unwrap_err().field, Some("alpha"), "{alpha}");
        }
        let beckmann = RoughConductor {
            distribution: Distribution::Beckmann,
            ..RoughConductor::default()
        };
        let e = beckmann.validate().unwrap_err();
        assert!(e.message.contains("not supported"), "{e}");
        let zero = RoughConductor {
            alpha: 0.0,
            ..RoughConductor::default()
        };
        assert!(zero.validate().is_ok());
    }

    #[test]
    fn parses_ron_with_mitsuba_names() {
        // As scene files are read: optional values written bare.
        let opts = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
        let c: RoughConductor = opts
            .from_str("(material: \"Cu\", alpha: 0.3, distribution: GGX, eta: None)")
            .unwrap();
        assert_eq!(c.material.as_deref(), Some("Cu"));
        assert_eq!(c.alpha, 0.3);
        assert!(ron::from_str::<RoughConductor>("(alpha_u: 0.3)").is_err());
        let b: RoughConductor = ron::from_str("(distribution: Beckmann)").unwrap();
        assert!(b.validate().is_err());
    }
}
