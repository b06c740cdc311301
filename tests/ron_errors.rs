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
    "Scene(\n    version: 1,\n    settings: (width: 8, height: 8),\n    entities: [\n";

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
        "Scene(\n    version: 1,\n    settings: (width: 8, hieght: 8),\n    entities: [],\n)\n",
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
        "Scene(\n    version: 1,\n    settings: (width: 0, height: 8),\n    entities: [],\n)\n",
        3,
        "has no pixels",
    );
    check(
        "huge",
        "Scene(\n    version: 1,\n    settings: (width: 100000, height: 100000),\n    entities: [],\n)\n",
        3,
        "would not fit in memory",
    );
}
