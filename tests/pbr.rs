//! The `path` integrator against closed forms (furnace tests), within 3 estimated standard
//! errors, with and without Russian roulette.

use std::path::Path;

use raystage_core::Rgb;
use raystage_engine::{Film, RunReport};

/// Renders RON scene text; the film and the report.
pub fn render(ron: &str) -> (Film, RunReport) {
    let mut e = raystage_plugins::default_engine();
    e.load_scene_str(ron, Path::new("test.ron"))
        .unwrap_or_else(|err| panic!("scene loads: {err}"));
    e.settings_mut().output = None;
    let report = e.run().expect("renders");
    let film = e.resources().get::<Film>().expect("film").clone();
    (film, report)
}

/// Mean and standard error of the mean over the film's pixels (each an estimate of the
/// same value), per channel.
fn pixel_mean(film: &Film) -> (Rgb, Rgb) {
    let n = film.pixels.len() as f64;
    let mean = film.pixels.iter().copied().sum::<Rgb>() / n;
    let var = film
        .pixels
        .iter()
        .map(|p| (*p - mean) * (*p - mean))
        .sum::<Rgb>()
        / (n - 1.0);
    (mean, (var / n).powf(0.5))
}

fn assert_within_3_sigma(what: &str, film: &Film, expect: Rgb) {
    let (mean, se) = pixel_mean(film);
    for c in 0..3 {
        let tol = 3.0 * se[c] + 1e-12 * expect[c].abs().max(1.0);
        assert!(
            (mean[c] - expect[c]).abs() <= tol,
            "{what}: channel {c} mean {} vs closed form {} (3 sigma {})",
            mean[c],
            expect[c],
            3.0 * se[c]
        );
    }
    assert!(film.pixels.iter().all(|p| p.is_finite()), "{what}: finite");
}

/// A camera inside a closed box (a cube turned inside out) whose inside is diffuse with
/// albedo `a` and emits `l`.
fn closed_box(a: f64, l: f64, max_depth: i32, rr_depth: u32) -> String {
    format!(
        r#"Scene(version: 2,
  settings: (width: 24, height: 24, sample_method: Random, samples: 32, integrator: "path", seed: 3),
  entities: [
    {{ "PathIntegrator": (max_depth: {max_depth}, rr_depth: {rr_depth}) }},
    {{ "Camera": (look_at: (origin: (0.1, 0.2, 0), target: (0.3, 0, 1), up: (0, 1, 0)), fov: 70) }},
    {{ "Cube": (to_world: [Scale((1, 1.5, 2))], flip_normals: true),
       "Diffuse": (reflectance: Rgb(({a}, {a}, {a}))), "AreaEmitter": (radiance: ({l}, {l}, {l})) }},
  ])"#
    )
}

#[test]
fn furnace_box_sums_the_bounces_up_to_max_depth() {
    for (a, m) in [(0.5f64, 1), (0.5, 2), (0.5, 4), (1.0, 3), (0.8, 6)] {
        for rr_depth in [1, 100] {
            let expect: f64 = (0..m).map(|k| a.powi(k)).sum();
            let (film, _) = render(&closed_box(a, 1.0, m, rr_depth));
            assert_within_3_sigma(
                &format!("albedo {a}, max_depth {m}, rr_depth {rr_depth}"),
                &film,
                Rgb::splat(expect),
            );
        }
    }
}

#[test]
fn furnace_box_unbounded_is_the_geometric_series() {
    let (film, report) = render(&closed_box(0.6, 2.0, -1, 3));
    assert_within_3_sigma("unbounded", &film, Rgb::splat(2.0 / (1.0 - 0.6)));
    assert_eq!(report.counters.nonfinite_dropped, 0);
}

#[test]
fn white_sphere_vanishes_under_a_constant_sky() {
    for rr_depth in [1, 5] {
        let ron = format!(
            r#"Scene(version: 2,
  settings: (width: 24, height: 24, sample_method: Random, samples: 32, integrator: "path", seed: 5),
  entities: [
    {{ "PathIntegrator": (max_depth: -1, rr_depth: {rr_depth}) }},
    {{ "Camera": (look_at: (origin: (0, 0, -4), target: (0, 0, 0), up: (0, 1, 0)), fov: 30) }},
    {{ "Sphere": (center: (0, 0, 0), radius: 1), "Diffuse": (reflectance: Rgb((1, 1, 1))) }},
    {{ "ConstantEmitter": (radiance: (0.7, 0.5, 0.25)) }},
  ])"#
        );
        let (film, _) = render(&ron);
        assert_within_3_sigma(
            &format!("constant sky, rr_depth {rr_depth}"),
            &film,
            Rgb::new(0.7, 0.5, 0.25),
        );
    }
}

#[test]
fn max_depth_one_sees_emitters_only() {
    // Direct view of the emitter: exactly its radiance, no noise.
    let (film, _) = render(&closed_box(0.9, 3.0, 1, 5));
    assert!(film.pixels.iter().all(|p| *p == Rgb::splat(3.0)));
}

#[test]
fn path_images_do_not_depend_on_the_thread_count() {
    let dir = crate::common::scratch("pbr-determinism");
    let scene = crate::common::scene("test/path-box.ron");
    let mut outputs = Vec::new();
    for threads in ["1", "2", "3"] {
        let out = dir.join(format!("t{threads}.pfm"));
        let o = crate::common::raystage(&[
            "render",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--threads",
            threads,
            "-q",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outputs.push(std::fs::read(&out).unwrap());
    }
    assert!(outputs[0].len() > 40 * 40 * 12);
    assert!(outputs[0] == outputs[1] && outputs[0] == outputs[2]);
}

/// Every sampler renders the box to the same mean (within the estimates' error), and the
/// error estimate of each is in the right range against a converged render.
#[test]
fn every_sampler_converges_to_the_same_box() {
    let text = std::fs::read_to_string(crate::common::scene("test/path-box.ron")).unwrap();
    let reference = {
        let t = text.replace("samples: 8", "samples: 256");
        render(&t).0
    };
    for sampler in ["Independent", "Stratified", "Sobol"] {
        let t = text.replace("samples: 8", &format!("samples: 16, sampler: {sampler}"));
        let (film, report) = render(&t);
        let err = report.error.expect("an error estimate").rms;
        let d: f64 = film
            .pixels
            .iter()
            .zip(reference.pixels.iter())
            .map(|(a, b)| (*a - *b).length_squared() / 3.0)
            .sum::<f64>()
            / film.pixels.len() as f64;
        // The reference has 1/16 of the variance: the measured rms error is the estimate's
        // within a factor 2 (calibration), for every sampler.
        let measured = d.sqrt();
        assert!(
            measured < 2.0 * err && measured > 0.3 * err,
            "{sampler}: measured rms {measured:.4e} vs estimated {err:.4e}"
        );
    }
}

#[test]
fn huge_radiance_and_grazing_views_stay_finite() {
    // A tiny sphere emitting 1e6 over a floor seen at grazing angles, and a light rectangle
    // seen edge-on.
    let ron = r#"Scene(version: 2,
  settings: (width: 32, height: 32, sample_method: Random, samples: 8, integrator: "path"),
  entities: [
    { "Camera": (look_at: (origin: (0, 0.001, -6), target: (0, 0, 0), up: (0, 1, 0)), fov: 60) },
    { "Rectangle": (to_world: [Scale((5, 5, 1)), Rotate(axis: (1, 0, 0), angle: -90)]),
      "Diffuse": (reflectance: Rgb((0.5, 0.5, 0.5))) },
    { "Rectangle": (to_world: [Rotate(axis: (0, 1, 0), angle: 90), Translate((0, 1, 0))]),
      "AreaEmitter": (radiance: (5, 5, 5)) },
    { "Sphere": (center: (0.5, 0.3, 0), radius: 1e-3), "AreaEmitter": (radiance: (1e6, 1e6, 1e6)) },
    { "PointEmitter": (position: (0, 2, 0), intensity: (3, 3, 3)) },
  ])"#;
    let (film, report) = render(ron);
    assert_eq!(report.counters.nonfinite_dropped, 0);
    assert!(
        film.pixels
            .iter()
            .all(|p| p.is_finite() && p.min_element() >= 0.0)
    );
    assert!(film.pixels.iter().any(|p| p.max_element() > 0.0), "lit");
}

#[test]
fn a_camera_inside_glass_sees_finite_light() {
    // The camera sits inside a glass sphere (ior 1.5) under a constant sky: paths leave
    // through the surface from inside (total internal reflection at grazing angles).
    let ron = r#"Scene(version: 2,
  settings: (width: 24, height: 24, sample_method: Random, samples: 16, integrator: "path"),
  entities: [
    { "PathIntegrator": (max_depth: 64, rr_depth: 8) },
    { "Camera": (look_at: (origin: (0.2, 0.1, 0), target: (1, 0.3, 3), up: (0, 1, 0)), fov: 80) },
    { "Sphere": (center: (0, 0, 0), radius: 2), "Dielectric": (int_ior: 1.5, ext_ior: 1) },
    { "ConstantEmitter": (radiance: (1, 1, 1)) },
  ])"#;
    let (film, report) = render(ron);
    assert_eq!(report.counters.nonfinite_dropped, 0);
    // Lossless glass around the camera: what it sees is the sky's radiance, scaled by up
    // to 1.5^2 where it refracts in (Mitsuba's radiance convention), never more.
    let (mean, _) = pixel_mean(&film);
    assert!(
        mean.min_element() > 0.5 && mean.max_element() < 2.25 + 1e-9,
        "{mean}"
    );
}

/// The CLI's progressive rendering and `converge` work on a path-traced scene, as on legacy
/// ones: the stopping rule reads the same error estimate, whatever integrator made it.
#[test]
fn progressive_rendering_and_converge_take_the_path_integrator() {
    let dir = crate::common::scratch("pbr-progressive");
    let scene = crate::common::scene("test/path-box.ron");
    let img = dir.join("p.pfm");
    let out = crate::common::raystage(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        img.to_str().unwrap(),
        "--sampler",
        "sobol",
        "--target-error",
        "0.03",
        "--pass-samples",
        "4",
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("TargetError"), "{stdout}");
    let (csv, cache) = (dir.join("c.csv"), dir.join("cache"));
    let out = crate::common::raystage(&[
        "converge",
        scene.to_str().unwrap(),
        "--size",
        "16x16",
        "--spp",
        "2,8",
        "--sampler",
        "independent,sobol",
        "--reference-spp",
        "64",
        "--csv",
        csv.to_str().unwrap(),
        "--cache-dir",
        cache.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 1 + 2 * 2, "{text}");
}

/// The plan leaves out the environment map's sampling tables unless the scene has one.
#[test]
fn the_plan_builds_envmap_tables_only_for_an_envmap() {
    let plan_of = |scene: &str| {
        let o = crate::common::raystage(&["plan", crate::common::scene(scene).to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .find(|l| l.contains("envmap-sampling"))
            .expect("the stage is listed")
            .to_string()
    };
    let without = plan_of("pbr/cornell-box.xml");
    assert!(
        without.contains("skip") && without.contains("no entity has an EnvMap"),
        "{without}"
    );
    let with = plan_of("pbr/envmap.xml");
    assert!(
        with.contains(" run ") && with.contains("1 entity with EnvMap"),
        "{with}"
    );
}
