//! Mitsuba's `conductor`: a smooth metal, a perfect mirror weighted by the conductor Fresnel
//! reflectance of a complex index of refraction per RGB channel.

use std::sync::Arc;

pub use raystage_core::named_materials::CONDUCTORS;

use raystage_core::validate::{InField, Invalid};
use raystage_core::{DVec2, DVec3, Rgb, Validate};
use serde::{Deserialize, Serialize};

use super::{
    Bsdf, BsdfComponent, BsdfFlags, BsdfSample, BuildContext, ShadingPoint, fresnel, reflect,
};
use crate::texture::{ColorSource, Spectrum};

/// Smooth conductor component: mirror reflection of `specular_reflectance` times the Fresnel
/// reflectance of the complex index `eta + i k` (relative to the exterior), one-sided.
///
/// Give either `eta` and `k`, or a `material` preset (Mitsuba's named conductors, by the RGB
/// values its `scalar_rgb` variant uses: `"Au"`, `"Ag"`, `"Al"`, `"Cu"`, `"Cr"`, ... see
/// [`CONDUCTORS`]), not both. With neither, or `material: "none"`, it is Mitsuba's default
/// perfect mirror (`eta` 0, `k` 1).
///
/// ```ron
/// { "Sphere": (center: (0, 0, 1), radius: 1), "Conductor": (material: "Au") }
/// { "Rectangle": (), "Conductor": (eta: (0.2, 0.92, 1.1), k: (3.9, 2.45, 2.14)) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Conductor {
    /// Real part of the index of refraction per channel (default 0, or the preset's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eta: Option<Rgb>,
    /// Imaginary part (absorption) per channel (default 1, or the preset's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k: Option<Rgb>,
    /// A named conductor of [`CONDUCTORS`], or `"none"` for a perfect mirror.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    /// A factor on the reflectance (Mitsuba's default 1; physically, keep it at most 1).
    #[serde(default = "one")]
    pub specular_reflectance: Spectrum,
}

impl Default for Conductor {
    fn default() -> Self {
        Self {
            eta: None,
            k: None,
            material: None,
            specular_reflectance: one(),
        }
    }
}

pub(crate) fn one() -> Spectrum {
    Spectrum::Rgb(Rgb::ONE)
}

/// The complex index of refraction `(eta, k)` of Mitsuba's named conductor `name`, `"none"`
/// being the perfect mirror.
#[must_use]
pub fn named_conductor(name: &str) -> Option<(Rgb, Rgb)> {
    if name == "none" {
        return Some((Rgb::ZERO, Rgb::ONE));
    }
    CONDUCTORS
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, e, k)| (Rgb::from_array(*e), Rgb::from_array(*k)))
}

/// The index `(eta, k)` that `eta`, `k` and `material` describe (Mitsuba's rules: a
/// material other than `"none"` excludes `eta` and `k`; otherwise they default to 0 and 1),
/// or why they describe none.
pub(crate) fn resolve_ior(
    eta: Option<Rgb>,
    k: Option<Rgb>,
    material: Option<&str>,
) -> Result<(Rgb, Rgb), Invalid> {
    let check = |what: &'static str, c: Rgb| crate::validate_color(what, c).in_field(what);
    if let Some(e) = eta {
        check("eta", e)?;
    }
    if let Some(kk) = k {
        check("k", kk)?;
    }
    match material {
        None | Some("none") => Ok((eta.unwrap_or(Rgb::ZERO), k.unwrap_or(Rgb::ONE))),
        Some(name) => {
            if eta.is_some() || k.is_some() {
                return Err(Invalid::field(
                    "material",
                    "give either `eta` and `k` or a `material`, not both",
                ));
            }
            named_conductor(name).ok_or_else(|| {
                let names: Vec<&str> = CONDUCTORS.iter().map(|c| c.0).collect();
                Invalid::field(
                    "material",
                    format!(
                        "unknown conductor `{name}`; known: none, {}",
                        names.join(", ")
                    ),
                )
            })
        }
    }
}

impl Validate for Conductor {
    fn validate(&self) -> Result<(), Invalid> {
        resolve_ior(self.eta, self.k, self.material.as_deref())?;
        self.specular_reflectance
            .validate(None)
            .in_field("specular_reflectance")
    }
}

impl BsdfComponent for Conductor {
    fn build(&self, cx: &mut BuildContext<'_>) -> Result<Arc<dyn Bsdf>, String> {
        let (eta, k) = resolve_ior(self.eta, self.k, self.material.as_deref())?;
        Ok(Arc::new(ConductorBsdf::new(
            eta,
            k,
            self.specular_reflectance.build(cx.textures)?,
        )))
    }
}

/// The built BSDF.
#[derive(Debug)]
pub struct ConductorBsdf {
    eta: Rgb,
    k: Rgb,
    specular_reflectance: ColorSource,
}

impl ConductorBsdf {
    /// A smooth conductor of complex index `eta + i k`, its reflection scaled by
    /// `specular_reflectance`.
    #[must_use]
    pub fn new(eta: Rgb, k: Rgb, specular_reflectance: ColorSource) -> Self {
        Self {
            eta,
            k,
            specular_reflectance,
        }
    }
}

impl Bsdf for ConductorBsdf {
    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            smooth: false,
            delta: true,
        }
    }

    fn sample(&self, sp: &ShadingPoint, wi: DVec3, _u1: f64, _u2: DVec2) -> Option<BsdfSample> {
        if !(wi.z > 0.0) {
            return None;
        }
        let weight =
            self.specular_reflectance.eval(sp.uv) * fresnel::conductor(wi.z, self.eta, self.k);
        Some(BsdfSample {
            wo: reflect(wi),
            pdf: 1.0,
            weight,
            eta: 1.0,
            delta: true,
        })
    }

    fn eval(&self, _sp: &ShadingPoint, _wi: DVec3, _wo: DVec3) -> Rgb {
        Rgb::ZERO
    }

    fn pdf(&self, _sp: &ShadingPoint, _wi: DVec3, _wo: DVec3) -> f64 {
        0.0
    }

    fn albedo(&self, sp: &ShadingPoint) -> Rgb {
        self.specular_reflectance.eval(sp.uv) * fresnel::conductor(1.0, self.eta, self.k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_and_their_rules() {
        let au = resolve_ior(None, None, Some("Au")).unwrap();
        // Mitsuba's `scalar_rgb` values, as its `traverse` prints them.
        assert!(
            (au.0 - Rgb::new(0.143036, 0.375307, 1.44205))
                .abs()
                .max_element()
                < 1e-5
        );
        assert!(
            (au.1 - Rgb::new(3.983, 2.38556, 1.60336))
                .abs()
                .max_element()
                < 1e-5
        );
        assert_eq!(
            resolve_ior(None, None, None).unwrap(),
            (Rgb::ZERO, Rgb::ONE)
        );
        let e = Rgb::new(0.2, 0.9, 1.1);
        assert_eq!(
            resolve_ior(Some(e), None, Some("none")).unwrap(),
            (e, Rgb::ONE)
        );
        assert_eq!(
            resolve_ior(Some(e), None, Some("Cu")).unwrap_err().field,
            Some("material")
        );
        let err = resolve_ior(None, None, Some("Unobtainium")).unwrap_err();
        assert!(err.message.contains("Ag, Al"), "{err}");
        assert_eq!(
            resolve_ior(Some(Rgb::new(-1.0, 0.0, 0.0)), None, None)
                .unwrap_err()
                .field,
            Some("eta")
        );
        for name in ["Ag", "Al", "Cu", "Cr"] {
            assert!(named_conductor(name).is_some(), "{name}");
        }
    }

    #[test]
    fn mirror_reflects_everything_from_the_front_only() {
        let b = ConductorBsdf::new(Rgb::ZERO, Rgb::ONE, ColorSource::Constant(Rgb::ONE));
        let sp = ShadingPoint::default();
        let wi = DVec3::new(0.6, 0.0, 0.8);
        let s = b.sample(&sp, wi, 0.5, DVec2::splat(0.5)).unwrap();
        assert!(s.delta && s.pdf == 1.0 && s.wo == DVec3::new(-0.6, 0.0, 0.8));
        assert!((s.weight - Rgb::ONE).abs().max_element() < 1e-14);
        assert!(b.sample(&sp, -wi, 0.5, DVec2::splat(0.5)).is_none());
    }
}
