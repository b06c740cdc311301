//! `<integrator>`, `<sensor>` with its `<film>`, `<rfilter>` and `<sampler>`: the settings
//! block, the camera and the `PathIntegrator` component.

use raystage_core::transform::{Transform, TransformStep};

use crate::convert::{Cx, Kids};
use crate::error::{ErrorKind, MitsubaError};
use crate::plugin::{Object, Reader};
use crate::ron::{fields, num, vec3};

/// Diagonal of 35 mm film (36 x 24 mm), Mitsuba's reference for `focal_length`.
const FILM_DIAGONAL_MM: f64 = 43.266_615_305_567_87;

/// The settings block and the camera component.
pub(crate) struct Sensor {
    pub settings: String,
    pub camera: String,
}

/// Mitsuba's `path` with its defaults (a scene without an `<integrator>`).
pub(crate) fn default_integrator() -> String {
    fields(&[("max_depth", "-1".into()), ("rr_depth", "5".into())])
}

/// `<integrator type="path">` as a `PathIntegrator` component.
pub(crate) fn integrator(cx: &Cx<'_, '_>, o: &Object<'_>) -> Result<String, MitsubaError> {
    if o.ty != "path" {
        return Err(o.error(
            cx.src,
            ErrorKind::UnknownPlugin,
            format!("<integrator type=\"{}\"> is not supported", o.ty),
            Some("supported integrators: path".into()),
        ));
    }
    let mut r = Reader::new(cx.src, o);
    let max_depth = r.int("max_depth")?.unwrap_or(-1);
    if max_depth < -1 || max_depth == 0 || max_depth > i64::from(i32::MAX) {
        let p = r.get("max_depth").expect("read");
        return Err(r.invalid(
            p,
            format!("max_depth must be -1 (unbounded) or >= 1, got {max_depth}"),
        ));
    }
    let rr_depth = r.int("rr_depth")?.unwrap_or(5);
    if !(1..=i64::from(u32::MAX)).contains(&rr_depth) {
        let p = r.get("rr_depth").expect("read");
        return Err(r.invalid(p, format!("rr_depth must be >= 1, got {rr_depth}")));
    }
    let hide = r.bool("hide_emitters")?.unwrap_or(false);
    r.finish()?;
    Kids::new(o).finish(cx)?;
    let mut f = vec![
        ("max_depth", max_depth.to_string()),
        ("rr_depth", rr_depth.to_string()),
    ];
    if hide {
        f.push(("hide_emitters", "true".into()));
    }
    Ok(fields(&f))
}

/// `<sensor type="perspective">`.
pub(crate) fn sensor(cx: &Cx<'_, '_>, o: &Object<'_>) -> Result<Sensor, MitsubaError> {
    if o.ty != "perspective" {
        return Err(o.error(
            cx.src,
            ErrorKind::UnknownPlugin,
            format!("<sensor type=\"{}\"> is not supported", o.ty),
            Some("supported sensors: perspective".into()),
        ));
    }
    let mut r = Reader::new(cx.src, o);
    let fov = r.float("fov")?;
    let focal = r.string("focal_length")?;
    let (fov, axis) = match (fov, focal) {
        (Some(_), Some((_, p))) => {
            return Err(r.invalid(p, "give either `fov` or `focal_length`, not both"));
        }
        (Some(f), None) => {
            if !(f > 0.0 && f < 180.0) {
                let p = r.get("fov").expect("read");
                return Err(r.invalid(p, format!("fov must be in (0, 180) degrees, got {f}")));
            }
            let axis = match r.choice("fov_axis", &["x", "y", "diagonal", "smaller", "larger"])? {
                None | Some("x") => "X",
                Some("y") => "Y",
                Some("diagonal") => "Diagonal",
                Some("smaller") => "Smaller",
                Some(_) => "Larger",
            };
            (f, axis)
        }
        // Mitsuba's default is a 50 mm lens.
        (None, f) => {
            let mm = match f {
                None => 50.0,
                Some((s, p)) => {
                    let v = s.trim().trim_end_matches("mm").trim();
                    match v.parse::<f64>() {
                        Ok(v) if v.is_finite() && v > 0.0 => v,
                        _ => {
                            return Err(r.invalid(
                                p,
                                format!("focal_length `{s}` is not a length like `50mm`"),
                            ));
                        }
                    }
                }
            };
            (
                (FILM_DIAGONAL_MM / (2.0 * mm)).atan().to_degrees() * 2.0,
                "Diagonal",
            )
        }
    };
    // Accepted and ignored: raystage's camera has no clipping planes (documented).
    for name in ["near_clip", "far_clip"] {
        if let Some(v) = r.float(name)?
            && !(v > 0.0)
        {
            let p = r.get(name).expect("read");
            return Err(r.invalid(p, format!("{name} must be > 0, got {v}")));
        }
    }
    let to_world = r.transform("to_world")?.unwrap_or_default();
    let look_at = camera_frame(cx, &r, &to_world)?;
    r.finish()?;

    let mut kids = Kids::new(o);
    let films = kids.take_class_in(cx, "film");
    let film = match films.as_slice() {
        [] => {
            return Err(o.error(
                cx.src,
                ErrorKind::Unsupported,
                "the <sensor> has no <film>: Mitsuba's default film filters with a gaussian, \
                 which raystage does not have",
                Some(
                    "add <film type=\"hdrfilm\"> with width, height and <rfilter type=\"box\"/>"
                        .into(),
                ),
            ));
        }
        [one] => cx.resolve(one, "film")?,
        [_, second, ..] => {
            return Err(cx.child_error(second, ErrorKind::Unsupported, "a second <film>", None));
        }
    };
    let (width, height) = self::film(cx, film)?;
    let samplers = kids.take_class_in(cx, "sampler");
    let (samples, seed, kind) = match samplers.as_slice() {
        [] => (4, None, None),
        [one] => sampler(cx, cx.resolve(one, "sampler")?)?,
        [_, second, ..] => {
            return Err(cx.child_error(second, ErrorKind::Unsupported, "a second <sampler>", None));
        }
    };
    kids.finish(cx)?;

    let mut s = vec![
        ("width", width.to_string()),
        ("height", height.to_string()),
        ("sample_method", "Random".into()),
        ("samples", samples.to_string()),
        ("integrator", "\"path\"".into()),
    ];
    if let Some(seed) = seed {
        s.push(("seed", seed.to_string()));
    }
    if let Some(k) = kind {
        s.push(("sampler", k.into()));
    }
    let camera = fields(&[
        ("look_at", look_at),
        ("fov", num(fov)),
        ("fov_axis", axis.into()),
    ]);
    Ok(Sensor {
        settings: fields(&s),
        camera,
    })
}

/// The camera's `look_at` from its `to_world`: a lone `lookat` as written, anything else
/// composed (origin `M (0,0,0)`, view `M (0,0,1)`, up `M (0,1,0)`). The frame must be a
/// rotation (with any uniform scale): raystage's camera cannot shear or mirror.
fn camera_frame(
    cx: &Cx<'_, '_>,
    r: &Reader<'_, '_>,
    t: &Transform,
) -> Result<String, MitsubaError> {
    let frame = |o, t, u| fields(&[("origin", vec3(o)), ("target", vec3(t)), ("up", vec3(u))]);
    if let [TransformStep::LookAt { origin, target, up }] = t.0.as_slice() {
        return Ok(frame(*origin, *target, *up));
    }
    let m = t.affine();
    let (x, y, z) = (m.matrix3.x_axis, m.matrix3.y_axis, m.matrix3.z_axis);
    let s = z.length();
    let tol = 1e-6 * s * s;
    let orthogonal = x.dot(y).abs() < tol && y.dot(z).abs() < tol && x.dot(z).abs() < tol;
    let uniform = (x.length() - s).abs() < 1e-6 * s && (y.length() - s).abs() < 1e-6 * s;
    let err = |msg: &str| {
        let p = r.get_read("to_world");
        match p {
            Some(p) => p.el.error(cx.src, ErrorKind::Unsupported, msg, None),
            None => r.obj.error(cx.src, ErrorKind::Unsupported, msg, None),
        }
    };
    if !(orthogonal && uniform) {
        return Err(err(
            "the sensor's to_world shears or scales unevenly, which raystage's camera cannot",
        ));
    }
    if m.matrix3.determinant() < 0.0 {
        return Err(err(
            "the sensor's to_world mirrors the image, which raystage's camera cannot",
        ));
    }
    let origin = m.translation;
    Ok(frame(origin, origin + z / s, y / s))
}

/// `<film type="hdrfilm">`: the image size.
fn film(cx: &Cx<'_, '_>, o: &Object<'_>) -> Result<(i64, i64), MitsubaError> {
    if o.ty != "hdrfilm" {
        return Err(o.error(
            cx.src,
            ErrorKind::UnknownPlugin,
            format!("<film type=\"{}\"> is not supported", o.ty),
            Some("supported films: hdrfilm".into()),
        ));
    }
    let mut r = Reader::new(cx.src, o);
    let mut size = [768, 576];
    for (i, name) in ["width", "height"].into_iter().enumerate() {
        if let Some(v) = r.int(name)? {
            if !(1..=65_536).contains(&v) {
                let p = r.get(name).expect("read");
                return Err(r.invalid(p, format!("{name} must be in 1..=65536, got {v}")));
            }
            size[i] = v;
        }
    }
    // Output encodings: the file raystage writes is chosen by `-o`.
    r.choice("pixel_format", &["rgb", "rgba"])?;
    r.choice("component_format", &["float16", "float32"])?;
    r.choice("file_format", &["openexr", "pfm", "rgbe"])?;
    r.finish()?;
    let mut kids = Kids::new(o);
    let filters = kids.take_class_in(cx, "rfilter");
    match filters.as_slice() {
        [] => {
            return Err(o.error(
                cx.src,
                ErrorKind::Unsupported,
                "the <film> has no <rfilter>: Mitsuba's default is a gaussian, which raystage \
                 does not have",
                Some("add <rfilter type=\"box\"/>".into()),
            ));
        }
        [one] => {
            let f = cx.resolve(one, "rfilter")?;
            if f.ty != "box" {
                return Err(f.error(
                    cx.src,
                    ErrorKind::UnknownPlugin,
                    format!("<rfilter type=\"{}\"> is not supported", f.ty),
                    Some("supported reconstruction filters: box".into()),
                ));
            }
            Reader::new(cx.src, f).finish()?;
            Kids::new(f).finish(cx)?;
        }
        [_, second, ..] => {
            return Err(cx.child_error(second, ErrorKind::Unsupported, "a second <rfilter>", None));
        }
    }
    kids.finish(cx)?;
    Ok((size[0], size[1]))
}

/// `<sampler>`: samples per pixel, seed and raystage's sampler.
fn sampler(
    cx: &Cx<'_, '_>,
    o: &Object<'_>,
) -> Result<(i64, Option<i64>, Option<&'static str>), MitsubaError> {
    let kind = match o.ty {
        "independent" => None,
        "stratified" => Some("Stratified"),
        other => {
            return Err(o.error(
                cx.src,
                ErrorKind::UnknownPlugin,
                format!("<sampler type=\"{other}\"> is not supported"),
                Some(
                    "supported samplers: independent, stratified (raystage's Sobol sampler is \
                     chosen with `render --sampler sobol`)"
                        .into(),
                ),
            ));
        }
    };
    let mut r = Reader::new(cx.src, o);
    let mut n = r.int("sample_count")?.unwrap_or(4);
    if !(1..=1 << 24).contains(&n) {
        let p = r.get("sample_count").expect("read");
        return Err(r.invalid(p, format!("sample_count must be in 1..=16777216, got {n}")));
    }
    let seed = r.int("seed")?;
    if let Some(s) = seed
        && s < 0
    {
        let p = r.get("seed").expect("read");
        return Err(r.invalid(p, format!("seed must be >= 0, got {s}")));
    }
    if kind.is_some() {
        if r.bool("jitter")? == Some(false) {
            let p = r.get("jitter").expect("read");
            return Err(r.invalid(
                p,
                "jitter = false is not supported (raystage always jitters)",
            ));
        }
        // Mitsuba rounds a stratified count up to a square.
        let k = (n as f64).sqrt().ceil() as i64;
        n = k * k;
    }
    r.finish()?;
    Kids::new(o).finish(cx)?;
    Ok((n, seed, kind))
}
