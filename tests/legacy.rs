//! Legacy `.nic` scenes: fidelity to the original's renders, the converter, bad input.

use std::path::{Path, PathBuf};

use crate::common::*;

fn legacy(name: &str) -> PathBuf {
    root().join("scenes/legacy").join(name)
}

fn all_nic() -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root().join("scenes/legacy")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "nic") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Mean absolute difference in levels after averaging both images over 8x8 blocks, over the
/// blocks `keep` accepts (block column, block row).
pub fn block_mad(a: &[u8], b: &[u8], w: u32, h: u32, keep: impl Fn(u32, u32) -> bool) -> f64 {
    let (bw, bh) = (w / 8, h / 8);
    let mut sum = 0.0;
    let mut n = 0usize;
    for by in 0..bh {
        for bx in 0..bw {
            if !keep(bx, by) {
                continue;
            }
            for ch in 0..3 {
                let (mut sa, mut sb) = (0.0, 0.0);
                for y in by * 8..by * 8 + 8 {
                    for x in bx * 8..bx * 8 + 8 {
                        let i = ((y * w + x) * 3 + ch) as usize;
                        sa += f64::from(a[i]);
                        sb += f64::from(b[i]);
                    }
                }
                sum += (sa - sb).abs() / 64.0;
                n += 1;
            }
        }
    }
    sum / n as f64
}

fn render_legacy(scene: &Path) -> (u32, u32, Vec<u8>) {
    render_rgb8(scene)
}

fn write_failure(name: &str, w: u32, h: u32, actual: &[u8], expected: &[u8]) -> PathBuf {
    let dir = scratch(&format!("legacy-{name}"));
    write_png(&dir.join("actual.png"), w, h, actual);
    write_png(&dir.join("diff.png"), w, h, &diff_image(actual, expected));
    dir
}

#[test]
fn scene3_uniform_matches_reference_pixel_by_pixel() {
    let (w, h, actual) = render_legacy(&legacy("reference/scene3_uniform.nic"));
    let (rw, rh, reference) = read_rgb8(&legacy("reference/scene3_uniform.png"));
    assert_eq!((w, h), (rw, rh));
    let d = diff(&actual, &reference, 2);
    if d.within < 0.99 || d.psnr < 35.0 {
        let dir = write_failure("scene3_uniform", w, h, &actual, &reference);
        panic!(
            "scene3_uniform: {d:?} (need >= 99% within 2 levels, PSNR >= 35 dB); see {}",
            dir.display()
        );
    }
}

fn random_scene(scene: &str, reference: &str, keep: impl Fn(u32, u32) -> bool) {
    let (w, h, actual) = render_legacy(&legacy(scene));
    random_scene_rendered(scene, (w, h, &actual), reference, keep);
}

/// [`random_scene`] for a render already made: `(width, height, RGB8)`.
fn random_scene_rendered(
    scene: &str,
    (w, h, actual): (u32, u32, &[u8]),
    reference: &str,
    keep: impl Fn(u32, u32) -> bool,
) {
    let (rw, rh, expected) = read_rgb8(&legacy(reference));
    assert_eq!((w, h), (rw, rh));
    let mad = block_mad(actual, &expected, w, h, keep);
    if mad > 1.5 {
        let dir = write_failure(scene.replace('/', "_").as_str(), w, h, actual, &expected);
        panic!(
            "{scene}: 8x8 block mean abs diff {mad:.3} > 1.5 levels; see {}",
            dir.display()
        );
    }
}

#[test]
fn scene3_random_matches_reference_over_blocks() {
    random_scene("scene3.nic", "reference/scene3.png", |_, _| true);
}

#[test]
fn obj_matches_reference_over_blocks() {
    random_scene("obj.nic", "reference/obj.png", |_, _| true);
}

#[test]
fn scene1_earth2_matches_reference_over_blocks() {
    random_scene(
        "reference/scene1_earth2.nic",
        "reference/scene1_earth2.png",
        |_, _| true,
    );
}

#[test]
fn scene2_matches_reference_over_blocks_outside_the_acne() {
    // Excluded: every 8x8 block in which some pixel's camera ray hits one of the two huge
    // spheres (radius 997 and 10002), which are the scene's two mirrors (reflection 1). The
    // original's single-precision maths with a fixed 1e-4 offset speckles them and what they
    // reflect ("acne"), a documented bug we do not reproduce; the mask comes from our own
    // closest-hit query, not from hand-drawn rectangles. It covers 47% of the blocks
    // (`docs/fidelity.md` shows it); the mirrors are tested against the legacy model in
    // `fidelity.rs` instead.
    let huge = huge_sphere_blocks(&legacy("scene2.nic"), 100.0);
    let excluded = huge.iter().filter(|&&b| b).count();
    assert!(
        excluded > 0 && excluded < huge.len() / 2,
        "mask covers {excluded} of {} blocks",
        huge.len()
    );
    let (w, h, actual) = crate::fidelity::scene2_rgb8();
    random_scene_rendered(
        "scene2.nic",
        (*w, *h, actual),
        "reference/scene2.png",
        |bx, by| !huge[(by * 80 + bx) as usize],
    );
}

/// For a 640-wide image: which 8x8 blocks contain a pixel whose camera ray hits a sphere of
/// radius above `min_radius`.
pub fn huge_sphere_blocks(scene: &Path, min_radius: f64) -> Vec<bool> {
    use raystage_core::Ray;
    let mut e = engine_with(scene);
    e.run_until("link").expect("runs to link");
    let (w, h) = (e.settings().width, e.settings().height);
    assert_eq!(w, 640);
    let basis = e
        .resources()
        .get::<raystage_engine::stages::camera::CameraView>()
        .unwrap()
        .0;
    let geometry = e
        .resources()
        .get::<raystage_engine::SceneGeometry>()
        .unwrap();
    let tables = e.resources().get::<raystage_engine::SceneTables>().unwrap();
    let mut blocks = vec![false; ((w / 8) * (h / 8)) as usize];
    for y in 0..h {
        for x in 0..w {
            let ray: Ray = basis.ray(f64::from(x) + 0.5, f64::from(y) + 0.5);
            if let Some(hit) = geometry.closest(&ray, f64::INFINITY) {
                let entity = tables.entity(hit.object);
                if e.world()
                    .get::<&raystage_shapes::Sphere>(entity)
                    .is_ok_and(|s| s.radius > min_radius)
                {
                    blocks[((y / 8) * (w / 8) + x / 8) as usize] = true;
                }
            }
        }
    }
    blocks
}

#[test]
fn every_legacy_scene_loads_and_the_unpublished_texture_is_a_clear_error() {
    let files = all_nic();
    assert!(files.len() >= 9, "{files:?}");
    for f in files {
        let mut e = raystage_plugins::default_engine();
        let r = raystage::load_scene(&mut e, &f);
        if f.ends_with("scenes/legacy/scene1.nic") {
            let msg = format!("{:#}", r.expect_err("earth.ppm was never published"));
            assert!(msg.contains("earth.ppm"), "{msg}");
            assert!(
                msg.contains("scenes/legacy/earth.ppm"),
                "names the scene directory: {msg}"
            );
        } else {
            r.unwrap_or_else(|e| panic!("{}: {e:#}", f.display()));
        }
    }
}

#[test]
fn converted_ron_files_are_current_and_load_to_the_same_world() {
    let e = raystage_plugins::default_engine();
    for nic in all_nic() {
        if nic.ends_with("scenes/legacy/scene1.nic") {
            continue;
        }
        let ron = nic.with_extension("ron");
        let fresh = raystage::scene_load::convert_legacy(&nic, &ron, &e).unwrap();
        let checked_in = std::fs::read_to_string(&ron).unwrap_or_else(|_| {
            panic!(
                "{} missing: run `raystage convert {}`",
                ron.display(),
                nic.display()
            )
        });
        assert!(
            fresh == checked_in,
            "{} is stale: run `raystage convert {}`",
            ron.display(),
            nic.display()
        );
        // The RON world equals the legacy world: write both back out and compare.
        let mut a = raystage_plugins::default_engine();
        raystage::load_scene(&mut a, &nic).unwrap();
        let mut b = raystage_plugins::default_engine();
        raystage::load_scene(&mut b, &ron).unwrap();
        let wa = raystage_engine::scene_file::write(a.world(), a.settings(), a.registry(), "", &[])
            .unwrap();
        let wb = raystage_engine::scene_file::write(b.world(), b.settings(), b.registry(), "", &[])
            .unwrap();
        assert!(wa == wb, "{}: worlds differ", nic.display());
    }
}

#[test]
fn rendering_converted_ron_gives_identical_bytes() {
    let dir = scratch("legacy-convert-bytes");
    for name in ["reference/scene3_uniform", "obj"] {
        let a = dir.join(format!("{}-nic.ppm", name.replace('/', "_")));
        let b = dir.join(format!("{}-ron.ppm", name.replace('/', "_")));
        let nic = legacy(&format!("{name}.nic"));
        let ron = legacy(&format!("{name}.ron"));
        for (scene, out) in [(&nic, &a), (&ron, &b)] {
            let o = raystage(&[
                "render",
                scene.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "-q",
            ]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        }
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{name}: bytes differ"
        );
    }
}

/// Renders `text` as a legacy scene; must fail cleanly with `phrase` (and `loc` if given).
fn bad(name: &str, text: &[u8], loc: Option<&str>, phrase: &str) {
    let dir = scratch(&format!("legacy-bad-{name}"));
    let scene = dir.join("bad.nic");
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
    assert!(!err.contains("panicked"), "{name}: {err}");
    // One label per message: diagnostics carry their own `error:`.
    assert!(
        !err.contains("error: error"),
        "{name}: doubled label in:\n{err}"
    );
    if let Some(loc) = loc {
        let want = format!("bad.nic:{loc}");
        assert!(err.contains(&want), "{name}: expected {want} in:\n{err}");
    }
    assert!(
        err.contains(phrase),
        "{name}: expected `{phrase}` in:\n{err}"
    );
}

const OK: &str = "resolution: 8 6 256\ncamera-focus: 0 1 0\n";

#[test]
fn bad_legacy_input_fails_cleanly() {
    bad(
        "unknown",
        format!("{OK}frobnicate: 1\n").as_bytes(),
        Some("3:1"),
        "unknown command",
    );
    bad(
        "misspelt",
        format!("{OK}camera-zom: 2\n").as_bytes(),
        Some("3:1"),
        "camera-zoom:",
    );
    bad(
        "trailing-x",
        format!("{OK}camera-zoom: 1.5x\n").as_bytes(),
        Some("3:14"),
        "1.5x",
    );
    bad(
        "nan",
        format!("{OK}camera-zoom: nan\n").as_bytes(),
        Some("3:14"),
        "nan",
    );
    bad(
        "inf",
        format!("{OK}camera-origin: 0 inf 0\n").as_bytes(),
        Some("3:"),
        "inf",
    );
    bad(
        "huge",
        format!("{OK}camera-origin: 0 1e39 0\n").as_bytes(),
        Some("3:"),
        "1e39",
    );
    bad(
        "few-args",
        format!("{OK}camera-origin: 1 2\n").as_bytes(),
        Some("3:"),
        "3",
    );
    bad(
        "frac-recursion",
        format!("{OK}recursion: 1.5\n").as_bytes(),
        Some("3:"),
        "recursion:",
    );
    bad(
        "object-type",
        format!("{OK}object: cube\n").as_bytes(),
        Some("3:"),
        "cube",
    );
    bad(
        "prop-first",
        format!("{OK}origin: 1 2 3\n").as_bytes(),
        Some("3:1"),
        "object:",
    );
    bad(
        "zero-normal",
        format!("{OK}object: plane\nnormal: 0 0 0\n").as_bytes(),
        Some("4:"),
        "normal",
    );
    bad(
        "zero-focus",
        b"resolution: 8 6 256\ncamera-focus: 0 0 0\n",
        Some("2:"),
        "camera-focus:",
    );
    bad(
        "z-focus",
        b"resolution: 8 6 256\ncamera-focus: 0 0 -3\n",
        Some("2:"),
        "camera-focus:",
    );
    bad(
        "zoom-zero",
        format!("{OK}camera-zoom: 0\n").as_bytes(),
        Some("3:"),
        "camera-zoom:",
    );
    bad(
        "no-resolution",
        b"camera-focus: 0 1 0\n",
        None,
        "resolution:",
    );
    bad(
        "levels",
        b"resolution: 8 6 257\ncamera-focus: 0 1 0\n",
        Some("1:"),
        "256",
    );
    bad("empty", b"", None, "resolution:");
    bad(
        "binary",
        &[0x89, b'P', b'N', b'G', 0, 0, 1, 2, 0xff, 0xfe],
        None,
        "not a text file",
    );
    bad(
        "block",
        format!("{OK}/*\nobject: sphere\n").as_bytes(),
        Some("3:"),
        "/*",
    );
    let mut long = OK.to_string();
    long.push_str("// fine\nobject: sphere\nradius: 1\ncolor: ");
    long.push_str(&"1 ".repeat(5_000_000));
    long.push('x');
    let start = std::time::Instant::now();
    bad("long-line", long.as_bytes(), Some("6:"), "bytes long");
    assert!(
        start.elapsed().as_secs() < 20,
        "10 MB line took {:?}",
        start.elapsed()
    );
}

#[test]
fn texture_that_is_not_an_image_and_bad_obj_fail_cleanly() {
    let dir = scratch("legacy-bad-files");
    std::fs::write(dir.join("fake.ppm"), b"this is not an image").unwrap();
    std::fs::write(dir.join("bad.obj"), b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n").unwrap();
    let out = dir.join("out.ppm");
    for (name, body, phrase) in [
        (
            "tex",
            "object: sphere\nradius: 1\ntexture: image\nimage: fake.ppm\n",
            "fake.ppm",
        ),
        ("obj", "obj: bad.obj\n", "bad.obj"),
    ] {
        let scene = dir.join(format!("{name}.nic"));
        std::fs::write(&scene, format!("{OK}{body}")).unwrap();
        let o = raystage(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name} must fail");
        assert!(!out.exists(), "{name}: no output");
        assert!(
            err.contains(phrase) && !err.contains("panicked"),
            "{name}: {err}"
        );
    }
}

#[test]
fn crlf_scene_renders_like_lf() {
    let dir = scratch("legacy-crlf");
    let text = std::fs::read_to_string(legacy("reference/scene3_uniform.nic")).unwrap();
    let small = text
        .replace("640 480", "64 48")
        .replace("file-name: scene3_uniform.ppm", "");
    let lf = dir.join("lf.nic");
    let crlf = dir.join("crlf.nic");
    std::fs::write(&lf, &small).unwrap();
    std::fs::write(&crlf, small.replace('\n', "\r\n")).unwrap();
    let mut outs = Vec::new();
    for s in [&lf, &crlf] {
        let out = s.with_extension("ppm");
        let o = raystage(&[
            "render",
            s.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outs.push(std::fs::read(out).unwrap());
    }
    assert!(outs[0] == outs[1]);
}

#[test]
fn file_name_is_honoured_unless_output_is_given() {
    let dir = scratch("legacy-file-name");
    let text = format!(
        "resolution: 8 6 256\ncamera-focus: 0 1 0\nfile-name: {}\n",
        dir.join("named.ppm").display()
    );
    let scene = dir.join("s.nic");
    std::fs::write(&scene, text).unwrap();
    assert!(
        raystage(&["render", scene.to_str().unwrap(), "-q"])
            .status
            .success()
    );
    assert!(dir.join("named.ppm").exists());
    let other = dir.join("other.png");
    assert!(
        raystage(&[
            "render",
            scene.to_str().unwrap(),
            "-q",
            "-o",
            other.to_str().unwrap()
        ])
        .status
        .success()
    );
    assert!(other.exists());
}
