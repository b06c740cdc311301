//! Malformed RON scenes: an error with file, line and column, a non-zero exit, no output file.

use crate::common::*;

fn check(name: &str, text: &str, line: usize, phrase: &str) {
    let dir = scratch(&format!("ron-errors-{name}"));
    let scene = dir.join(format!("{name}.ron"));
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out.ppm");
    let o = raystage(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{name}: must fail");
    assert!(!out.exists(), "{name}: no output file");
    let loc = format!("{}:{line}:", scene.display());
    assert!(
        err.contains(&loc),
        "{name}: expected location {loc} in:\n{err}"
    );
    assert!(
        err.contains(phrase),
        "{name}: expected `{phrase}` in:\n{err}"
    );
    assert!(!err.contains("panicked"), "{name}: panic:\n{err}");
}

const HEAD: &str =
    "Scene(\n    version: 2,\n    settings: (width: 8, height: 8),\n    entities: [\n";

#[test]
fn bad_syntax() {
    check(
        "syntax",
        &format!("{HEAD}        {{ \"Sphere\": (center: (0, 0, 1) radius: 1) }},\n    ],\n)\n"),
        5,
        "Expected",
    );
}

#[test]
fn unknown_component() {
    check(
        "component",
        &format!(
            "{HEAD}        {{ \"Sphere\": (center: (0, 0, 1), radius: 1) }},\n        {{ \"Spehre\": (center: (0, 0, 1), radius: 1) }},\n    ],\n)\n"
        ),
        6,
        "unknown component `Spehre` (did you mean `Sphere`?)",
    );
}

#[test]
fn unknown_field() {
    check(
        "field",
        &format!(
            "{HEAD}        {{ \"Sphere\": (center: (0, 0, 1), radius: 1, colour: 2) }},\n    ],\n)\n"
        ),
        5,
        "field named `colour`",
    );
}

#[test]
fn wrong_type() {
    check(
        "type",
        &format!(
            "{HEAD}        {{ \"Sphere\": (center: (0, 0, 1), radius: \"big\") }},\n    ],\n)\n"
        ),
        5,
        "in `Sphere`",
    );
}

#[test]
fn invalid_value() {
    check(
        "value",
        &format!("{HEAD}        {{ \"Sphere\": (center: (0, 0, 1), radius: -1) }},\n    ],\n)\n"),
        5,
        "sphere radius must be a finite number > 0",
    );
}

#[test]
fn wrong_version_and_unknown_setting() {
    check(
        "version",
        "Scene(version: 7, entities: [])\n",
        1,
        "scene version 7 is not supported",
    );
    check(
        "setting",
        "Scene(\n    version: 2,\n    settings: (width: 8, hieght: 8),\n    entities: [],\n)\n",
        3,
        "`hieght`",
    );
}

#[test]
fn missing_camera_is_a_clear_error() {
    let dir = scratch("ron-errors-camera");
    let scene = dir.join("nocam.ron");
    std::fs::write(&scene, format!("{HEAD}    ],\n)\n")).unwrap();
    let out = dir.join("out.ppm");
    let o = raystage(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(!out.exists());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("no entity has a Camera component"), "{err}");
}

#[test]
fn impossible_settings_are_errors_at_load_with_a_location() {
    check(
        "no-pixels",
        "Scene(\n    version: 2,\n    settings: (width: 0, height: 8),\n    entities: [],\n)\n",
        3,
        "has no pixels",
    );
    check(
        "huge",
        "Scene(\n    version: 2,\n    settings: (width: 100000, height: 100000),\n    entities: [],\n)\n",
        3,
        "would not fit in memory",
    );
}

/// Loads scene text through the library; the error's line, column and message.
fn load_error(text: &str) -> (usize, usize, String) {
    let e = raystage_plugins::default_engine();
    match raystage_engine::scene_file::load(text, std::path::Path::new("t.ron"), e.registry()) {
        Err(raystage_engine::SceneError::Parse {
            line,
            column,
            message,
            ..
        }) => (line, column, message),
        Err(other) => panic!("no position: {other}"),
        Ok(_) => panic!("accepted:\n{text}"),
    }
}

/// 1-based column of the first `needle` on 1-based `line` of `text`.
fn column_of(text: &str, line: usize, needle: &str) -> usize {
    let l = text.lines().nth(line - 1).unwrap();
    l.find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not on line {line}: {l}"))
        + 1
}

#[test]
fn an_invalid_value_points_at_its_field() {
    let text =
        format!("{HEAD}        {{ \"Sphere\": (center: (0, 0, 1), radius: -1) }},\n    ],\n)\n");
    let (line, column, message) = load_error(&text);
    assert_eq!((line, column), (5, 41), "{message}");
    assert_eq!(column, column_of(&text, 5, "radius: -1"));
    assert!(
        message.contains("in `Sphere`: sphere radius must be"),
        "{message}"
    );
}

#[test]
fn the_caret_under_a_bad_field_is_under_its_name() {
    let dir = scratch("ron-errors-caret");
    let scene = dir.join("caret.ron");
    let text =
        format!("{HEAD}        {{ \"Sphere\": (center: (0, 0, 1), radius: -1) }},\n    ],\n)\n");
    std::fs::write(&scene, &text).unwrap();
    let o = raystage(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        dir.join("o.ppm").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&format!("{}:5:41", scene.display())), "{err}");
    // The quoted line, then the caret line: the caret's offset is the field's.
    let lines: Vec<&str> = err.lines().collect();
    let quoted = lines
        .iter()
        .position(|l| l.starts_with(" 5 | "))
        .expect("quoted line");
    let src = &lines[quoted][" 5 | ".len()..];
    let caret = lines[quoted + 1].find('^').expect("caret") - " 5 | ".len();
    assert_eq!(&src[caret..caret + "radius".len()], "radius", "{err}");
}

#[test]
fn a_bad_field_on_a_later_line_of_its_component_is_found_there() {
    // The field comes after a comment and a nested value that mention its name.
    let text = format!(
        "{HEAD}        {{ \"Light\": (position: (0, 0, 9), /* intensity: 1 */\n                    color: (1, 1, 1), intensity: -2) }},\n    ],\n)\n"
    );
    let (line, column, message) = load_error(&text);
    assert_eq!(
        (line, column),
        (6, column_of(&text, 6, "intensity")),
        "{message}"
    );
    assert_eq!(column, 39);
    assert!(message.contains("light intensity"), "{message}");
}

#[test]
fn each_core_and_plugin_component_names_its_bad_field() {
    for (entity, field) in [
        (
            "\"Surface\": (reflection: 0.1, transmission: 2)",
            "transmission",
        ),
        ("\"Surface\": (ior: 0)", "ior"),
        (
            "\"Light\": (position: (0, 0, 9), half_size: -1)",
            "half_size",
        ),
        ("\"Camera\": (direction: (0, 1, 0), zoom: 0)", "zoom"),
        ("\"Plane\": (point: (0, 0, 0), normal: (0, 0, 0))", "normal"),
        (
            "\"Checker\": (color: (1, 1, 1), color2: (-1, 0, 0))",
            "color2",
        ),
        (
            "\"Torus\": (center: (0, 0, 0), axis: (0, 0, 1), major: 1, minor: 2)",
            "minor",
        ),
        (
            "\"Triangle\": (vertices: [(0, 0, 0), (1, 0, 0), (0, 1, 0)], uvs: Some([(0, 0), (1, 0), (0, inf)]))",
            "uvs",
        ),
    ] {
        let text = format!("{HEAD}        {{ {entity} }},\n    ],\n)\n");
        let (line, column, message) = load_error(&text);
        let want = column_of(&text, 5, &format!("{field}:"));
        assert_eq!((line, column), (5, want), "{entity}: {message}");
    }
}

#[test]
fn a_degenerate_triangle_points_at_its_vertices() {
    // Zero area is a fault of the three vertices together: the caret goes to their field.
    let entity = "{ \"Triangle\": (vertices: [(0, 0, 0), (1, 0, 0), (2, 0, 0)]) }";
    let text = format!("{HEAD}        {entity},\n    ],\n)\n");
    let (line, column, message) = load_error(&text);
    assert!(message.contains("zero area"), "{message}");
    assert_eq!(
        (line, column),
        (5, column_of(&text, 5, "vertices")),
        "{message}"
    );
}
