//! Mitsuba's `thindielectric`: a thin slab of dielectric (a window pane), which reflects
//! with the slab's total reflectance and lets the rest pass straight through.

use std::sync::Arc;

use raystage_core::validate::Invalid;
use raystage_core::{DVec2, DVec3, Rgb, Validate};
use serde::{Deserialize, Serialize};

use super::conductor::one;
use super::dielectric::{air, bk7};
use super::{
    Bsdf, BsdfComponent, BsdfFlags, BsdfSample, BuildContext, ShadingPoint, fresnel, reflect,
};
use crate::texture::{ColorSource, Spectrum};

/// Thin dielectric component: a slab of index `int_ior` in a medium of index `ext_ior`,
/// infinitely thin, the same from both sides. Light bouncing inside the slab sums to a
/// reflectance `R' = R + T^2 R / (1 - R^2) = 2 R / (1 + R)` (`R` the single-interface Fresnel
/// reflectance, `T = 1 - R`); the remaining `1 - R'` passes undeflected. A path picks one
/// with these probabilities, so the weights are `specular_reflectance` and
/// `specular_transmittance`.
///
/// ```ron
/// { "Rectangle": (), "ThinDielectric": (int_ior: 1.5) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThinDielectric {
    /// Index of refraction of the slab (Mitsuba's default: BK7 glass, 1.5046).
    #[serde(default = "bk7")]
    pub int_ior: f64,
    /// Index of refraction around it (Mitsuba's default: air, 1.000277).
    #[serde(default = "air")]
    pub ext_ior: f64,
    /// A factor on reflection (default 1).
    #[serde(default = "one")]
    pub specular_reflectance: Spectrum,
    /// A factor on transmission (default 1).
    #[serde(default = "one")]
    pub specular_transmittance: Spectrum,
}

impl Default for ThinDielectric {
    fn default() -> Self {
        Self {
            int_ior: bk7(),
            ext_ior: air(),
            specular_reflectance: one(),
            specular_transmittance: one(),
        }
    }
}

impl Validate for ThinDielectric {
    fn validate(&self) -> Result<(), Invalid> {
        super::dielectric::validate_interface(
            self.int_ior,
            self.ext_ior,
            &self.specular_reflectance,
            &self.specular_transmittance,
        )
    }
}

impl BsdfComponent for ThinDielectric {
    fn build(&self, cx: &mut BuildContext<'_>) -> Result<Arc<dyn Bsdf>, String> {
        self.validate()?;
        Ok(Arc::new(ThinDielectricBsdf::new(
            self.int_ior / self.ext_ior,
            self.specular_reflectance.build(cx.textures)?,
            self.specular_transmittance.build(cx.textures)?,
        )))
    }
}

/// The built BSDF.
#[derive(Debug)]
pub struct ThinDielectricBsdf {
    eta: f64,
    specular_reflectance: ColorSource,
    specular_transmittance: ColorSource,
}

impl ThinDielectricBsdf {
    /// A thin slab of relative index `eta` (slab over surroundings).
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

    /// The slab's total reflectance `R'` for a direction at cosine `cos_i` to the normal.
    #[must_use]
    pub fn reflectance(&self, cos_i: f64) -> f64 {
        // Entering the slab from either side sees the same interface (no total internal
        // reflection: the inner interface is crossed at the refracted angle).
        let r = fresnel::dielectric(cos_i.abs(), self.eta).r;
        // R + T^2 R / (1 - R^2) with T = 1 - R, simplified; 1 at r = 1.
        2.0 * r / (1.0 + r)
    }
}

impl Bsdf for ThinDielectricBsdf {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            smooth: false,
            delta: true,
        }
    }

    fn sample(&self, sp: &ShadingPoint, wi: DVec3, u1: f64, _u2: DVec2) -> Option<BsdfSample> {
        if !(wi.z.abs() > 0.0) {
            return None;
        }
        let r = self.reflectance(wi.z);
        if u1 < r {
            Some(BsdfSample {
                wo: reflect(wi),
                pdf: r,
                weight: self.specular_reflectance.eval(sp.uv),
                eta: 1.0,
                delta: true,
            })
        } else {
            let t = 1.0 - r;
            if !(t > 0.0) {
                return None;
            }
            Some(BsdfSample {
                wo: -wi,
                pdf: t,
                weight: self.specular_transmittance.eval(sp.uv),
                eta: 1.0,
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
    fn slab_reflectance_is_the_geometric_series() {
        let b = ThinDielectricBsdf::new(
            1.5,
            ColorSource::Constant(Rgb::ONE),
            ColorSource::Constant(Rgb::ONE),
        );
        for c in [1.0f64, 0.5, 0.05, -0.3] {
            let r = fresnel::dielectric(c.abs(), 1.5).r;
            let t = 1.0 - r;
            let series: f64 = r + (0..200).map(|n| t * t * r.powi(2 * n + 1)).sum::<f64>();
            assert!((b.reflectance(c) - series).abs() < 1e-14, "{c}");
        }
        assert!(ron::from_str::<ThinDielectric>("(int_ior: 1.5)").is_ok());
        assert!(
            ThinDielectric {
                ext_ior: 0.0,
                ..ThinDielectric::default()
            }
            .validate()
            .is_err()
        );
    }
}
