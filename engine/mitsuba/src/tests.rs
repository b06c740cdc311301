//! Conversion and error tests on small scenes.

use std::path::Path;

use crate::{Diagnostic, ErrorKind, MitsubaError, Options, convert_str};

const SENSOR: &str = r#"<sensor type="perspective">
        <float name="fov" value="40"/>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/><rfilter type="box"/></film>
    </sensor>"#;

/// A scene with the standard sensor (lines 1-5) and `body` from line 6.
fn scene(body: &str) -> String {
    format!("<scene version=\"3.0.0\">\n    {SENSOR}\n{body}\n</scene>\n")
}

fn conv_with(text: &str, defines: &[(&str, &str)]) -> Result<String, MitsubaError> {
    let options = Options {
        defines: defines
            .iter()
            .map(|(k, v)| ((*k).to_string(), (*v).to_string()))
            .collect(),
        out_dir: None,
    };
    convert_str(text, Path::new("t.xml"), &options)
}

fn conv(body: &str) -> String {
    conv_with(&scene(body), &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// The diagnostic of a failing conversion of `text`.
fn diag_of(text: &str) -> Diagnostic {
    match conv_with(text, &[]) {
        Err(MitsubaError::Scene(d)) => *d,
        Err(e) => panic!("not a diagnostic: {e}"),
        Ok(r) => panic!("converted:\n{r}"),
    }
}

/// Checks kind, line and a phrase of the message or help.
fn fails(body: &str, kind: ErrorKind, line: u32, phrase: &str) -> Diagnostic {
    let d = diag_of(&scene(body));
    let shown = d.to_string();
    assert_eq!(d.kind, kind, "{shown}");
    assert_eq!(d.location.line, line, "{shown}");
    assert!(shown.contains(phrase), "`{phrase}` not in:\n{shown}");
    d
}

#[test]
fn cornell_box_matches_the_hand_written_ron() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/mitsuba/cornell-box.xml");
    let ron = crate::convert_file(&path, &Options::default()).unwrap();
    for part in [
        r#"settings: (width: 256, height: 256, sample_method: Random, samples: 64, integrator: "path")"#,
        r#"{ "PathIntegrator": (max_depth: 8, rr_depth: 5) }"#,
        r#"{ "Camera": (look_at: (origin: (0, 0, 3.9), target: (0, 0, 0), up: (0, 1, 0)), fov: 39.3077, fov_axis: Smaller) }"#,
        r#""Name": "light", "Rectangle": (to_world: [Scale((0.23, 0.19, 0.19)), Rotate(axis: (1, 0, 0), angle: 90), Translate((0, 0.99, 0.01))]), "Diffuse": (reflectance: Rgb((0.885809, 0.698859, 0.666422))), "AreaEmitter": (radiance: (18.387, 13.9873, 6.75357))"#,
        r#""Name": "large-box", "Cube": (to_world: [Scale((0.3, 0.61, 0.3)), Rotate(axis: (0, 1, 0), angle: 18.25), Translate((-0.33, -0.4, -0.28))])"#,
    ] {
        assert!(ron.contains(part), "missing {part} in\n{ron}");
    }
}

#[test]
fn defines_override_defaults() {
    let text = scene(
        r#"<default name="r" value="2"/>
<shape type="sphere"><float name="radius" value="$r"/></shape>"#,
    );
    assert!(conv_with(&text, &[]).unwrap().contains("radius: 2)"));
    assert!(
        conv_with(&text, &[("r", "0.5")])
            .unwrap()
            .contains("radius: 0.5)")
    );
    let e = conv_with(&text, &[("q", "1")]).unwrap_err();
    assert!(matches!(e, MitsubaError::Define { .. }), "{e}");
    assert!(e.to_string().contains("uses no `$q`"), "{e}");
    // A -D may fill a parameter that has no default.
    let t2 = scene(r#"<shape type="sphere"><float name="radius" value="$s"/></shape>"#);
    assert!(
        conv_with(&t2, &[("s", "3")])
            .unwrap()
            .contains("radius: 3)")
    );
}

#[test]
fn undefined_parameter_points_at_it() {
    let d = fails(
        r#"<shape type="sphere"><float name="radius" value="1$rad"/></shape>"#,
        ErrorKind::Parameter,
        6,
        "undefined parameter `$rad`",
    );
    assert_eq!(d.location.column, 51);
    assert!(d.help.unwrap().contains("-D rad=VALUE"));
}

#[test]
fn transform_steps_keep_document_order() {
    let ron = conv(
        r#"<shape type="rectangle"><transform name="to_world">
    <scale value="2"/><scale x="3"/><rotate value="0, 1, 0" angle="30"/><translate y="1"/>
    <matrix value="1 0 0 0 1 0 0 0 2"/>
    <lookat origin="1, 2, 3" target="0, 0, 0" up="0, 1, 0"/>
</transform></shape>"#,
    );
    assert!(
        ron.contains(
            "to_world: [Scale((2, 2, 2)), Scale((3, 1, 1)), Rotate(axis: (0, 1, 0), angle: 30), \
         Translate((0, 1, 0)), Matrix([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1]), \
         LookAt(origin: (1, 2, 3), target: (0, 0, 0), up: (0, 1, 0))]"
        ),
        "{ron}"
    );
}

#[test]
fn composed_camera_frames() {
    let cam = |t: &str| {
        conv_with(
            &format!(
                r#"<scene version="3.0.0"><sensor type="perspective"><float name="fov" value="40"/>
<transform name="to_world">{t}</transform>
<film type="hdrfilm"><rfilter type="box"/></film></sensor></scene>"#
            ),
            &[],
        )
    };
    let ron = cam(r#"<rotate y="1" angle="180"/><translate value="0, 1, 4"/>"#).unwrap();
    assert!(
        ron.contains("look_at: (origin: (0, 1, 4), target: ("),
        "{ron}"
    );
    assert!(ron.contains("fov: 40, fov_axis: X"), "{ron}");
    // A uniform scale is harmless; a mirror or a stretch is refused.
    cam(r#"<scale value="3"/>"#).unwrap();
    for t in [r#"<scale x="-1"/>"#, r#"<scale x="2"/>"#] {
        let e = cam(t).unwrap_err();
        assert_eq!(e.kind(), Some(ErrorKind::Unsupported), "{e}");
    }
}

#[test]
fn focal_length_is_a_diagonal_fov() {
    let text = scene("").replace(
        r#"<float name="fov" value="40"/>"#,
        r#"<string name="focal_length" value="35mm"/>"#,
    );
    let ron = conv_with(&text, &[]).unwrap();
    // 2 atan(43.27 / 70): Mitsuba's 35 mm lens along the diagonal.
    assert!(ron.contains("fov: 63.4399665954"), "{ron}");
    assert!(ron.contains("fov_axis: Diagonal"), "{ron}");
}

#[test]
fn spheres_fold_their_transform() {
    let ron = conv(
        r#"<shape type="sphere"><point name="center" value="1, 0, 0"/><float name="radius" value="0.5"/>
<transform name="to_world"><scale value="2"/><translate value="0, 0, 1"/></transform></shape>"#,
    );
    assert!(
        ron.contains(r#""Sphere": (center: (2, 0, 1), radius: 1)"#),
        "{ron}"
    );
    fails(
        r#"<shape type="sphere"><transform name="to_world"><scale x="2"/></transform></shape>"#,
        ErrorKind::Unsupported,
        6,
        "scale uniformly",
    );
    fails(
        r#"<shape type="sphere"><transform name="to_world"><rotate x="1" angle="10"/></transform>
<bsdf type="diffuse"><texture type="checkerboard" name="reflectance"/></bsdf></shape>"#,
        ErrorKind::Unsupported,
        6,
        "must not rotate",
    );
    fails(
        r#"<shape type="sphere"><boolean name="flip_normals" value="true"/></shape>"#,
        ErrorKind::InvalidValue,
        6,
        "flip_normals on a sphere",
    );
}

#[test]
fn materials() {
    let ron = conv(
        r#"<shape type="cube"><bsdf type="dielectric"><string name="int_ior" value="water"/><float name="ext_ior" value="1.1"/></bsdf></shape>
<shape type="cube"><bsdf type="thindielectric"/></shape>
<shape type="cube"><bsdf type="conductor"><string name="material" value="Au"/></bsdf></shape>
<shape type="cube"><bsdf type="conductor"/></shape>
<shape type="cube"><bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha_u" value="0.2"/><float name="alpha_v" value="0.2"/><rgb name="eta" value="0.2, 0.9, 1.1"/><rgb name="k" value="3.9, 2.4, 2.2"/></bsdf></shape>
<shape type="cube"><bsdf type="twosided"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="Cargo.toml"/><string name="filter_type" value="nearest"/><boolean name="raw" value="true"/></texture></bsdf></bsdf></shape>"#,
    );
    for part in [
        r#""Dielectric": (int_ior: 1.333, ext_ior: 1.1)"#,
        r#""ThinDielectric": (int_ior: 1.5046, ext_ior: 1.000277)"#,
        r#""Conductor": (material: "Au")"#,
        r#""Conductor": (eta: (0, 0, 0), k: (1, 1, 1))"#,
        r#""RoughConductor": (alpha: 0.2, eta: (0.2, 0.9, 1.1), k: (3.9, 2.4, 2.2), distribution: GGX)"#,
        r#""Diffuse": (reflectance: Bitmap((path: "Cargo.toml", raw: true, filter: Nearest))), "TwoSided": ()"#,
    ] {
        assert!(ron.contains(part), "missing {part} in\n{ron}");
    }
}

#[test]
fn material_errors() {
    fails(
        r#"<bsdf type="roughconductor"/>"#,
        ErrorKind::Unsupported,
        6,
        "default (beckmann)",
    );
    fails(
        r#"<bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha_u" value="0.1"/><float name="alpha_v" value="0.3"/></bsdf>"#,
        ErrorKind::Unsupported,
        6,
        "anisotropic",
    );
    fails(
        r#"<bsdf type="twosided">
<bsdf type="diffuse"/>
<bsdf type="diffuse"/></bsdf>"#,
        ErrorKind::Unsupported,
        8,
        "different BSDF on each side",
    );
    fails(
        r#"<bsdf type="dielectric"><string name="int_ior" value="glass"/></bsdf>"#,
        ErrorKind::InvalidValue,
        6,
        "unknown index of refraction `glass`",
    );
    fails(
        r#"<bsdf type="conductor"><string name="material" value="Fe"/></bsdf>"#,
        ErrorKind::Unsupported,
        6,
        "supported: none, Ag, Al",
    );
    fails(
        r#"<bsdf type="diffuse"><rgb name="reflectance" value="1.5, 0, 0"/></bsdf>"#,
        ErrorKind::InvalidValue,
        6,
        "<= 1 per channel",
    );
    fails(
        r#"<texture type="bitmap"><string name="filename" value="Cargo.toml"/><string name="wrap_mode" value="clamp"/></texture>"#,
        ErrorKind::Unsupported,
        6,
        "supported: repeat",
    );
}

#[test]
fn emitters() {
    let ron = conv(
        r#"<emitter type="point"><transform name="to_world"><translate value="1, 2, 3"/></transform></emitter>
<emitter type="constant"><spectrum name="radiance" value="0.5"/></emitter>
<shape type="rectangle"><emitter type="area"><rgb name="radiance" value="4, 5, 6"/></emitter></shape>"#,
    );
    for part in [
        r#"{ "PointEmitter": (position: (1, 2, 3), intensity: (1, 1, 1)) }"#,
        r#"{ "ConstantEmitter": (radiance: (0.5, 0.5, 0.5)) }"#,
        // Mitsuba's default BSDF of an emitting shape is black.
        r#""Rectangle": (), "Diffuse": (reflectance: Rgb((0, 0, 0))), "AreaEmitter": (radiance: (4, 5, 6))"#,
    ] {
        assert!(ron.contains(part), "missing {part} in\n{ron}");
    }
    fails(
        r#"<emitter type="area"/>"#,
        ErrorKind::Unsupported,
        6,
        "inside the <shape>",
    );
    fails(
        r#"<emitter type="spot"/>"#,
        ErrorKind::UnknownPlugin,
        6,
        "point, constant, envmap",
    );
}

#[test]
fn samplers_and_films() {
    let text = scene("").replace(
        "<rfilter type=\"box\"/></film>",
        "<rfilter type=\"box\"/></film><sampler type=\"stratified\"><integer name=\"sample_count\" value=\"10\"/><integer name=\"seed\" value=\"7\"/></sampler>",
    );
    let ron = conv_with(&text, &[]).unwrap();
    // Mitsuba rounds a stratified count up to a square.
    assert!(
        ron.contains("samples: 16, integrator: \"path\", seed: 7, sampler: Stratified"),
        "{ron}"
    );
    let d = diag_of(&text.replace("stratified", "ldsampler"));
    assert_eq!(d.kind, ErrorKind::UnknownPlugin);
    assert!(d.help.unwrap().contains("independent, stratified"));
    let d = diag_of(&scene("").replace("<rfilter type=\"box\"/>", ""));
    assert!(d.message.contains("gaussian"), "{d}");
    let d = diag_of(&scene("").replace("type=\"box\"", "type=\"tent\""));
    assert_eq!(d.kind, ErrorKind::UnknownPlugin);
}

#[test]
fn structural_errors() {
    fails(
        "<medium type=\"homogeneous\"/>",
        ErrorKind::UnknownElement,
        6,
        "<medium> is not supported",
    );
    fails(
        "<bsdf type=\"plastic\"/>",
        ErrorKind::UnknownPlugin,
        6,
        "supported BSDFs: diffuse",
    );
    fails(
        "<shape type=\"rectangle\"><float name=\"radius\" value=\"1\"/></shape>",
        ErrorKind::UnknownProperty,
        6,
        "takes: to_world, flip_normals",
    );
    fails(
        "<integrator type=\"path\"><float name=\"max_depth\" value=\"3\"/></integrator>",
        ErrorKind::WrongType,
        6,
        "`max_depth` of <integrator type=\"path\"> is an <integer>, not <float>",
    );
    fails(
        "<integrator type=\"volpath\"/>",
        ErrorKind::UnknownPlugin,
        6,
        "supported integrators: path",
    );
    fails(
        "<shape type=\"obj\"><string name=\"filename\" value=\"none.obj\"/></shape>",
        ErrorKind::MissingFile,
        6,
        "mesh `none.obj` not found",
    );
    fails(
        "<shape type=\"cube\"><ref id=\"nope\"/></shape>",
        ErrorKind::Reference,
        6,
        "no object has id `nope`",
    );
    fails(
        "<texture type=\"checkerboard\" id=\"t\"/>\n<shape type=\"cube\"><ref id=\"t\"/></shape>",
        ErrorKind::Unsupported,
        7,
        "is not expected inside <shape type=\"cube\">",
    );
    fails(
        "<bsdf type=\"diffuse\" id=\"a\"/>\n<bsdf type=\"diffuse\" id=\"a\"/>",
        ErrorKind::InvalidValue,
        7,
        "id `a` is used twice",
    );
    fails(
        "<shape type=\"cube\"><rgb name=\"x\" value=\"1, 2\"/></shape>",
        ErrorKind::InvalidValue,
        6,
        "expected 3 numbers",
    );
    fails(
        "<shape type=\"cube\"><float name=\"x\" value=\"abc\"/></shape>",
        ErrorKind::InvalidValue,
        6,
        "`abc` is not a finite number",
    );
    fails(
        "<shape type=\"cube\"><spectrum name=\"x\" value=\"400:0.1, 500:0.2\"/></shape>",
        ErrorKind::Unsupported,
        6,
        "only a single value",
    );
    fails(
        "<shape type=\"cube\">text</shape>",
        ErrorKind::UnknownElement,
        6,
        "unexpected text",
    );
    fails(
        "<shape type=\"cube\"><bsdf type=\"diffuse\"><default name=\"a\" value=\"1\"/></bsdf></shape>",
        ErrorKind::Unsupported,
        6,
        "direct child of <scene>",
    );
    fails(
        "<float name=\"x\" value=\"1\"/>",
        ErrorKind::Unsupported,
        6,
        "directly inside <scene>",
    );
}

#[test]
fn document_errors() {
    let d = diag_of("<scene version=\"3.0.0\">\n<shape type=\"cube\">\n</scene>\n");
    assert_eq!((d.kind, d.location.line), (ErrorKind::Xml, 3), "{d}");
    let d = diag_of("<scene version=\"2.1.0\"/>");
    assert_eq!(d.kind, ErrorKind::Version, "{d}");
    assert!(d.message.contains("Mitsuba 3"), "{d}");
    let d = diag_of("<scene/>");
    assert_eq!(d.kind, ErrorKind::Version, "{d}");
    let d = diag_of("<bsdf version=\"3.0.0\" type=\"diffuse\"/>");
    assert_eq!(d.kind, ErrorKind::UnknownElement, "{d}");
    let d = diag_of("<scene version=\"3.0.0\"><shape type=\"cube\"/></scene>");
    assert!(d.message.contains("no <sensor>"), "{d}");
}

#[test]
fn ids_are_escaped_and_paths_re_rooted() {
    let ron = conv(r#"<shape type="cube" id="a &quot;b&quot;"/>"#);
    assert!(ron.contains(r#""Name": "a \"b\"""#), "{ron}");
    // Files are written relative to the RON's directory.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = scene(r#"<shape type="obj"><string name="filename" value="Cargo.toml"/></shape>"#);
    let options = Options {
        defines: Vec::new(),
        out_dir: Some(dir.join("src")),
    };
    let ron = convert_str(&text, &dir.join("scene.xml"), &options).unwrap();
    assert!(
        ron.contains(r#""Mesh": (path: "../Cargo.toml", vertex_normals: Angle)"#),
        "{ron}"
    );
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let n = 10_000;
    let text = format!(
        "<scene version=\"3.0.0\">{}{}</scene>",
        "<shape type=\"cube\">".repeat(n),
        "</shape>".repeat(n)
    );
    let d = diag_of(&text);
    assert!(d.message.contains("nested more than"), "{d}");
}

#[test]
fn no_prefix_or_deletion_of_a_scene_panics() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/mitsuba/cornell-box.xml");
    let text = std::fs::read_to_string(path).unwrap();
    let mut cut = 0;
    for (i, _) in text.char_indices() {
        // Every prefix, and the text without character i: an error or a scene, never a panic.
        let _ = conv_with(&text[..i], &[]);
        let mut t = text.clone();
        t.remove(i);
        if conv_with(&t, &[]).is_err() {
            cut += 1;
        }
    }
    assert!(cut > 100, "most deletions break the scene: {cut}");
}
