//! The original's scene files: all load (except scene1.nic's missing texture), with the
//! expected values.

mod common;

use std::path::{Path, PathBuf};

use common::legacy_dir;
use raystage_legacy::{
    Dialect, Item, LegacyError, ObjectKind, SampleMethod, SourceInfo, TextureKind, parse_file,
    parse_str,
};

fn nic_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            nic_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "nic") {
            out.push(p);
        }
    }
}

#[test]
fn every_legacy_scene_parses() {
    let dir = legacy_dir();
    let mut files = Vec::new();
    nic_files(&dir, &mut files);
    assert!(files.len() >= 10, "found only {files:?}");
    let broken = dir.join("scene1.nic");
    for f in &files {
        let result = parse_file(f);
        if *f == broken {
            continue;
        }
        match result {
            Ok(s) => {
                for w in &s.warnings {
                    eprintln!("{w}");
                }
            }
            Err(e) => panic!("{} failed:\n{e}", f.display()),
        }
    }
}

#[test]
fn scene1_names_both_places_for_the_missing_earth_texture() {
    let dir = legacy_dir();
    let err = parse_file(&dir.join("scene1.nic")).unwrap_err();
    let LegacyError::MissingFile {
        what,
        tried,
        location,
    } = &err
    else {
        panic!("expected MissingFile, got {err}");
    };
    assert!(what.contains("earth.ppm"), "{what}");
    assert_eq!(tried.len(), 2, "{tried:?}");
    assert_eq!(tried[0], dir.join("earth.ppm"));
    assert_eq!(tried[1], std::env::current_dir().unwrap().join("earth.ppm"));
    let location = location.as_ref().unwrap();
    assert_eq!((location.line, location.column), (30, 8));
    let text = err.to_string();
    assert!(
        text.contains(&tried[0].display().to_string())
            && text.contains(&tried[1].display().to_string())
    );
}

#[test]
fn scene3_values() {
    let s = parse_file(&legacy_dir().join("scene3.nic")).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.dialect, Dialect::Nic2016);
    let r = s.resolution;
    assert_eq!((r.width, r.height, r.levels, r.div), (640, 480, 256, 1));
    assert_eq!((r.effective_width(), r.effective_height()), (640, 480));
    assert_eq!(s.file_name.as_deref(), Some("scene1.ppm"));
    assert_eq!(s.output_log, None);
    assert_eq!(s.camera.origin, [2.0, -6.0, 2.0]);
    assert_eq!(s.camera.focus, [-0.5, 1.0, 0.0]);
    assert_eq!(s.camera.zoom, 1.0);
    assert_eq!(s.recursion, 1);
    assert_eq!(s.supersample, 4);
    assert_eq!(s.sample_method, SampleMethod::Random);
    assert_eq!(s.ambient, [0.0; 3]);
    assert!(!s.soft_shadows && !s.effective_soft_shadows());
    assert!(!s.occlusion);
    assert_eq!(s.occlusion_samples, 25);
    assert_eq!(s.occlusion_radius, 1.0);
    assert_eq!(s.occlusion_method, SampleMethod::Random);

    let objects: Vec<_> = s.objects().collect();
    assert_eq!(objects.len(), 3);
    assert_eq!(s.items.len(), 3);

    let light = objects[0];
    assert_eq!(light.kind, ObjectKind::Light);
    assert_eq!((light.location.line, light.location.column), (11, 1));
    assert_eq!(light.radius, 1.0);
    assert_eq!(light.origin, [0.0, -15.0, 15.0]);
    assert_eq!(light.intensity, Some(0.9));
    assert_eq!(light.light_intensity(), 0.9);
    assert_eq!(light.color, [1.0; 3]);

    let sphere = objects[1];
    assert_eq!(sphere.kind, ObjectKind::Sphere);
    assert_eq!(sphere.location.line, 17);
    assert_eq!(sphere.origin, [0.0, 0.0, 1.0]);
    assert_eq!(sphere.radius, 1.0);
    assert_eq!(sphere.texture_scale, 0.05);
    assert_eq!(sphere.texture, None);
    assert_eq!(sphere.color, [1.0; 3]);
    assert_eq!(sphere.color2, [0.0; 3]);
    assert_eq!(sphere.reflection, 0.4);
    assert_eq!(sphere.intensity, None);
    assert!(!sphere.full_bright());
    assert_eq!((sphere.opacity, sphere.refraction), (0.0, 1.0));
    assert_eq!(sphere.image, None);

    let plane = objects[2];
    assert_eq!(plane.kind, ObjectKind::Plane);
    assert_eq!(plane.location.line, 24);
    assert_eq!(plane.origin, [0.0; 3]);
    assert_eq!(plane.normal, [0.0, 0.0, 1.0]);
    assert_eq!(plane.texture, Some(TextureKind::Checker));
    assert_eq!(plane.texture_scale, 2.0);
    assert_eq!(plane.color, [0.1; 3]);
    assert_eq!(plane.color2, [1.0; 3]);
    assert_eq!(plane.reflection, 0.0);
    assert!(plane.verts.is_empty());
    assert_eq!(s.output_file_name(), "scene1.ppm");
}

#[test]
fn obj_nic_imports_the_cube_first() {
    let s = parse_file(&legacy_dir().join("obj.nic")).unwrap();
    assert_eq!(s.items.len(), 3);
    let Item::Mesh(m) = &s.items[0] else {
        panic!("first item is not the mesh: {:?}", s.items[0])
    };
    assert!(m.path.ends_with("cube.obj"));
    assert_eq!((m.location.line, m.location.column), (11, 6));
    assert!(m.negate_z);
    assert_eq!(m.mesh.positions.len(), 8);
    assert_eq!(m.mesh.triangles.len(), 12);
    assert_eq!(m.mesh.positions[1], [1.0, -1.0, 1.0]);
    assert_eq!(m.world_positions()[1], [1.0, -1.0, -1.0]);
    assert_eq!(m.mesh.triangles[0].v, [0, 1, 3]);
    assert!(matches!(&s.items[1], Item::Object(o) if o.kind == ObjectKind::Light));
    assert!(
        matches!(&s.items[2], Item::Object(o) if o.kind == ObjectKind::Plane && o.reflection == 0.99)
    );
}

#[test]
fn dialect_2020_is_detected() {
    let dir = legacy_dir().join("nineclicks2020");
    let s = parse_file(&dir.join("scene3.nic")).unwrap();
    assert_eq!(s.dialect, Dialect::Nic2020);
    assert_eq!(s.resolution.div, 1);
    assert_eq!(s.occlusion_samples, 16);
    assert_eq!(s.occlusion_method, SampleMethod::Uniform);
    assert_eq!(s.output_log.as_deref(), Some("out.txt"));
    assert!(s.effective_soft_shadows());
    assert!(matches!(s.items.last(), Some(Item::Mesh(_))));
    let s = parse_str(
        "resolution: 64 48 256 4\ncamera-focus: 0 1 0\n",
        &SourceInfo::new("t.nic", "."),
    )
    .unwrap();
    assert_eq!(s.dialect, Dialect::Nic2020);
    assert_eq!(
        (
            s.resolution.effective_width(),
            s.resolution.effective_height()
        ),
        (16, 12)
    );
    let s = parse_str(
        "resolution: 64 48 256\ncamera-focus: 0 1 0\n",
        &SourceInfo::new("t.nic", "."),
    )
    .unwrap();
    assert_eq!(s.dialect, Dialect::Nic2016);
    assert_eq!(s.output_file_name(), "t.ppm");
}

#[test]
fn crlf_parses_identically_to_lf() {
    for name in [
        "scene3.nic",
        "scene2.nic",
        "pyramid.nic",
        "nineclicks2016/scene1.nic",
    ] {
        let path = legacy_dir().join(name);
        let lf = std::fs::read_to_string(&path)
            .unwrap()
            .replace("\r\n", "\n");
        let crlf = lf.replace('\n', "\r\n");
        let origin = SourceInfo::for_file(&path);
        let a = parse_str(&lf, &origin).unwrap();
        let b = parse_str(&crlf, &origin).unwrap();
        assert_eq!(a, b, "{name}");
    }
    // Also with block comments, trailing spaces and CRLF.
    let text = "resolution: 64 48 256\n/*   \nnot: parsed\n*/  \ncamera-focus: 0 1 0 /* x */\n";
    let a = common::parse(text).unwrap();
    let b = common::parse(&text.replace('\n', "\r\n")).unwrap();
    assert_eq!(a, b);
    assert!(a.warnings.is_empty(), "{:?}", a.warnings);
}
