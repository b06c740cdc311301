//! The OBJ reader on the real meshes and on hand-written edge cases.

mod common;

use std::path::Path;

use common::{legacy_dir, meshes_dir};
use raystage_legacy::{LegacyError, ObjTriangle, parse_obj_str, read_obj};

fn obj(text: &str) -> Result<raystage_legacy::ObjMesh, LegacyError> {
    parse_obj_str(text, Path::new("t.obj"))
}

const SQUARE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 2 0\n";

#[test]
fn negative_indices_are_relative() {
    let m = obj(&format!("{SQUARE}f -5 -4 -3\nv 9 9 9\nf -1 -2 -3\n")).unwrap();
    assert_eq!(m.triangles[0].v, [0, 1, 2]);
    assert_eq!(m.triangles[1].v, [5, 4, 3]);
}

#[test]
fn slash_forms() {
    let text = format!(
        "{SQUARE}vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf 1/1 2/2 3/3\nf 1//1 2//1 3//1\nf 1 2 3\nf -5/-3/-1 -4/-2/-1 -3/-1/-1\n"
    );
    let m = obj(&text).unwrap();
    let t = &m.triangles;
    assert_eq!(
        t[0],
        ObjTriangle {
            v: [0, 1, 2],
            vt: Some([0, 1, 2]),
            vn: Some([0, 0, 0])
        }
    );
    assert_eq!(
        t[1],
        ObjTriangle {
            v: [0, 1, 2],
            vt: Some([0, 1, 2]),
            vn: None
        }
    );
    assert_eq!(
        t[2],
        ObjTriangle {
            v: [0, 1, 2],
            vt: None,
            vn: Some([0, 0, 0])
        }
    );
    assert_eq!(
        t[3],
        ObjTriangle {
            v: [0, 1, 2],
            vt: None,
            vn: None
        }
    );
    assert_eq!(t[4], t[0]);
}

#[test]
fn quads_and_pentagons_are_fans_in_file_order() {
    let m = obj(&format!("{SQUARE}f 1 2 3 4\nf 1 2 3 5 4\n")).unwrap();
    let v: Vec<[u32; 3]> = m.triangles.iter().map(|t| t.v).collect();
    assert_eq!(
        v,
        vec![[0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 2, 4], [0, 4, 3]]
    );
}

#[test]
fn out_of_range_index_is_an_error_with_position() {
    let err = obj(&format!("{SQUARE}f 1 2 6\n")).unwrap_err();
    let d = &err.diagnostics()[0];
    assert_eq!((d.location.line, d.location.column), (6, 7));
    assert!(
        d.message
            .contains("vertex index 6 is out of range: valid are 1..=5 or -5..=-1"),
        "{}",
        d.message
    );
    let err = obj(&format!("{SQUARE}f 1 2 -6\n")).unwrap_err();
    assert!(
        err.diagnostics()[0]
            .message
            .contains("index -6 is out of range")
    );
}

#[test]
fn ignored_statements_and_comments() {
    let m = obj(&format!("mtllib x.mtl\no thing\ng group\ns 1\nusemtl red\n{SQUARE}l 1 2\np 1\nf 1 2 3 # a comment\r\n")).unwrap();
    assert_eq!(m.triangles.len(), 1);
    assert_eq!(m.positions.len(), 5);
}

#[test]
fn legacy_meshes_load() {
    let cube = read_obj(&legacy_dir().join("cube.obj")).unwrap();
    assert_eq!((cube.positions.len(), cube.triangles.len()), (8, 12));
    for name in [
        "sphere.obj",
        "nick.obj",
        "bulldozer.obj",
        "nineclicks2020/sphere.obj",
    ] {
        let m = read_obj(&legacy_dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!m.triangles.is_empty(), "{name}");
    }
}

#[test]
fn bunny_loads_quickly() {
    let start = std::time::Instant::now();
    let m = read_obj(&meshes_dir().join("stanford-bunny.obj")).unwrap();
    let took = start.elapsed();
    assert_eq!(m.triangles.len(), 69_451);
    // The release-mode goal is well under a second; debug builds get slack.
    let limit = if cfg!(debug_assertions) { 10.0 } else { 1.0 };
    assert!(took.as_secs_f64() < limit, "took {took:?}");
}

#[test]
fn spot_has_texcoords() {
    let m = read_obj(&meshes_dir().join("spot.obj")).unwrap();
    assert_eq!(m.triangles.len(), 5_856);
    assert!(!m.texcoords.is_empty());
    assert!(m.triangles.iter().all(|t| t.vt.is_some()));
}

#[test]
fn teapot_loads() {
    let m = read_obj(&meshes_dir().join("teapot.obj")).unwrap();
    assert_eq!(m.triangles.len(), 6_320);
}

#[test]
fn missing_and_binary_files() {
    let err = read_obj(Path::new("/nonexistent/x.obj")).unwrap_err();
    assert!(matches!(err, LegacyError::Io { .. }), "{err}");
    let dir = std::env::temp_dir().join(format!("raystage-legacy-obj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("bin.obj");
    std::fs::write(&p, b"v 0 0 0\n\0\x01\x02").unwrap();
    let err = read_obj(&p).unwrap_err();
    assert!(
        err.diagnostics()[0].message.contains("not a text file"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
