//! `<shape>` (with its BSDF and area emitter) and top-level `<emitter>`s as entities.

use glam::DVec3;
use raystage_core::transform::{Transform, TransformStep};

use crate::convert::{Components, Cx, Kids};
use crate::error::{ErrorKind, MitsubaError};
use crate::plugin::{Object, Reader};
use crate::ron::{fields, num, string, transform, vec3};

/// Shape types the subset reads.
const SHAPES: &str = "rectangle, cube, sphere, obj";

/// Emitter types the subset reads.
const EMITTERS: &str = "area (inside a <shape>), point, constant, envmap";

/// A shape's entity.
pub(crate) fn shape(cx: &Cx<'_, '_>, o: &Object<'_>) -> Result<Components, MitsubaError> {
    let mut r = Reader::new(cx.src, o);
    let mut kids = Kids::new(o);
    let mut out: Components = Vec::new();
    if let Some(id) = o.id {
        out.push(("Name", string(id)));
    }
    let to_world = r.transform("to_world")?;
    let flip = r.bool("flip_normals")?.unwrap_or(false);

    // The material first: a sphere's rotation matters only to a textured one.
    let bsdfs = kids.take_class_in(cx, "bsdf");
    let material = match bsdfs.as_slice() {
        [] => Vec::new(),
        [one] => crate::material::bsdf(cx, cx.resolve(one, "bsdf")?)?,
        [_, second, ..] => {
            return Err(cx.child_error(
                second,
                ErrorKind::Unsupported,
                "a second BSDF in a <shape>",
                None,
            ));
        }
    };
    let textured = material
        .iter()
        .any(|(_, v)| v.contains("Bitmap(") || v.contains("Checkerboard("));

    let placed = |name: &'static str, extra: Vec<(&'static str, String)>| {
        let mut f = extra;
        if let Some(t) = &to_world {
            f.push(("to_world", transform(t)));
        }
        if flip {
            f.push(("flip_normals", "true".into()));
        }
        (name, fields(&f))
    };
    match o.ty {
        "rectangle" => out.push(placed("Rectangle", Vec::new())),
        "cube" => out.push(placed("Cube", Vec::new())),
        "obj" => {
            let Some((file, p)) = r.string("filename")? else {
                return Err(o.error(
                    cx.src,
                    ErrorKind::InvalidValue,
                    "<shape type=\"obj\"> needs a `filename`",
                    None,
                ));
            };
            let path = cx.file(file, p, "mesh")?;
            let face_normals = r.bool("face_normals")?.unwrap_or(false);
            if r.bool("flip_tex_coords")? == Some(false) {
                let p = r.get("flip_tex_coords").expect("read");
                return Err(r.invalid(
                    p,
                    "flip_tex_coords = false is not supported (raystage reads OBJ texture \
                     coordinates as Mitsuba's default does)",
                ));
            }
            let mut f = vec![("path", string(&path))];
            if face_normals {
                f.push(("smooth", "false".into()));
            } else {
                // Mitsuba computes missing vertex normals weighted by angle (probed).
                f.push(("vertex_normals", "Angle".into()));
            }
            out.push(placed("Mesh", f));
        }
        "sphere" => {
            let center = r.point("center")?.unwrap_or(DVec3::ZERO);
            let radius = r.float("radius")?.unwrap_or(1.0);
            if !(radius > 0.0) {
                let p = r.get("radius").expect("read");
                return Err(r.invalid(p, format!("radius must be > 0, got {radius}")));
            }
            if flip {
                let p = r.get("flip_normals").expect("read");
                return Err(r.invalid(
                    p,
                    "flip_normals on a sphere is not supported (raystage's sphere has no \
                     inside-out form)",
                ));
            }
            let (c, radius) = fold_sphere(cx, &r, o, center, radius, to_world.as_ref(), textured)?;
            out.push((
                "Sphere",
                fields(&[("center", vec3(c)), ("radius", num(radius))]),
            ));
        }
        other => {
            return Err(o.error(
                cx.src,
                ErrorKind::UnknownPlugin,
                format!("<shape type=\"{other}\"> is not supported"),
                Some(format!("supported shapes: {SHAPES}")),
            ));
        }
    }
    out.extend(material);

    let emitters = kids.take_class_in(cx, "emitter");
    match emitters.as_slice() {
        [] => {}
        [one] => {
            let e = cx.resolve(one, "emitter")?;
            if e.ty != "area" {
                return Err(e.error(
                    cx.src,
                    ErrorKind::Unsupported,
                    format!("{} cannot be attached to a shape", e.describe()),
                    Some(
                        "a shape takes an area emitter; point, constant and envmap emitters \
                          go directly inside <scene>"
                            .into(),
                    ),
                ));
            }
            let mut er = Reader::new(cx.src, e);
            let radiance = cx.color(&mut er, "radiance")?.unwrap_or(DVec3::ONE);
            er.finish()?;
            Kids::new(e).finish(cx)?;
            // Mitsuba gives an emitting shape without a BSDF a black one (not diffuse 0.5).
            if bsdfs.is_empty() {
                out.push(("Diffuse", "(reflectance: Rgb((0, 0, 0)))".into()));
            }
            out.push(("AreaEmitter", fields(&[("radiance", vec3(radiance))])));
        }
        [_, second, ..] => {
            return Err(cx.child_error(
                second,
                ErrorKind::Unsupported,
                "a second emitter in a <shape>",
                None,
            ));
        }
    }
    r.finish()?;
    kids.finish(cx)?;
    Ok(out)
}

/// A sphere's `center`, `radius` and `to_world` as one centre and radius. Mitsuba places
/// the unit sphere by `to_world * translate(center) * scale(radius)`: that must be a
/// uniform scale, a rotation and a translation; the rotation only turns the texture
/// coordinates, so it is refused for textured spheres.
fn fold_sphere(
    cx: &Cx<'_, '_>,
    r: &Reader<'_, '_>,
    o: &Object<'_>,
    center: DVec3,
    radius: f64,
    to_world: Option<&Transform>,
    textured: bool,
) -> Result<(DVec3, f64), MitsubaError> {
    let Some(t) = to_world else {
        return Ok((center, radius));
    };
    let mut steps = vec![
        TransformStep::Scale(DVec3::splat(radius)),
        TransformStep::Translate(center),
    ];
    steps.extend(t.0.iter().cloned());
    let m = Transform(steps).affine();
    let (x, y, z) = (m.matrix3.x_axis, m.matrix3.y_axis, m.matrix3.z_axis);
    let s = x.length();
    let tol = 1e-9 * s;
    let err = |msg: String| {
        let at = r.get_read("to_world").map_or(o.el, |p| p.el);
        at.error(cx.src, ErrorKind::Unsupported, msg, None)
    };
    if (y.length() - s).abs() > tol
        || (z.length() - s).abs() > tol
        || x.dot(y).abs() > tol * s
        || y.dot(z).abs() > tol * s
        || x.dot(z).abs() > tol * s
    {
        return Err(err(
            "a sphere's to_world must scale uniformly (a non-uniform scale or shear makes an \
             ellipsoid, which raystage's sphere is not)"
                .into(),
        ));
    }
    if m.matrix3.determinant() < 0.0 {
        return Err(err("a sphere's to_world must not mirror".into()));
    }
    let rotated = (x / s - DVec3::X).length() > 1e-9
        || (y / s - DVec3::Y).length() > 1e-9
        || (z / s - DVec3::Z).length() > 1e-9;
    if rotated && textured {
        return Err(err(
            "a textured sphere's to_world must not rotate (raystage's sphere has world-aligned \
             texture coordinates)"
                .into(),
        ));
    }
    Ok((m.translation, s))
}

/// A top-level emitter's entity.
pub(crate) fn emitter(cx: &Cx<'_, '_>, o: &Object<'_>) -> Result<Components, MitsubaError> {
    let mut r = Reader::new(cx.src, o);
    let out = match o.ty {
        "point" => {
            let position = r.point("position")?;
            let to_world = r.transform("to_world")?;
            let p = match (position, to_world) {
                (Some(_), Some(_)) => {
                    return Err(o.error(
                        cx.src,
                        ErrorKind::InvalidValue,
                        "give either `position` or `to_world`, not both (as Mitsuba requires)",
                        None,
                    ));
                }
                (Some(p), None) => p,
                (None, Some(t)) => t.affine().translation,
                (None, None) => DVec3::ZERO,
            };
            let intensity = cx.color(&mut r, "intensity")?.unwrap_or(DVec3::ONE);
            (
                "PointEmitter",
                fields(&[("position", vec3(p)), ("intensity", vec3(intensity))]),
            )
        }
        "constant" => {
            let radiance = cx.color(&mut r, "radiance")?.unwrap_or(DVec3::ONE);
            ("ConstantEmitter", fields(&[("radiance", vec3(radiance))]))
        }
        "envmap" => {
            let Some((file, p)) = r.string("filename")? else {
                return Err(o.error(
                    cx.src,
                    ErrorKind::InvalidValue,
                    "<emitter type=\"envmap\"> needs a `filename`",
                    None,
                ));
            };
            let mut f = vec![("path", string(&cx.file(file, p, "environment map")?))];
            let scale = r.float("scale")?.unwrap_or(1.0);
            if !(scale >= 0.0) {
                let p = r.get("scale").expect("read");
                return Err(r.invalid(p, format!("scale must be >= 0, got {scale}")));
            }
            f.push(("scale", num(scale)));
            if let Some(t) = r.transform("to_world")? {
                f.push(("to_world", transform(&t)));
            }
            ("EnvMap", fields(&f))
        }
        "area" => {
            return Err(o.error(
                cx.src,
                ErrorKind::Unsupported,
                "an area emitter must be inside the <shape> that emits",
                None,
            ));
        }
        other => {
            return Err(o.error(
                cx.src,
                ErrorKind::UnknownPlugin,
                format!("<emitter type=\"{other}\"> is not supported"),
                Some(format!("supported emitters: {EMITTERS}")),
            ));
        }
    };
    r.finish()?;
    Kids::new(o).finish(cx)?;
    Ok(vec![out])
}
