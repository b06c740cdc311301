//! Mitsuba's `conductor`: a smooth metal, a perfect mirror weighted by the conductor Fresnel
//! reflectance of a complex index of refraction per RGB channel.

use std::sync::Arc;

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

/// Mitsuba 3's named conductors with the RGB `eta` and `k` its `scalar_rgb` variant derives
/// from their spectra (read from `mi.load_dict({'type': 'conductor', 'material': name})`).
#[rustfmt::skip]
pub const CONDUCTORS: &[(&str, [f64; 3], [f64; 3])] = &[
    ("Ag", [0.155276194, 0.116727956, 0.138387635], [4.82835436, 3.12222242, 2.14690113]),
    ("Al", [1.65750086, 0.880404711, 0.521244466], [9.22381115, 6.26950216, 4.83700418]),
    ("AlAs", [3.6052959, 3.23293781, 2.21631861], [0.000679437304, 0.0, 0.00751270913]),
    ("AlAs_palik", [3.6052959, 3.23293781, 2.21631861], [0.000679437304, 0.0, 0.00751270913]),
    ("AlSb", [0.0, 4.13937473, 4.6692543], [0.0, 0.094009079, 1.30057001]),
    ("AlSb_palik", [0.0, 4.13937473, 4.6692543], [0.0, 0.094009079, 1.30057001]),
    ("Au", [0.143035978, 0.375307083, 1.44204533], [3.98299694, 2.38555646, 1.60335922]),
    ("Be", [4.18501234, 3.18502927, 2.78406119], [3.83546591, 3.0101223, 2.868994]),
    ("Be_palik", [4.18501234, 3.18502927, 2.78406119], [3.83546591, 3.0101223, 2.868994]),
    ("Cr", [4.36966753, 2.91650534, 1.6549046], [5.20654678, 4.23130608, 3.75469875]),
    ("CsI", [2.14489961, 1.70231891, 1.66242719], [0.0, 0.0, 0.0]),
    ("CsI_palik", [2.14489961, 1.70231891, 1.66242719], [0.0, 0.0, 0.0]),
    ("Cu", [0.201005474, 0.923749506, 1.10221541], [3.91326213, 2.45304513, 2.14208984]),
    ("Cu2O", [3.55177259, 2.94986963, 2.7518754], [0.114207022, 0.19389686, 0.606133878]),
    ("Cu2O_palik", [3.55177259, 2.94986963, 2.7518754], [0.114207022, 0.19389686, 0.606133878]),
    ("CuO", [3.24754095, 2.44780517, 2.21021962], [0.521089554, 0.570030749, 0.722178936]),
    ("CuO_palik", [3.24754095, 2.44780517, 2.21021962], [0.521089554, 0.570030749, 0.722178936]),
    ("Cu_palik", [0.213228509, 0.919715405, 1.10241079], [3.92187333, 2.45733166, 2.13658404]),
    ("Hg", [2.39893866, 1.44002795, 0.909570396], [6.32758713, 4.37192488, 3.42176366]),
    ("HgTe", [4.77903986, 3.23119617, 2.65990114], [1.63161266, 1.58081043, 1.72928739]),
    ("HgTe_palik", [4.77903986, 3.23119617, 2.65990114], [1.63161266, 1.58081043, 1.72928739]),
    ("Hg_palik", [2.39893866, 1.44002795, 0.909570396], [6.32758713, 4.37192488, 3.42176366]),
    ("Ir", [3.0862999, 2.08219051, 1.61791456], [5.59215307, 4.06708813, 3.26731205]),
    ("Ir_palik", [3.0862999, 2.08219051, 1.61791456], [5.59215307, 4.06708813, 3.26731205]),
    ("K", [0.0640431866, 0.0464097671, 0.0381849147], [2.10419965, 1.34894001, 0.913125873]),
    ("K_palik", [0.0640431866, 0.0464097671, 0.0381849147], [2.10419965, 1.34894001, 0.913125873]),
    ("Li", [0.265790939, 0.195618317, 0.220948622], [3.54015493, 2.31112337, 1.66860723]),
    ("Li_palik", [0.265790939, 0.195618317, 0.220948622], [3.54015493, 2.31112337, 1.66860723]),
    ("MgO", [2.08958387, 1.65072346, 1.59487903], [4.33269523e-12, 0.0, 2.49864573e-11]),
    ("MgO_palik", [2.08958387, 1.65072346, 1.59487903], [4.33269523e-12, 0.0, 2.49864573e-11]),
    ("Mo", [4.48397398, 3.52513075, 2.77631044], [4.11143732, 3.42082691, 3.15060735]),
    ("Mo_palik", [4.48397398, 3.52513075, 2.77631044], [4.11143732, 3.42082691, 3.15060735]),
    ("Na_palik", [0.0602693558, 0.0561409481, 0.061988432], [3.17927337, 2.11249042, 1.57904112]),
    ("Nb", [3.42007399, 2.79009318, 2.39562941], [3.44139457, 2.73766613, 2.57974577]),
    ("Nb_palik", [3.42007399, 2.79009318, 2.39562941], [3.44139457, 2.73766613, 2.57974577]),
    ("Ni_palik", [2.36730456, 1.66337311, 1.46707809], [4.49881172, 3.05015302, 2.3454392]),
    ("Rh", [2.5857935, 1.86021638, 1.55426335], [6.78226042, 4.70298719, 3.97607303]),
    ("Rh_palik", [2.5857935, 1.86021638, 1.55426335], [6.78226042, 4.70298719, 3.97607303]),
    ("Se", [4.05831146, 2.84293509, 2.82085347], [0.75404954, 0.63844353, 0.521807551]),
    ("Se-e", [5.72284889, 4.1657362, 4.08133841], [0.871136308, 1.10515749, 1.56532025]),
    ("Se-e_palik", [5.72284889, 4.1657362, 4.08133841], [0.871136308, 1.10515749, 1.56532025]),
    ("Se_palik", [4.05831146, 2.84293509, 2.82085347], [0.75404954, 0.63844353, 0.521807551]),
    ("SiC", [3.17234159, 2.52597165, 2.47937059], [7.53766358e-07, 0.0, 1.01925307e-05]),
    ("SiC_palik", [3.17234159, 2.52597165, 2.47937059], [7.53766358e-07, 0.0, 1.01925307e-05]),
    ("SnTe", [4.52424955, 1.98164499, 1.2815913], [0.0, 0.0, 0.0]),
    ("SnTe_palik", [4.52424955, 1.98164499, 1.2815913], [0.0, 0.0, 0.0]),
    ("Ta", [2.06272101, 2.39293885, 2.62792873], [2.40835977, 1.74148643, 1.9470278]),
    ("Ta_palik", [2.06272101, 2.39293885, 2.62792873], [2.40835977, 1.74148643, 1.9470278]),
    ("Te", [7.39023352, 4.48210478, 2.63710594], [3.25602221, 3.52705884, 3.29205418]),
    ("Te-e", [7.50890684, 4.29642868, 2.36998773], [5.58392859, 4.94720507, 3.99759221]),
    ("Te-e_palik", [7.50890684, 4.29642868, 2.36998773], [5.58392859, 4.94720507, 3.99759221]),
    ("Te_palik", [7.39023352, 4.48210478, 2.63710594], [3.25602221, 3.52705884, 3.29205418]),
    ("ThF4", [1.83071363, 1.44222856, 1.38764763], [0.0, 0.0, 0.0]),
    ("ThF4_palik", [1.83071363, 1.44222856, 1.38764763], [0.0, 0.0, 0.0]),
    ("TiC", [3.70052838, 2.83742213, 2.58228707], [3.26563501, 2.3515892, 2.17279053]),
    ("TiC_palik", [3.70052838, 2.83742213, 2.58228707], [3.26563501, 2.3515892, 2.17279053]),
    ("TiN", [1.64844966, 1.15051603, 1.37982345], [3.36832809, 1.94349813, 1.10206771]),
    ("TiN_palik", [1.64844966, 1.15051603, 1.37982345], [3.36832809, 1.94349813, 1.10206771]),
    ("TiO2", [3.45660996, 2.80173588, 2.90517497], [0.000105264837, 0.0, 0.00065288652]),
    ("TiO2-e", [3.10656452, 2.51316833, 2.58244443], [2.97516053e-05, 0.0, 0.000182698088]),
    ("TiO2-e_palik", [3.10656452, 2.51316833, 2.58244443], [2.97516053e-05, 0.0, 0.000182698088]),
    ("TiO2_palik", [3.45660996, 2.80173588, 2.90517497], [0.000105264837, 0.0, 0.00065288652]),
    ("VC", [3.65756607, 2.75273609, 2.53267193], [3.06830072, 2.19868731, 1.9631927]),
    ("VC_palik", [3.65756607, 2.75273609, 2.53267193], [3.06830072, 2.19868731, 1.9631927]),
    ("VN", [2.86560225, 2.11918902, 1.94009113], [3.03224254, 2.05611563, 1.6163063]),
    ("VN_palik", [2.86560225, 2.11918902, 1.94009113], [3.03224254, 2.05611563, 1.6163063]),
    ("V_palik", [4.27758217, 3.51294875, 2.76107144], [3.49130082, 2.88945484, 3.11152196]),
    ("W", [4.37081671, 3.30024648, 2.99840736], [3.50064063, 2.6048739, 2.27323318]),
    ("a-C", [2.94404578, 2.22713637, 1.9681617], [0.887464881, 0.799298525, 0.815289974]),
    ("d-C", [2.70871973, 2.31882572, 2.22889757], [0.0, 0.0, 0.0]),
    ("d-C_palik", [2.70871973, 2.31882572, 2.22889757], [0.0, 0.0, 0.0]),
];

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
