//! Running the pipeline stage by stage, seeing inside stages, and leaving out what a scene
//! does not need.

use raystage_engine::{Counters, Film, FrameCapture, Modes};

use crate::common::*;

/// `(scene, stages that must run, stages that must be skipped)`.
const PLANS: &[(&str, &[&str], &[&str])] = &[
    (
        "spheres-only.ron",
        &[
            "gather-spheres",
            "extract-lights",
            "cast",
            "shade",
            "quantize",
        ],
        &[
            "gather-planes",
            "gather-meshes",
            "build-bvh",
            "gather-checker",
            "gather-images",
            "gather-solid",
            "reduce-supersamples",
        ],
    ),
    (
        "spheres.ron",
        &[
            "gather-spheres",
            "gather-planes",
            "gather-solid",
            "gather-checker",
            "reduce-supersamples",
        ],
        &[
            "gather-meshes",
            "build-bvh",
            "gather-images",
            "gather-triangles",
            "gather-polygons",
        ],
    ),
    (
        "bunny.ron",
        &[
            "gather-meshes",
            "gather-spheres",
            "gather-planes",
            "reduce-supersamples",
        ],
        &["build-bvh", "gather-images"],
    ),
    (
        "textures.ron",
        &[
            "gather-images",
            "gather-checker",
            "gather-spheres",
            "gather-planes",
        ],
        &["gather-meshes", "gather-triangles"],
    ),
    (
        "polygon.ron",
        &["gather-polygons", "gather-images"],
        &["gather-spheres", "gather-meshes"],
    ),
    (
        "triangles.ron",
        &["gather-triangles", "gather-images", "gather-planes"],
        &["gather-polygons", "gather-spheres"],
    ),
    (
        "everything.ron",
        &[
            "gather-meshes",
            "gather-triangles",
            "gather-polygons",
            "gather-images",
            "gather-checker",
        ],
        &[],
    ),
    (
        "legacy/reference/scene3_uniform.nic",
        &[
            "gather-spheres",
            "gather-planes",
            "gather-checker",
            "gather-solid",
        ],
        &["gather-images", "gather-meshes", "build-bvh"],
    ),
];

#[test]
fn plans_of_nine_scenes_match_what_each_needs() {
    for (name, run, skip) in PLANS {
        let e = engine_with(&scene(name));
        let plan = e.plan();
        for s in *run {
            assert!(plan.runs(s), "{name}: {s} should run: {:?}", plan.entry(s));
        }
        for s in *skip {
            let entry = plan.entry(s).unwrap_or_else(|| panic!("{s} registered"));
            assert!(!entry.run, "{name}: {s} should be skipped");
            assert!(!entry.reason.is_empty(), "{name}: {s} says why");
        }
    }
}

#[test]
fn build_bvh_runs_once_there_are_enough_objects() {
    let dir = scratch("debugging-bvh");
    let mut text =
        String::from("Scene(version: 2, settings: (width: 64, height: 48), entities: [\n");
    text.push_str("{ \"Camera\": (origin: (0, -12, 3), direction: (0, 1, -0.2)) },\n{ \"Light\": (position: (0, -10, 10)) },\n");
    for i in 0..20 {
        let (x, y) = (f64::from(i % 5) * 2.0 - 4.0, f64::from(i / 5) * 2.0);
        text.push_str(&format!(
            "{{ \"Sphere\": (center: ({x}, {y}, 0.7), radius: 0.7) }},\n"
        ));
    }
    text.push_str("{ \"Plane\": (point: (0, 0, 0), normal: (0, 0, 1)) },\n])\n");
    let path = dir.join("grid.ron");
    std::fs::write(&path, &text).unwrap();
    let mut e = engine_with(&path);
    assert!(
        e.plan().runs("build-bvh"),
        "{:?}",
        e.plan().entry("build-bvh")
    );
    e.run().unwrap();
    let with_bvh = e.resources().get::<Film>().unwrap().clone();
    // Against every primitive tested linearly: the linked geometry before build-bvh.
    let mut e = engine_with(&path);
    e.run_until("link").unwrap();
    let linear = e
        .resources()
        .get::<raystage_engine::SceneGeometry>()
        .unwrap();
    assert!(!linear.has_top_level());
    let basis = e
        .resources()
        .get::<raystage_engine::stages::camera::CameraView>()
        .unwrap()
        .0;
    let mut e2 = engine_with(&path);
    e2.run_until("build-bvh").unwrap();
    let bvh = e2
        .resources()
        .get::<raystage_engine::SceneGeometry>()
        .unwrap();
    assert!(bvh.has_top_level());
    for y in 0..48 {
        for x in 0..64 {
            let r = basis.ray(f64::from(x) + 0.3, f64::from(y) + 0.6);
            let (a, b) = (
                linear.closest(&r, f64::INFINITY),
                bvh.closest(&r, f64::INFINITY),
            );
            assert_eq!(
                a.map(|h| (h.object, h.hit.t.to_bits())),
                b.map(|h| (h.object, h.hit.t.to_bits())),
                "pixel {x},{y}"
            );
        }
    }
    assert!(with_bvh.pixels.iter().all(|p| p.is_finite()));
    // Its dump: statistics and a heat map of traversal cost.
    let out = dir.join("dump");
    let o = raystage(&[
        "stage",
        "build-bvh",
        path.to_str().unwrap(),
        "--dump",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stats = std::fs::read_to_string(out.join("bvh.txt")).unwrap();
    assert!(
        stats.contains("bounded primitives 20")
            && stats.contains("SAH cost")
            && stats.contains("leaf sizes"),
        "{stats}"
    );
    assert!(image::open(out.join("traversal-cost.png")).is_ok());
}

fn counters_of(name: &str, modes: Modes) -> (Counters, Film) {
    let mut e = engine_with(&scene(name));
    e.settings_mut().output = None;
    e.set_modes(modes);
    let r = e.run().unwrap();
    (r.counters, e.resources().get::<Film>().unwrap().clone())
}

/// `spheres-only.ron` solved analytically: for each pixel's one sample (at its corner), the
/// nearest sphere the camera ray meets; returns how many rays hit some sphere and at how many
/// of those hits the light lies on the outward side (the viewer is outside every sphere, so
/// that is the viewer's side). Panics if a ray grazes a sphere or a hit sees the light edge-on
/// closely enough for rounding to change either count.
fn spheres_only_hits_and_lit_sides() -> (u64, u64) {
    use raystage_core::{Camera, DVec3};
    use raystage_legacy_shading::Light;
    let e = engine_with(&scene("spheres-only.ron"));
    let s = e.settings();
    assert_eq!((s.supersample, s.recursion, s.soft_shadows), (1, 0, false));
    let cam = *e.world().query::<&Camera>().iter().next().unwrap().1;
    let lights: Vec<Light> = e
        .world()
        .query::<&Light>()
        .iter()
        .map(|(_, l)| *l)
        .collect();
    assert_eq!(lights.len(), 1);
    let light = lights[0].position;
    let spheres: Vec<(DVec3, f64)> = e
        .world()
        .query::<&raystage_shapes::Sphere>()
        .iter()
        .map(|(_, s)| (s.center, s.radius))
        .collect();
    assert_eq!(spheres.len(), 3);
    let b = cam.try_basis(s.width, s.height).unwrap();
    let (mut hits, mut facing) = (0, 0);
    for y in 0..s.height {
        for x in 0..s.width {
            let r = b.ray(f64::from(x), f64::from(y));
            let mut best: Option<(f64, DVec3, f64)> = None;
            for &(c, rad) in &spheres {
                let oc = r.origin - c;
                let (a, h, cc) = (r.dir.length_squared(), oc.dot(r.dir), oc.length_squared());
                let disc = h * h - a * (cc - rad * rad);
                assert!(
                    disc.abs() > 1e-9 * h * h,
                    "({x}, {y}) grazes the sphere at {c}"
                );
                let t = (-h - disc.max(0.0).sqrt()) / a;
                if disc > 0.0 && t > 0.0 && best.is_none_or(|b| t < b.0) {
                    best = Some((t, c, rad));
                }
            }
            if let Some((t, c, rad)) = best {
                hits += 1;
                let p = r.at(t);
                let to_light = light - p;
                let cos = ((p - c) / rad).dot(to_light) / to_light.length();
                assert!(cos.abs() > 1e-9, "({x}, {y}) sees the light edge-on");
                facing += u64::from(cos > 0.0);
            }
        }
    }
    (hits, facing)
}

#[test]
fn spheres_and_a_point_light_do_no_bvh_texture_soft_shadow_or_refraction_work() {
    let (c, film) = counters_of(
        "spheres-only.ron",
        Modes {
            detailed_stats: true,
            ..Modes::default()
        },
    );
    assert_eq!(c.bvh_nodes_visited, 0, "no BVH");
    assert_eq!(c.texture_lookups, 0, "no textures");
    assert_eq!(c.refraction_rays, 0, "no refraction");
    assert_eq!(c.reflection_rays, 0, "recursion 0");
    // Hard shadows, recursion 0: exactly one light sample per light per camera ray that hits
    // something, and a shadow ray only where the light is on the viewer's side of the
    // surface. Both counts are derived from the scene's spheres analytically.
    let (hits, facing) = spheres_only_hits_and_lit_sides();
    assert_eq!(c.camera_rays, u64::from(film.width * film.height));
    assert_eq!(c.light_samples, hits, "one light, one sample per hit");
    assert_eq!(
        c.shadow_rays, facing,
        "shadow rays where the light faces the viewer's side"
    );
    // Forced on: the same image, but the work that was left out is done.
    let (f, forced) = counters_of(
        "spheres-only.ron",
        Modes {
            detailed_stats: true,
            force_all: true,
            ..Modes::default()
        },
    );
    assert_eq!(
        f.light_samples,
        15 * c.light_samples,
        "15 samples per light when forced"
    );
    assert!(f.texture_lookups > 0 && f.bvh_nodes_visited > 0);
    let worst = film
        .pixels
        .iter()
        .zip(&forced.pixels)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-12,
        "forcing stages must not change the image: {worst}"
    );
}

#[test]
fn stage_dumps_open_as_ordinary_images() {
    let dir = scratch("debugging-dumps");
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "cast",
            "spheres.ron",
            &[
                "depth.png",
                "normal.png",
                "object-id.png",
                "world.ron",
                "plan.txt",
            ],
        ),
        (
            "shade",
            "spheres.ron",
            &[
                "direct-light.png",
                "shadow-samples.png",
                "reflection-depth.png",
            ],
        ),
        ("reduce-supersamples", "spheres.ron", &["variance.png"]),
        (
            "gather-meshes",
            "bunny.ron",
            &["mesh-bvh.txt", "traversal-cost.png"],
        ),
    ];
    for (stage, name, files) in cases {
        let out = dir.join(stage);
        let s = scene(name);
        let o = raystage(&[
            "stage",
            stage,
            s.to_str().unwrap(),
            "--dump",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "{stage}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        for f in *files {
            let p = out.join(f);
            assert!(p.exists(), "{stage}: {f} missing");
            if f.ends_with(".png") {
                let img = image::open(&p).unwrap_or_else(|e| panic!("{f}: {e}"));
                assert!(img.width() > 0 && img.height() > 0);
            }
        }
    }
    let bvh = std::fs::read_to_string(dir.join("gather-meshes/mesh-bvh.txt")).unwrap();
    assert!(
        bvh.contains("triangles 69451") && bvh.contains("SAH cost") && bvh.contains("leaf sizes"),
        "{bvh}"
    );
    // The world dump is a loadable scene.
    let mut e = raystage_plugins::default_engine();
    raystage::load_scene(&mut e, &dir.join("cast/world.ron")).expect("world.ron loads");
}

#[test]
fn stats_json_reports_timings_and_counters() {
    let dir = scratch("debugging-stats");
    let s = scene("spheres.ron");
    let out = dir.join("x.ppm");
    let json = dir.join("stats.json");
    let o = raystage(&[
        "render",
        s.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--stats",
        "--stats-json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("BVH nodes visited") && stdout.contains("light samples"),
        "{stdout}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    assert!(v["counters"]["camera_rays"].as_u64().unwrap() > 0);
    assert!(v["counters"]["primitive_tests"].as_u64().unwrap() > 0);
    assert!(
        v["stage_times"]
            .as_array()
            .unwrap()
            .iter()
            .any(|t| t["stage"] == "shade")
    );
}

#[test]
fn leaving_out_the_error_estimate_keeps_the_image() {
    let run = |no_error_estimate: bool| {
        let mut e = engine_with(&scene("test/random-soft.ron"));
        e.settings_mut().output = None;
        e.set_modes(Modes {
            no_error_estimate,
            ..Modes::default()
        });
        let r = e.run().unwrap();
        (r.error, e.resources().get::<Film>().unwrap().clone())
    };
    let (with, film) = run(false);
    let (without, same) = run(true);
    assert!(with.is_some(), "the estimate is made by default");
    assert!(without.is_none(), "left out on request");
    assert_eq!(film, same, "the image does not depend on it");
}

/// The lane path (a pixel's primary hits lit together, shadow rays in packets) gives the
/// per-sample path's image bit for bit, on scenes with point lights, reflection, refraction,
/// textures, meshes and occlusion.
#[test]
fn lane_shading_equals_per_sample_shading() {
    for name in [
        "spheres.ron",
        "spheres-only.ron",
        "everything.ron",
        "glass.ron",
        "textures.ron",
        "triangles.ron",
        "occlusion.ron",
        "legacy/scene3.ron",
        "legacy/scene2.ron",
    ] {
        let render = |per_sample_shading: bool| {
            let mut e = engine_with(&scene(name));
            e.settings_mut().output = None;
            // Small and quick: a quarter of the width and height.
            let s = e.settings_mut();
            s.width = (s.width / 4).max(8);
            s.height = (s.height / 4).max(6);
            e.set_modes(Modes {
                per_sample_shading,
                ..Modes::default()
            });
            e.run().unwrap();
            e.resources().get::<Film>().unwrap().clone()
        };
        let (lanes, reference) = (render(false), render(true));
        assert!(
            lanes == reference,
            "{name}: the lane path changed the image"
        );
    }
}

/// Renders `name` at `1 / shrink` of its size, with `tweak` applied to its settings, with
/// and without the lane path (capture on): `[lanes, per-sample]` results.
fn lanes_and_reference(
    name: &str,
    shrink: u32,
    tweak: impl Fn(&mut raystage_core::RenderSettings),
) -> [(Film, FrameCapture, Counters); 2] {
    [false, true].map(|per_sample_shading| {
        let mut e = engine_with(&scene(name));
        e.settings_mut().output = None;
        let s = e.settings_mut();
        s.width = (s.width / shrink).max(8);
        s.height = (s.height / shrink).max(6);
        tweak(s);
        e.set_modes(Modes {
            per_sample_shading,
            capture: true,
            ..Modes::default()
        });
        let report = e.run().unwrap();
        let film = e.resources().get::<Film>().unwrap().clone();
        let capture = e.resources().get::<FrameCapture>().unwrap().clone();
        (film, capture, report.counters)
    })
}

/// Bundles of camera rays that span pixels (9 and 3 samples per pixel: not multiples of the
/// 16 lanes) give each pixel its own samples: the image and every capture buffer (per-pixel
/// light samples, deepest bounce, primary lighting) equal the per-sample path's.
#[test]
fn bundles_spanning_pixels_keep_each_pixel_its_samples() {
    for (name, samples) in [
        ("legacy/scene3.ron", 9),
        ("spheres.ron", 3),
        ("soft-shadows.ron", 9),
    ] {
        let [(film, capture, _), (ref_film, ref_capture, _)] = lanes_and_reference(name, 8, |s| {
            s.sample_method = raystage_core::SampleMethod::Random;
            s.samples = Some(samples);
        });
        assert!(film == ref_film, "{name}: the lane path changed the image");
        assert_eq!(capture, ref_capture, "{name}: capture buffers differ");
        let b = &capture.buffers;
        let pixels = (capture.width * capture.height) as usize;
        assert_eq!(b.light_samples.len(), pixels, "{name}");
        assert!(
            b.light_samples.iter().any(|&n| n > 0),
            "{name}: no light samples"
        );
    }
}

/// Reflections bounced level by level in lanes (recursion up to 32, no refraction or
/// occlusion) give the per-sample recursion's image, deepest bounces and light-sample counts;
/// deeper recursion (40) takes the per-sample bounces from the lane path's primary hits.
#[test]
fn lane_bounces_equal_per_sample_bounces() {
    let mut second_bounces = false;
    for name in ["spheres.ron", "legacy/scene2.ron", "legacy/scene3.ron"] {
        for recursion in [2, 5, 40] {
            let [lanes, reference] = lanes_and_reference(name, 8, |s| s.recursion = recursion);
            assert!(
                lanes.0 == reference.0,
                "{name} at {recursion}: the image differs"
            );
            assert_eq!(
                lanes.1, reference.1,
                "{name} at {recursion}: capture differs"
            );
            assert_eq!(
                lanes.2, reference.2,
                "{name} at {recursion}: counters differ"
            );
            let deepest = lanes.1.buffers.reflection_depth.iter().max().copied();
            second_bounces |= deepest >= Some(2);
        }
    }
    assert!(
        second_bounces,
        "no scene bounced twice: the deeper levels went untested"
    );
}
