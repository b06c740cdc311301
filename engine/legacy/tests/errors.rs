//! One test per kind of bad input: error kind, line, column and a key phrase.

mod common;

use common::{HEADER, assert_error, first_error, legacy_dir, parse, warnings};
use raystage_legacy::{
    Item, LegacyError, ObjectKind, Severity, SourceInfo, TextureKind, parse_bytes, parse_str,
};

fn h(body: &str) -> String {
    format!("{HEADER}{body}")
}

#[test]
fn unknown_command_is_an_error() {
    let d = assert_error(&h("banana: 1\n"), 3, 1, "unknown command `banana:`");
    assert_eq!(d.severity, Severity::Error);
    assert_eq!(d.help, None);
}

#[test]
fn misspelt_command_suggests_the_right_one() {
    let d = assert_error(&h("camera-zom: 2\n"), 3, 1, "unknown command `camera-zom:`");
    assert_eq!(d.help.as_deref(), Some("did you mean `camera-zoom:`?"));
    let shown = d.to_string();
    assert!(shown.contains("--> t.nic:3:1"), "{shown}");
    assert!(
        shown.contains(" 3 | camera-zom: 2\n   | ^^^^^^^^^^^\n"),
        "{shown}"
    );
    assert_error(
        &h("object: sphere\nradius: 1\ncolour: 1 1 1\n"),
        5,
        1,
        "unknown command",
    );
}

#[test]
fn glued_argument_is_explained() {
    let d = assert_error(
        &h("camera-zoom:2\n"),
        3,
        1,
        "missing space after `camera-zoom:`",
    );
    assert_eq!(d.help.as_deref(), Some("write `camera-zoom: 2`"));
}

#[test]
fn trailing_garbage_in_a_number() {
    assert_error(&h("camera-zoom: 1.5x\n"), 3, 14, "invalid number `1.5x`");
}

#[test]
fn nan_is_rejected() {
    assert_error(
        &h("ambient: nan 0 0\n"),
        3,
        10,
        "`nan` is not a finite number",
    );
}

#[test]
fn inf_is_rejected() {
    assert_error(
        &h("ambient: 0 inf 0\n"),
        3,
        12,
        "`inf` is not a finite number",
    );
    assert_error(&h("ambient: 0 0 -infinity\n"), 3, 14, "not a finite number");
}

#[test]
fn huge_numbers_are_rejected_with_the_limit() {
    assert_error(
        &h("camera-zoom: 1e39\n"),
        3,
        14,
        "limited to magnitude 1e18",
    );
    assert_error(
        &h("camera-origin: 0 0 -1e400\n"),
        3,
        20,
        "limited to magnitude 1e18",
    );
}

#[test]
fn number_forms_of_the_original_work() {
    let s = parse(&h("camera-origin: .5 -.5e1 1e4\ncamera-zoom: +2\n")).unwrap();
    assert_eq!(s.camera.origin, [0.5, -5.0, 10000.0]);
    assert_eq!(s.camera.zoom, 2.0);
}

#[test]
fn too_few_arguments_names_the_form() {
    let d = assert_error(
        &h("object: sphere\nradius: 1\norigin: 1 2\n"),
        5,
        12,
        "`origin:` takes 3 numbers: x y z, found 2",
    );
    assert!(d.help.is_some());
    assert_error(&h("camera-zoom:\n"), 3, 13, "takes 1 number: s, found 0");
    assert_error(
        "resolution: 64 48\ncamera-focus: 0 1 0\n",
        1,
        18,
        "takes 3 or 4 whole numbers: W H D [DIV]",
    );
}

#[test]
fn extra_arguments_are_a_warning() {
    let w = warnings(&h("recursion: 2 3\nambient: 1 1 1 // red\n"));
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("extra text after `recursion:`"), "{w:?}");
}

#[test]
fn fractional_and_negative_integers_are_rejected() {
    assert_error(&h("recursion: 1.5\n"), 3, 12, "fractions are not allowed");
    assert_error(&h("recursion: -1\n"), 3, 12, "must not be negative");
    assert_error(&h("supersample: 2.5\n"), 3, 14, "fractions are not allowed");
    assert_error(&h("soft-shadows: 0.5\n"), 3, 15, "fractions");
    assert_error(&h("occlusion: 2\n"), 3, 12, "takes 0 or 1");
    assert_error(&h("occlusion-samples: 1e2\n"), 3, 20, "whole numbers");
    assert_error(
        "resolution: 64.5 48 256\ncamera-focus: 0 1 0\n",
        1,
        13,
        "fractions are not allowed",
    );
}

#[test]
fn supersample_zero_means_one() {
    let s = parse(&h("supersample: 0\n")).unwrap();
    assert_eq!(s.supersample, 1);
    assert!(s.warnings[0].message.contains("below 1 means 1"));
}

#[test]
fn unknown_object_type_lists_valid_types() {
    let d = assert_error(
        &h("object: cube\norigin: 1 2 3\n"),
        3,
        9,
        "unknown value `cube`",
    );
    assert!(
        d.message
            .contains("`plane` `sphere` `triangle` `poly` `light`"),
        "{}",
        d.message
    );
    // The properties of the bad object are not reported again.
    assert_eq!(
        parse(&h("object: cube\norigin: 1 2 3\n"))
            .unwrap_err()
            .diagnostics()
            .len(),
        1
    );
    let d = first_error(&h("object: shpere\n"));
    assert_eq!(d.help.as_deref(), Some("did you mean `sphere`?"));
}

#[test]
fn property_before_any_object() {
    assert_error(
        &h("origin: 1 2 3\n"),
        3,
        1,
        "`origin:` must follow an `object: TYPE` line",
    );
}

#[test]
fn zero_normal() {
    assert_error(
        &h("object: plane\nnormal: 0 0 0\n"),
        4,
        9,
        "`normal:` is the zero vector",
    );
    assert_error(
        &h("object: plane\norigin: 0 0 0\n"),
        3,
        1,
        "plane has no `normal:`",
    );
}

#[test]
fn camera_focus_zero_or_vertical() {
    let base = "resolution: 64 48 256\n";
    assert_error(
        &format!("{base}camera-focus: 0 0 0\n"),
        2,
        15,
        "zero vector",
    );
    for v in ["0 0 1", "0 0 -1", "0 0 1e-5"] {
        let d = assert_error(
            &format!("{base}camera-focus: {v}\n"),
            2,
            15,
            "parallel to the z axis",
        );
        assert!(d.message.contains("camera basis is undefined"));
    }
    let d = assert_error(base, 2, 1, "missing `camera-focus:`");
    assert!(d.help.is_some());
}

#[test]
fn camera_zoom_must_be_positive() {
    assert_error(&h("camera-zoom: 0\n"), 3, 14, "`camera-zoom:` must be > 0");
    assert_error(&h("camera-zoom: -1\n"), 3, 14, "must be > 0");
}

#[test]
fn missing_resolution() {
    assert_error(
        "camera-focus: 0 1 0\n",
        2,
        1,
        "missing `resolution:` (required)",
    );
    assert_error("camera-focus: 0 1 0", 1, 20, "missing `resolution:`");
}

#[test]
fn levels_out_of_range() {
    assert_error(
        "resolution: 64 48 257\ncamera-focus: 0 1 0\n",
        1,
        19,
        "levels D must be in 2..=256, found 257",
    );
    assert_error(
        "resolution: 64 48 1\ncamera-focus: 0 1 0\n",
        1,
        19,
        "levels D",
    );
    assert_error(
        "resolution: 0 48 256\ncamera-focus: 0 1 0\n",
        1,
        13,
        "width must be at least 1",
    );
    assert_error(
        "resolution: 64 48 256 0\ncamera-focus: 0 1 0\n",
        1,
        23,
        "divisor 0",
    );
    assert_error(
        "resolution: 64 48 256 49\ncamera-focus: 0 1 0\n",
        1,
        23,
        "leave at least 1 pixel",
    );
}

#[test]
fn missing_texture_file_names_both_places() {
    let err = parse(&h(
        "object: sphere\nradius: 1\ntexture: image\nimage: nope.ppm\n",
    ))
    .unwrap_err();
    let LegacyError::MissingFile {
        what,
        tried,
        location,
    } = &err
    else {
        panic!("expected MissingFile, got {err}");
    };
    assert!(what.contains("texture image `nope.ppm`"));
    assert_eq!(
        tried,
        &vec![
            legacy_dir().join("nope.ppm"),
            std::env::current_dir().unwrap().join("nope.ppm")
        ]
    );
    let loc = location.as_ref().unwrap();
    assert_eq!((loc.line, loc.column), (6, 8));
}

#[test]
fn missing_obj_file_names_both_places() {
    let err = parse(&h("obj: nope.obj\n")).unwrap_err();
    let LegacyError::MissingFile { what, tried, .. } = &err else {
        panic!("expected MissingFile, got {err}");
    };
    assert!(what.contains("OBJ mesh `nope.obj`"));
    assert_eq!(tried.len(), 2);
}

#[test]
fn obj_with_out_of_range_index() {
    let dir = std::env::temp_dir().join(format!("raystage-legacy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap();
    let origin = SourceInfo::new(dir.join("s.nic"), &dir);
    let err = parse_str(&h("obj: bad.obj\n"), &origin).unwrap_err();
    let d = &err.diagnostics()[0];
    assert!(d.location.file.ends_with("bad.obj"));
    assert_eq!((d.location.line, d.location.column), (4, 7));
    assert!(
        d.message
            .contains("vertex index 9 is out of range: valid are 1..=3 or -3..=-1"),
        "{}",
        d.message
    );
    assert!(d.help.as_deref().unwrap().contains("s.nic:3:6"), "{d}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn empty_file() {
    assert_error("", 1, 1, "missing `resolution:`");
    assert_error("\n\n// nothing\n", 4, 1, "missing `resolution:`");
}

#[test]
fn binary_file() {
    let origin = SourceInfo::new("b.nic", ".");
    let err = parse_bytes(b"resolution: 1 1 256\n\x89PNG\0\0\x1a", &origin).unwrap_err();
    let d = &err.diagnostics()[0];
    assert!(
        d.message
            .contains("not a text file: invalid UTF-8 at byte offset 20"),
        "{}",
        d.message
    );
    assert_eq!((d.location.line, d.location.column), (2, 1));
    let err = parse_str("resolution: 1 1 256\nab\0", &origin).unwrap_err();
    let d = &err.diagnostics()[0];
    assert!(
        d.message.contains("NUL byte at byte offset 22"),
        "{}",
        d.message
    );
    assert_eq!((d.location.line, d.location.column), (2, 3));
}

#[test]
fn ten_megabyte_line_is_fast_and_quoted_briefly() {
    let start = std::time::Instant::now();
    let cases = [
        format!("{HEADER}{}", "x".repeat(10_000_000)),
        format!("{HEADER}camera-zoom: {}", "9".repeat(10_000_000)),
        format!("{HEADER}recursion: 1 {}", "a ".repeat(5_000_000)),
        format!("{HEADER}{}:", "q".repeat(10_000_000)),
        format!("{HEADER}ambient: 1 1 {}x", "1".repeat(10_000_000)),
    ];
    for text in &cases {
        let shown = match parse(text) {
            Ok(s) => s
                .warnings
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("\n"),
            Err(e) => e.to_string(),
        };
        assert!(!shown.is_empty());
        assert!(
            shown.len() < 1200,
            "message too long: {} chars",
            shown.len()
        );
    }
    assert!(start.elapsed().as_secs() < 20, "took {:?}", start.elapsed());
}

#[test]
fn very_many_lines() {
    let mut text = String::from(HEADER);
    for i in 0..100_000 {
        text.push_str(&format!(
            "object: sphere\norigin: {i} 0 0\nradius: 1\nstray heading {i}\n"
        ));
    }
    let s = parse(&text).unwrap();
    assert_eq!(s.items.len(), 100_000);
    assert!(s.warnings.len() <= 201);
    assert!(
        s.warnings
            .last()
            .unwrap()
            .message
            .contains("more warnings not shown")
    );
}

#[test]
fn unterminated_block_comment() {
    let d = assert_error(
        &h("ambient: 0 0 0 /* open\nrecursion: 2\n"),
        3,
        16,
        "unterminated block comment",
    );
    assert!(d.to_string().contains("^^"));
}

#[test]
fn block_comments_span_lines() {
    let s = parse(&h("/*\nrecursion: 9\n*/\nrecursion: /* inline */ 3\n")).unwrap();
    assert_eq!(s.recursion, 3);
}

#[test]
fn stray_lines_are_warnings() {
    let w = warnings(&h("Camera\nobject: sphere\nradius: 1\nresolution 1 2 3\n"));
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(w[0].contains("ignored line 3"));
    let s = parse(&h("resolution 1 2 3\n")).unwrap();
    assert_eq!(
        s.warnings[0].help.as_deref(),
        Some("did you mean `resolution:`? commands end with a colon")
    );
}

#[test]
fn no_effect_warnings() {
    let w = warnings(&h(
        "object: sphere\nradius: 1\nnormal: 0 0 1\ncolor3: 1 1 1\n",
    ));
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(w[0].contains("`normal:` has no effect on sphere"));
    assert!(w[1].contains("`color3:` has no effect"));
    let w = warnings(&h("shadow-sample: 4\n"));
    assert!(w[0].contains("`shadow-sample:` has no effect"));
    let w = warnings(&h("object: light\ntexture: checker\n"));
    assert!(w[0].contains("has no effect on light"));
}

#[test]
fn texture_rules() {
    let s = parse(&h("object: sphere\nradius: 1\ntexture: bump\n")).unwrap();
    assert!(
        s.warnings[0]
            .message
            .contains("`texture: bump` is not supported")
    );
    assert_error(
        &h("object: sphere\nradius: 1\ntexture: image\n"),
        5,
        1,
        "`texture: image` without an `image:`",
    );
    assert_error(
        &h("object: sphere\nradius: 1\ntexture: wood\n"),
        5,
        10,
        "unknown value `wood`",
    );
    let s = parse(&h("object: sphere\nradius: 1\nimage: earth2.ppm\n")).unwrap();
    assert!(
        s.warnings[0]
            .message
            .contains("`image:` has no effect without `texture: image`")
    );
    let s = parse(&h(
        "object: sphere\nradius: 1\ntexture: image\nimage: earth2.ppm\n",
    ))
    .unwrap();
    let o = s.objects().next().unwrap();
    assert_eq!(o.texture, Some(TextureKind::Image));
    assert_eq!(
        o.image.as_deref(),
        Some(legacy_dir().join("earth2.ppm").as_path())
    );
    assert_error(
        &h("object: plane\nnormal: 0 0 1\ntexture-scale: 0\n"),
        5,
        16,
        "`texture-scale:` must be > 0",
    );
}

#[test]
fn radius_rules() {
    assert_error(&h("object: sphere\nradius: 0\n"), 4, 9, "must be > 0");
    assert_error(&h("object: light\nradius: -1\n"), 4, 9, "must be >= 0");
    assert_error(
        &h("object: sphere\norigin: 0 0 0\n"),
        3,
        1,
        "sphere has no `radius:`",
    );
    let s = parse(&h("object: light\nradius: 0\n")).unwrap();
    let l = s.lights().next().unwrap();
    assert_eq!((l.radius, l.light_intensity()), (0.0, 1.0));
}

#[test]
fn triangle_vertices() {
    let s = parse(&h("object: triangle\nvert: 1 0 0\nvert: 0 1 0\nvert: 0 0 1\nobject: triangle\nvert1: 1 0 0\nvert2: 0 1 0\nvert3: 0 0 1\n")).unwrap();
    let t: Vec<_> = s.objects().collect();
    assert_eq!(
        t[0].verts,
        vec![[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]],
        "push-front order"
    );
    assert_eq!(
        t[1].verts,
        vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    );
    assert_error(
        &h("object: triangle\nvert: 1 0 0\nvert: 0 1 0\nvert: 0 0 1\nvert: 1 1 1\n"),
        7,
        1,
        "this is number 4",
    );
    assert_error(
        &h("object: triangle\nvert: 1 0 0\nvert: 0 1 0\n"),
        3,
        1,
        "triangle is missing vertex 3",
    );
    assert_error(
        &h("object: triangle\nvert: 0 0 0\nvert: 1 1 1\nvert: 2 2 2\n"),
        3,
        1,
        "degenerate triangle",
    );
}

#[test]
fn poly_vertices() {
    let s = parse(&h(
        "object: poly\nvert: 0 0 0\nvert: 1 0 0\nvert: 1 1 0\nvert: 0 1 0\n",
    ))
    .unwrap();
    let p = s.objects().next().unwrap();
    assert_eq!(p.kind, ObjectKind::Poly);
    assert_eq!(p.verts.len(), 4);
    assert_eq!(p.verts[1], [1.0, 0.0, 0.0], "file order");
    assert_error(
        &h("object: poly\nvert: 0 0 0\nvert: 1 0 0\n"),
        3,
        1,
        "at least 3",
    );
    let w = warnings(&h(
        "object: poly\nvert: 0 0 0\nvert: 1 0 0\nvert: 1 1 0\nvert: 0 1 1\n",
    ));
    assert!(w[0].contains("not planar"));
}

#[test]
fn later_duplicates_override() {
    let s = parse(&h("recursion: 1\nrecursion: 4\nobject: sphere\nradius: 1\nradius: 2\ncamera-zoom: 3\ncolor: 1 0 0\n")).unwrap();
    assert_eq!(s.recursion, 4);
    assert_eq!(s.camera.zoom, 3.0);
    let o = s.objects().next().unwrap();
    assert_eq!(
        (o.radius, o.color),
        (2.0, [1.0, 0.0, 0.0]),
        "global lines do not end the object"
    );
}

#[test]
fn obj_does_not_end_the_current_object() {
    let s = parse(&h(
        "object: sphere\nradius: 1\nobj: cube.obj\ncolor: 1 0 0\n",
    ))
    .unwrap();
    assert!(matches!(&s.items[0], Item::Object(o) if o.color == [1.0, 0.0, 0.0]));
    assert!(matches!(&s.items[1], Item::Mesh(_)));
}

#[test]
fn opacity_and_refraction() {
    let s = parse(&h(
        "object: sphere\nradius: 1\nopacity: 0.5\nrefraction: 1.5\nintensity: 1\n",
    ))
    .unwrap();
    let o = s.objects().next().unwrap();
    assert_eq!((o.opacity, o.refraction), (0.5, 1.5));
    assert!(o.full_bright());
    assert_error(
        &h("object: sphere\nradius: 1\nopacity: 2\n"),
        5,
        10,
        "in [0, 1]",
    );
    assert_error(
        &h("object: sphere\nradius: 1\nrefraction: 0\n"),
        5,
        13,
        "must be > 0",
    );
}

#[test]
fn several_errors_are_collected() {
    let err = parse(&h("banana: 1\nrecursion: x\norigin: 1 2 3\n")).unwrap_err();
    let lines: Vec<u32> = err.diagnostics().iter().map(|d| d.location.line).collect();
    assert_eq!(lines, vec![3, 4, 5]);
    assert!(err.to_string().ends_with("3 errors"));
}
