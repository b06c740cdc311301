//! Mitsuba 3 XML scenes through the CLI: they render, `convert` gives RON that renders the
//! identical image, and bad input fails with file:line:col, a non-zero exit and no output.

use std::path::{Path, PathBuf};

use crate::common::*;

fn fixture(name: &str) -> PathBuf {
    root().join("tests/fixtures/mitsuba").join(name)
}

fn run_ok(args: &[&str]) -> String {
    let o = raystage(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "raystage {args:?} failed:\n{err}");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Renders `scene` to `out` with tiny settings.
fn render(scene: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
        "--threads",
        "2",
    ];
    args.extend_from_slice(extra);
    run_ok(&args);
}

/// Renders the XML directly and through `convert` into another directory: same bytes.
fn same_image_both_ways(name: &str, defines: &[&str]) {
    let dir = scratch(&format!("mitsuba-{name}"));
    let xml = fixture(&format!("{name}.xml"));
    let direct = dir.join("direct.pfm");
    render(&xml, &direct, defines);

    let ron = dir.join("converted").join(format!("{name}.ron"));
    std::fs::create_dir_all(ron.parent().unwrap()).unwrap();
    let mut args = vec![
        "convert",
        xml.to_str().unwrap(),
        "-o",
        ron.to_str().unwrap(),
    ];
    args.extend_from_slice(defines);
    run_ok(&args);
    let via = dir.join("via-ron.pfm");
    render(&ron, &via, &[]);

    let (a, b) = (
        std::fs::read(&direct).unwrap(),
        std::fs::read(&via).unwrap(),
    );
    assert!(a.len() > 100, "{name}: empty image");
    assert!(
        a == b,
        "{name}: the converted RON renders a different image"
    );
}

#[test]
fn cornell_box_renders_and_converts_to_the_same_image() {
    same_image_both_ways("cornell-box", &["-D", "spp=2", "-D", "res=12"]);
}

#[test]
fn every_renderable_feature_converts_to_the_same_image() {
    // Mesh and bitmap paths are relative to the XML; the RON in another directory must be
    // re-rooted to still find them.
    same_image_both_ways(
        "features",
        &["-D", "spp=1", "-D", "width=12", "-D", "height=9"],
    );
}

#[test]
fn cornell_box_image_is_the_hand_written_rons() {
    let dir = scratch("mitsuba-vs-ron");
    let (a, b) = (dir.join("xml.pfm"), dir.join("ron.pfm"));
    render(
        &fixture("cornell-box.xml"),
        &a,
        &["-D", "res=256", "-D", "spp=1"],
    );
    let ron = root().join("scenes/pbr/cornell-box.ron");
    let text = std::fs::read_to_string(&ron)
        .unwrap()
        .replace("samples: 64", "samples: 1");
    let ron1 = dir.join("cornell-box.ron");
    std::fs::write(&ron1, text).unwrap();
    render(&ron1, &b, &[]);
    assert!(
        std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
        "the XML and scenes/pbr/cornell-box.ron differ"
    );
}

/// `text` as a scene file fails both `render` and `convert`: message with `file:line:col`,
/// non-zero exit, no output file.
fn check(name: &str, text: &str, line: usize, phrase: &str, extra: &[&str]) {
    let dir = scratch(&format!("mitsuba-error-{name}"));
    let scene = dir.join(format!("{name}.xml"));
    std::fs::write(&scene, text).unwrap();
    let (img, ron) = (dir.join("out.pfm"), dir.join("out.ron"));
    for cmd in ["render", "convert"] {
        let out = if cmd == "render" { &img } else { &ron };
        let mut args = vec![cmd, scene.to_str().unwrap(), "-o", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = raystage(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name} {cmd}: must fail");
        assert!(!out.exists(), "{name} {cmd}: no output file");
        if line > 0 {
            let loc = format!("{}:{line}:", scene.display());
            assert!(
                err.contains(&loc),
                "{name} {cmd}: expected {loc} in:\n{err}"
            );
        }
        assert!(
            err.contains(phrase),
            "{name} {cmd}: expected `{phrase}` in:\n{err}"
        );
        assert!(
            err.starts_with("error: "),
            "{name} {cmd}: one error label:\n{err}"
        );
        assert!(!err.contains("panicked"), "{name} {cmd}: panic:\n{err}");
    }
}

const HEAD: &str = r#"<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/><rfilter type="box"/></film>
    </sensor>
"#;

fn with(body: &str) -> String {
    format!("{HEAD}{body}\n</scene>\n")
}

#[test]
fn unknown_element() {
    check(
        "element",
        &with("    <medium type=\"homogeneous\"/>"),
        6,
        "<medium> is not supported",
        &[],
    );
}

#[test]
fn unknown_plugin() {
    check(
        "plugin",
        &with("    <shape type=\"disk\"/>"),
        6,
        "supported shapes: rectangle, cube, sphere, obj",
        &[],
    );
}

#[test]
fn unknown_property() {
    check(
        "property",
        &with(
            "    <shape type=\"cube\">\n        <float name=\"radius\" value=\"2\"/>\n    </shape>",
        ),
        7,
        "unknown property `radius` of <shape type=\"cube\">",
        &[],
    );
}

#[test]
fn wrong_property_type() {
    check(
        "type",
        &with("    <integrator type=\"path\"><float name=\"max_depth\" value=\"3\"/></integrator>"),
        6,
        "is an <integer>, not <float>",
        &[],
    );
}

#[test]
fn parameter_without_default() {
    check(
        "param",
        &with("    <shape type=\"sphere\"><float name=\"radius\" value=\"$r\"/></shape>"),
        6,
        "undefined parameter `$r`",
        &[],
    );
}

#[test]
fn unused_define() {
    check("define", &with(""), 0, "uses no `$spp`", &["-D", "spp=4"]);
}

#[test]
fn missing_file() {
    check(
        "missing",
        &with("    <shape type=\"obj\"><string name=\"filename\" value=\"gone.obj\"/></shape>"),
        6,
        "mesh `gone.obj` not found",
        &[],
    );
}

#[test]
fn malformed_xml() {
    check(
        "malformed",
        &with("    <shape type=\"cube\">"),
        7,
        "malformed XML",
        &[],
    );
}

#[test]
fn mitsuba_2_scene() {
    check(
        "version",
        &with("").replace("3.0.0", "2.2.1"),
        1,
        "the subset read is Mitsuba 3's",
        &[],
    );
}

#[test]
fn defines_need_an_xml_scene() {
    let o = raystage(&[
        "render",
        "scenes/pbr/cornell-box.ron",
        "-D",
        "spp=4",
        "-o",
        "target/test-scratch/never.pfm",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("Mitsuba XML scenes only"));
}
