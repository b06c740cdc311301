//! `<bsdf>` and `<texture>` plugins as raystage's BSDF components and texture values.

use glam::DVec3;

use crate::convert::{Components, Cx, Kids};
use crate::error::{ErrorKind, MitsubaError};
use crate::plugin::{Object, Reader};
use crate::ron::{fields, num, string, transform, vec3};

/// BSDF types the subset reads.
pub(crate) const BSDFS: &str =
    "diffuse, twosided, conductor, roughconductor, dielectric, thindielectric";

/// Texture types the subset reads.
const TEXTURES: &str = "bitmap, checkerboard";

/// The components of a BSDF object.
pub(crate) fn bsdf(cx: &Cx<'_, '_>, obj: &Object<'_>) -> Result<Components, MitsubaError> {
    let mut r = Reader::new(cx.src, obj);
    let mut kids = Kids::new(obj);
    let out = match obj.ty {
        "diffuse" => {
            let refl = cx.spectrum(&mut r, &mut kids, "reflectance", Some(1.0))?;
            let f = refl.map(|s| vec![("reflectance", s)]).unwrap_or_default();
            vec![("Diffuse", fields(&f))]
        }
        "twosided" => {
            let inner = kids.take_class_in(cx, "bsdf");
            let inner = match inner.as_slice() {
                [one] => cx.resolve(one, "bsdf")?,
                [] => {
                    return Err(obj.error(
                        cx.src,
                        ErrorKind::InvalidValue,
                        "<bsdf type=\"twosided\"> needs a nested BSDF",
                        None,
                    ));
                }
                [_, second, ..] => {
                    return Err(cx.child_error(
                        second,
                        ErrorKind::Unsupported,
                        "a twosided BSDF with a different BSDF on each side is not supported",
                        Some("nest one BSDF: it is used on both sides".into()),
                    ));
                }
            };
            let mut c = bsdf(cx, inner)?;
            if c.iter().any(|(n, _)| *n == "TwoSided") {
                return Err(inner.error(
                    cx.src,
                    ErrorKind::Unsupported,
                    "a twosided BSDF inside a twosided BSDF",
                    None,
                ));
            }
            if matches!(inner.ty, "dielectric" | "thindielectric") {
                return Err(inner.error(
                    cx.src,
                    ErrorKind::Unsupported,
                    format!(
                        "{} is already two-sided: it cannot be wrapped in twosided",
                        inner.describe()
                    ),
                    None,
                ));
            }
            c.push(("TwoSided", "()".into()));
            c
        }
        "conductor" => vec![("Conductor", fields(&conductor(cx, &mut r, &mut kids)?))],
        "roughconductor" => {
            let mut f = vec![("alpha", num(alpha(cx, &mut r)?))];
            let distribution = r.choice("distribution", &["ggx", "beckmann"])?;
            if distribution != Some("ggx") {
                return Err(obj.error(
                    cx.src,
                    ErrorKind::Unsupported,
                    format!(
                        "{} with the {} microfacet distribution is not supported",
                        obj.describe(),
                        if distribution.is_some() {
                            "beckmann"
                        } else {
                            "default (beckmann)"
                        }
                    ),
                    Some("add <string name=\"distribution\" value=\"ggx\"/>".into()),
                ));
            }
            if let Some(false) = r.bool("sample_visible")? {
                return Err(obj.error(
                    cx.src,
                    ErrorKind::Unsupported,
                    "sample_visible = false is not supported (raystage samples visible normals)",
                    None,
                ));
            }
            f.extend(conductor(cx, &mut r, &mut kids)?);
            f.push(("distribution", "GGX".into()));
            vec![("RoughConductor", fields(&f))]
        }
        "dielectric" | "thindielectric" => {
            let int = ior(cx, &mut r, "int_ior", 1.5046)?;
            let ext = ior(cx, &mut r, "ext_ior", 1.000277)?;
            let name = if obj.ty == "dielectric" {
                "Dielectric"
            } else {
                "ThinDielectric"
            };
            vec![(
                name,
                fields(&[("int_ior", num(int)), ("ext_ior", num(ext))]),
            )]
        }
        other => {
            return Err(obj.error(
                cx.src,
                ErrorKind::UnknownPlugin,
                format!("<bsdf type=\"{other}\"> is not supported"),
                Some(format!("supported BSDFs: {BSDFS}")),
            ));
        }
    };
    r.finish()?;
    kids.finish(cx)?;
    Ok(out)
}

/// `material`, or `eta` and `k` (Mitsuba's default: `none`, a perfect mirror: eta 0, k 1),
/// and `specular_reflectance`.
fn conductor(
    cx: &Cx<'_, '_>,
    r: &mut Reader<'_, '_>,
    kids: &mut Kids<'_, '_>,
) -> Result<Vec<(&'static str, String)>, MitsubaError> {
    // Mitsuba's named conductors, `none` being a perfect mirror.
    let names: Vec<&str> = std::iter::once("none")
        .chain(
            raystage_core::named_materials::CONDUCTORS
                .iter()
                .map(|c| c.0),
        )
        .collect();
    let material = r.choice("material", &names)?;
    let eta = cx.color(r, "eta")?;
    let k = cx.color(r, "k")?;
    let mut f = Vec::new();
    match material {
        Some(m) if eta.is_some() || k.is_some() => {
            return Err(r.obj.error(
                cx.src,
                ErrorKind::InvalidValue,
                format!(
                    "{} has both `material` (`{m}`) and `eta`/`k`",
                    r.obj.describe()
                ),
                Some("give either a material or eta and k, as Mitsuba requires".into()),
            ));
        }
        Some(m) if m != "none" => f.push(("material", string(m))),
        _ => {
            f.push(("eta", vec3(eta.unwrap_or(DVec3::ZERO))));
            f.push(("k", vec3(k.unwrap_or(DVec3::ONE))));
        }
    }
    if let Some(s) = cx.spectrum(r, kids, "specular_reflectance", None)? {
        f.push(("specular_reflectance", s));
    }
    Ok(f)
}

/// `alpha`, or equal `alpha_u` and `alpha_v` (Mitsuba's default 0.1).
fn alpha(cx: &Cx<'_, '_>, r: &mut Reader<'_, '_>) -> Result<f64, MitsubaError> {
    let a = r.float("alpha")?;
    let u = r.float("alpha_u")?;
    let v = r.float("alpha_v")?;
    let value = match (a, u, v) {
        (Some(a), None, None) => a,
        (None, None, None) => 0.1,
        (None, Some(u), Some(v)) if u == v => u,
        (None, Some(_), Some(_)) => {
            return Err(r.obj.error(
                cx.src,
                ErrorKind::Unsupported,
                "anisotropic roughness (alpha_u != alpha_v) is not supported",
                Some("give one `alpha`".into()),
            ));
        }
        _ => {
            return Err(r.obj.error(
                cx.src,
                ErrorKind::InvalidValue,
                "give either `alpha` or both `alpha_u` and `alpha_v`",
                None,
            ));
        }
    };
    if !(value > 0.0) {
        return Err(r.obj.error(
            cx.src,
            ErrorKind::InvalidValue,
            format!("roughness alpha must be > 0, got {value}"),
            None,
        ));
    }
    Ok(value)
}

/// An index of refraction: a `<float>` or one of Mitsuba's names.
fn ior(
    cx: &Cx<'_, '_>,
    r: &mut Reader<'_, '_>,
    name: &'static str,
    default: f64,
) -> Result<f64, MitsubaError> {
    let Some(p) = r.get(name) else {
        return Ok(default);
    };
    let v = match &p.value {
        crate::plugin::Value::Float(v) => *v,
        crate::plugin::Value::Int(v) => *v as f64,
        crate::plugin::Value::Str(s) => match raystage_core::named_materials::named_ior(s) {
            Some(v) => v,
            None => {
                let names: Vec<&str> = raystage_core::named_materials::NAMED_IORS
                    .iter()
                    .map(|(n, _)| *n)
                    .collect();
                return Err(r
                    .invalid(p, format!("unknown index of refraction `{s}`"))
                    .with_help(format!("a <float>, or one of: {}", names.join(", "))));
            }
        },
        _ => return Err(r.wrong_type(p, "a <float> or a <string>")),
    };
    if !(v > 0.0) {
        return Err(r.invalid(p, format!("an index of refraction must be > 0, got {v}")));
    }
    let _ = cx;
    Ok(v)
}

/// A texture as a raystage `Spectrum` value (`Bitmap(..)` or `Checkerboard(..)`).
pub(crate) fn texture(cx: &Cx<'_, '_>, obj: &Object<'_>) -> Result<String, MitsubaError> {
    let mut r = Reader::new(cx.src, obj);
    let kids = Kids::new(obj);
    let out = match obj.ty {
        "bitmap" => {
            let Some((file, p)) = r.string("filename")? else {
                return Err(obj.error(
                    cx.src,
                    ErrorKind::InvalidValue,
                    "<texture type=\"bitmap\"> needs a `filename`",
                    None,
                ));
            };
            let mut f = vec![("path", string(&cx.file(file, p, "bitmap image")?))];
            if r.bool("raw")? == Some(true) {
                f.push(("raw", "true".into()));
            }
            if r.choice("filter_type", &["bilinear", "nearest"])? == Some("nearest") {
                f.push(("filter", "Nearest".into()));
            }
            r.choice("wrap_mode", &["repeat"])?;
            if let Some(t) = r.transform("to_uv")? {
                f.push(("to_uv", transform(&t)));
            }
            format!("Bitmap({})", fields(&f))
        }
        "checkerboard" => {
            let c0 = cx.color(&mut r, "color0")?.unwrap_or(DVec3::splat(0.4));
            let c1 = cx.color(&mut r, "color1")?.unwrap_or(DVec3::splat(0.2));
            let mut f = vec![("color0", vec3(c0)), ("color1", vec3(c1))];
            if let Some(t) = r.transform("to_uv")? {
                f.push(("to_uv", transform(&t)));
            }
            format!("Checkerboard({})", fields(&f))
        }
        other => {
            return Err(obj.error(
                cx.src,
                ErrorKind::UnknownPlugin,
                format!("<texture type=\"{other}\"> is not supported"),
                Some(format!("supported textures: {TEXTURES}")),
            ));
        }
    };
    r.finish()?;
    kids.finish(cx)?;
    Ok(out)
}
