//! Scenes lit by an `EnvMap` through the whole pipeline (scene file, `pbr-scene`, `path`),
//! with closed forms: the furnace (a white diffuse sphere is invisible against a constant
//! map) and the top of a sphere under a sky that darkens linearly towards the nadir.

use std::path::{Path, PathBuf};

use raystage_core::Rgb;
use raystage_engine::{Engine, EngineBuilder, Film};

fn engine() -> Engine {
    EngineBuilder::new()
        .add_plugin(raystage_engine::stages::CorePlugin)
        .add_plugin(raystage_shapes::SpherePlugin)
        .add_plugin(raystage_pbr::PbrPlugin)
        .build()
}

fn scratch(test: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("raystage-pbr-envmap-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes an equirectangular EXR of `w x h` texels, `texel(x, y)` with row 0 at the top.
fn write_exr(path: &Path, w: usize, h: usize, texel: impl Fn(usize, usize) -> Rgb + Sync) {
    exr::prelude::write_rgb_file(path, w, h, |x, y| {
        let t = texel(x, y);
        (t.x as f32, t.y as f32, t.z as f32)
    })
    .unwrap();
}

/// Renders `scene` (RON text, saved beside the map so its path resolves) and returns the film.
fn render(dir: &Path, scene: &str) -> Film {
    let path = dir.join("scene.ron");
    std::fs::write(&path, scene).unwrap();
    let mut e = engine();
    e.load_scene_file(&path).unwrap();
    e.settings_mut().output = None;
    e.run().unwrap();
    e.resources().get::<Film>().unwrap().clone()
}

/// Mean and standard error of the mean, per channel, of the film's pixels.
fn mean_and_error(film: &Film) -> (Rgb, Rgb) {
    let n = (film.width * film.height) as f64;
    let (mut sum, mut squares) = (Rgb::ZERO, Rgb::ZERO);
    for y in 0..film.height {
        for x in 0..film.width {
            let c = film.get(x, y);
            sum += c;
            squares += c * c;
        }
    }
    let mean = sum / n;
    let var = (squares / n - mean * mean) * (n / (n - 1.0));
    (mean, (var / n).map(f64::sqrt))
}

fn scene(camera: &str, map: &str, spp: u32, sphere: bool, rr: bool) -> String {
    let sphere = if sphere {
        r#"{ "Sphere": (center: (0, 0, 0), radius: 1), "Diffuse": (reflectance: Rgb((1, 1, 1))) },"#
    } else {
        ""
    };
    let rr_depth = if rr { 1 } else { 100 };
    format!(
        r#"Scene(
    version: 2,
    settings: (width: 12, height: 12, sample_method: Random, samples: {spp}, integrator: "path"),
    entities: [
        {{ "PathIntegrator": (max_depth: -1, rr_depth: {rr_depth}) }},
        {{ "Camera": {camera} }},
        {sphere}
        {{ "EnvMap": (path: "{map}", scale: 2.0) }},
    ],
)"#
    )
}

#[test]
fn a_white_sphere_is_invisible_in_a_constant_envmap() {
    let dir = scratch("furnace");
    let l = Rgb::new(0.4, 0.25, 0.1);
    write_exr(&dir.join("grey.exr"), 16, 8, |_, _| l);
    let want = l * 2.0;
    // The sphere fills the image: asin(1/3) = 19.5 degrees > the corners' 14.
    let camera = "(look_at: (origin: (0, 0, 3), target: (0, 0, 0), up: (0, 1, 0)), fov: 20)";
    for rr in [false, true] {
        let film = render(&dir, &scene(camera, "grey.exr", 64, true, rr));
        let (mean, se) = mean_and_error(&film);
        for c in 0..3 {
            assert!(
                se[c] > 0.0 && se[c] < 0.01 * want[c],
                "rr {rr}: standard error {se} (the sphere is not noisy?)"
            );
            assert!(
                (mean[c] - want[c]).abs() < 3.0 * se[c],
                "rr {rr}: mean {mean} +- {se}, want {want}"
            );
        }
    }
    // Without the sphere, every pixel is the map's value exactly.
    let film = render(&dir, &scene(camera, "grey.exr", 1, false, false));
    for y in 0..12 {
        for x in 0..12 {
            let c = film.get(x, y);
            assert!((c - want).abs().max_element() < 1e-6, "({x}, {y}): {c}");
        }
    }
}

#[test]
fn the_top_of_a_sphere_sees_the_upper_sky() {
    // The sky darkens linearly in theta from `top` at +y to black at -y (rows on the poles):
    // the top point of a white diffuse sphere reflects
    // 2 int_0^{pi/2} top (1 - theta / pi) cos sin dtheta = 3/4 top.
    // Mitsuba 3.9.1 renders the same scene as 2.9986 +- 0.0034 for top = 4.
    let dir = scratch("sky");
    let top = Rgb::new(4.0, 2.0, 1.0);
    let h = 9;
    write_exr(&dir.join("sky.exr"), 16, h, |_, y| {
        top * (1.0 - y as f64 / (h - 1) as f64)
    });
    // Looking straight down with a narrow view: every pixel sees the top within 1 degree.
    let camera = "(look_at: (origin: (0, 10, 0), target: (0, 0, 0), up: (0, 0, 1)), fov: 0.2)";
    let film = render(&dir, &scene(camera, "sky.exr", 256, true, false));
    let (mean, se) = mean_and_error(&film);
    let want = top * 0.75 * 2.0;
    for c in 0..3 {
        assert!(se[c] < 0.01 * want[c], "standard error {se}");
        assert!(
            (mean[c] - want[c]).abs() < 3.0 * se[c],
            "mean {mean} +- {se}, want {want} (a flipped map gives {})",
            top * 0.25 * 2.0
        );
    }
}

#[test]
fn a_missing_or_broken_map_is_an_error() {
    let dir = scratch("errors");
    let camera = "(look_at: (origin: (0, 0, 3), target: (0, 0, 0), up: (0, 1, 0)), fov: 20)";
    std::fs::write(dir.join("broken.exr"), b"\x76\x2f\x31\x01 not really").unwrap();
    for (map, says) in [("nope.exr", "not found"), ("broken.exr", "broken.exr")] {
        let path = dir.join("scene.ron");
        std::fs::write(&path, scene(camera, map, 1, true, false)).unwrap();
        let mut e = engine();
        e.load_scene_file(&path).unwrap();
        e.settings_mut().output = None;
        let err = e.run().unwrap_err().to_string();
        assert!(err.contains("EnvMap") && err.contains(says), "{err}");
    }
}
