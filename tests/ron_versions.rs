//! Scene versions: version 2 is written and read, version 1 still loads with its old names
//! mapped to the new ones and a deprecation note, and version 2 refuses the old names.

use std::path::{Path, PathBuf};

use raystage_engine::scene_file::{self, LoadedScene};

use crate::common::*;

fn fixture(name: &str) -> PathBuf {
    root().join("tests").join("fixtures").join(name)
}

fn load(path: &Path) -> LoadedScene {
    let e = raystage_plugins::default_engine();
    let text = std::fs::read_to_string(path).unwrap();
    scene_file::load(&text, path, e.registry())
        .unwrap_or_else(|err| panic!("{}: {err}", path.display()))
}

/// The scene written back out as version-2 text (no comments): equal text, equal scene.
fn canonical(scene: &LoadedScene) -> String {
    let e = raystage_plugins::default_engine();
    scene_file::write(&scene.world, &scene.settings, e.registry(), "", &[]).unwrap()
}

#[test]
fn a_version_1_file_loads_as_its_version_2_twin_with_a_note() {
    let v1 = load(&fixture("version-1.ron"));
    let v2 = load(&fixture("version-2.ron"));
    assert_eq!((v1.version, v2.version), (1, 2));
    assert_eq!(canonical(&v1), canonical(&v2));
    assert!(v2.warnings.is_empty(), "{:?}", v2.warnings);
    assert_eq!(v1.warnings.len(), 1, "{:?}", v1.warnings);
    let note = &v1.warnings[0];
    assert!(!note.contains('\n'), "one line: {note}");
    for phrase in [
        "scene version 1 is deprecated",
        "`opacity` is `transmission`",
        "`refraction` is `ior`",
        "`radius` is `half_size`",
        "raystage convert",
    ] {
        assert!(note.contains(phrase), "`{phrase}` missing: {note}");
    }
    // The renamed values arrived: a cube light and a glass surface.
    let mut q = v1.world.query::<&raystage_legacy_shading::Light>();
    assert!(q.iter().any(|(_, l)| l.half_size == 1.0));
    let mut q = v1.world.query::<&raystage_legacy_shading::Surface>();
    assert!(q.iter().any(|(_, s)| s.transmission == 0.9 && s.ior == 1.5));
}

#[test]
fn version_1_and_2_twins_render_the_same_bytes_and_only_1_warns() {
    let dir = scratch("ron-versions-render");
    let mut images = Vec::new();
    for name in ["version-1", "version-2"] {
        let out = dir.join(format!("{name}.ppm"));
        let scene = fixture(&format!("{name}.ron"));
        let o = raystage(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{name}: {err}");
        let warned: Vec<&str> = err.lines().filter(|l| l.starts_with("warning:")).collect();
        if name == "version-1" {
            assert_eq!(warned.len(), 1, "{err}");
            assert!(
                warned[0].starts_with(&format!("warning: {}: scene version 1", scene.display())),
                "{err}"
            );
        } else {
            assert!(warned.is_empty(), "{err}");
        }
        images.push(std::fs::read(&out).unwrap());
    }
    assert!(images[0] == images[1], "version 1 and 2 images differ");
}

#[test]
fn version_2_refuses_the_version_1_names_and_names_the_new_one() {
    let e = raystage_plugins::default_engine();
    for (entity, old, new) in [
        ("\"Surface\": (opacity: 0.5)", "opacity", "transmission"),
        ("\"Surface\": (refraction: 1.5)", "refraction", "ior"),
        (
            "\"Light\": (position: (0, 0, 9), radius: 1)",
            "radius",
            "half_size",
        ),
    ] {
        let text = format!(
            "Scene(\n    version: 2,\n    entities: [\n        {{ {entity} }},\n    ],\n)\n"
        );
        let err = scene_file::load(&text, Path::new("v2.ron"), e.registry())
            .err()
            .unwrap_or_else(|| panic!("accepted {entity}"));
        let raystage_engine::SceneError::Parse { line, message, .. } = err else {
            panic!("no position: {err}");
        };
        assert_eq!(line, 4, "{message}");
        assert!(message.contains(&format!("`{old}`")), "{message}");
        assert!(
            message.contains(&format!("scene version 2 renamed `{old}` to `{new}`")),
            "{message}"
        );
        // The same entity is fine in version 1.
        let v1 = text.replace("version: 2", "version: 1");
        assert!(scene_file::load(&v1, Path::new("v1.ron"), e.registry()).is_ok());
    }
}

#[test]
fn a_sphere_radius_is_not_renamed_in_version_1() {
    let e = raystage_plugins::default_engine();
    let text = "Scene(version: 1, entities: [{ \"Sphere\": (center: (0, 0, 0), radius: 2) }])";
    let s = scene_file::load(text, Path::new("v1.ron"), e.registry()).unwrap();
    let mut q = s.world.query::<&raystage_shapes::Sphere>();
    assert_eq!(q.iter().next().unwrap().1.radius, 2.0);
}

#[test]
fn other_versions_are_refused() {
    let e = raystage_plugins::default_engine();
    for v in [0, 3] {
        let text = format!("Scene(version: {v}, entities: [])");
        let Err(err) = scene_file::load(&text, Path::new("v.ron"), e.registry()) else {
            panic!("version {v} accepted");
        };
        assert!(
            err.to_string()
                .contains(&format!("scene version {v} is not supported")),
            "{err}"
        );
    }
}

#[test]
fn convert_rewrites_a_version_1_file_as_version_2() {
    let dir = scratch("ron-versions-convert");
    let input = dir.join("old.ron");
    std::fs::copy(fixture("version-1.ron"), &input).unwrap();
    let out = dir.join("new.ron");
    let o = raystage(&[
        "convert",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("version: 2,"), "{text}");
    assert!(
        !text.contains("opacity") && !text.contains("radius: 1,"),
        "{text}"
    );
    let converted = load(&out);
    assert!(converted.warnings.is_empty());
    assert_eq!(
        canonical(&converted),
        canonical(&load(&fixture("version-2.ron")))
    );
    // Without -o it would have to overwrite the input (and drop its comments): refused.
    let o = raystage(&["convert", input.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("-o"));
}

#[test]
fn every_scene_file_is_version_2() {
    let mut stack = vec![root().join("scenes")];
    let mut seen = 0;
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|x| x == "ron") {
                let scene = load(&path);
                assert_eq!(scene.version, 2, "{}", path.display());
                seen += 1;
            }
        }
    }
    assert!(seen >= 30, "only {seen} scenes found");
}
