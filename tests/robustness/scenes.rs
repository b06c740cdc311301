//! The scenes in `scenes/extreme/`: each renders at its own (small) size without a NaN or
//! infinite pixel and without a dropped sample; the two scale versions match.

use hecs::World;
use raystage_core::{Camera, DVec3};
use raystage_engine::{Counters, Film};
use raystage_shapes::Triangle;

use super::*;

fn extreme(name: &str) -> std::path::PathBuf {
    crate::common::scene(&format!("extreme/{name}.ron"))
}

fn render_file(name: &str) -> (Film, Counters) {
    let mut e = crate::common::engine_with(&extreme(name));
    e.settings_mut().output = None;
    let report = e.run().expect("render");
    (
        e.resources().get::<Film>().expect("film").clone(),
        report.counters,
    )
}

fn check_scene(name: &str) -> (Film, Counters) {
    let (film, c) = render_file(name);
    assert_finite(&film, name);
    assert_eq!(c.nonfinite_dropped, 0, "{name}: samples dropped: {c:?}");
    (film, c)
}

#[test]
fn scene_camera_inside_sphere() {
    let (film, _) = check_scene("camera-inside-sphere");
    // Everything seen is the room or the ball: no sky pixel (sky has blue = 1 exactly).
    assert!(
        film.pixels.iter().all(|p| p.z != 1.0 || p.x != p.y),
        "sky visible from inside"
    );
}

#[test]
fn scene_facing_mirrors_full_recursion() {
    // Mirrors x = -1 and x = 1 (reflection 1), a ball of radius 0.2 at (0, 0.5, 0), one sample
    // per pixel at its corner, recursion 1000. A reflection off a plane x = const negates d.x
    // only, so unfolding the mirrors makes every path a straight line `eye + s d` that crosses
    // cell k (x in [2k - 1, 2k + 1], k = 0 from the eye) on its k-th segment, where the ball's
    // image sits at (2k, 0.5, 0). A path that meets the ball on segment k <= 1000 spawned k
    // reflection rays; one that never does spawned 1000 (the mirror hit at depth 0 spawns
    // none) and shows black (a perfect mirror has no colour of its own). The expected count
    // is summed over the camera rays from this geometry alone.
    let (film, c) = check_scene("facing-mirrors");
    let e = crate::common::engine_with(&extreme("facing-mirrors"));
    let cam = *e.world().query::<&Camera>().iter().next().unwrap().1;
    let settings = e.settings();
    assert_eq!((settings.recursion, settings.supersample), (1000, 1));
    let (ball, radius) = (DVec3::new(0.0, 0.5, 0.0), 0.2);
    let b = cam.try_basis(film.width, film.height).unwrap();
    let (mut expected, mut met_ball, mut closest_call) = (0u64, 0, f64::INFINITY);
    for y in 0..film.height {
        for x in 0..film.width {
            let r = b.ray(f64::from(x), f64::from(y));
            assert!(r.dir.x > 0.0, "every ray heads for the mirror x = 1 first");
            // First cell whose ball image the line crosses (both roots ahead: the eye is
            // outside every image).
            let k = (0..=1000u64).find(|&k| {
                let oc = r.origin - (ball + DVec3::X * (2 * k) as f64);
                let (a, h, cc) = (r.dir.length_squared(), oc.dot(r.dir), oc.length_squared());
                let disc = h * h - a * (cc - radius * radius);
                // How near the line passes to tangency, relative: the count is exact only
                // where no rounding can flip the answer.
                closest_call = closest_call.min(disc.abs() / (h * h));
                disc > 0.0 && -h > 0.0
            });
            let p = film.get(x, y);
            match k {
                Some(k) => {
                    expected += k;
                    met_ball += 1;
                    assert!(p.max_element() > 0.0, "({x}, {y}) sees the ball: {p}");
                }
                None => {
                    expected += 1000;
                    assert_eq!(p, DVec3::ZERO, "({x}, {y}) never meets the ball");
                }
            }
        }
    }
    eprintln!(
        "facing mirrors: {met_ball} of {} rays meet the ball; {expected} reflection rays; \
         nearest tangency {closest_call:e}",
        c.camera_rays
    );
    // Positions after 1000 exact reflections (only d.x changes sign) carry rounding of
    // about 1e-13 relative: 1e-9 is far outside it.
    assert!(
        closest_call > 1e-9,
        "a ray grazes a ball image: {closest_call:e}"
    );
    assert!(met_ball > 0, "some path must meet the ball");
    assert_eq!(c.camera_rays, u64::from(film.width * film.height));
    assert_eq!(c.reflection_rays, expected, "{c:?}");
}

#[test]
fn scene_huge_ground_sphere_has_a_contact_shadow() {
    // For every pixel that sees the ground, the shadow is predicted analytically (does the
    // segment from the ground point to the light pass through the ball?). Thresholds: pixels
    // clearly in shadow (segment within 0.95 r of the ball's centre) are at most the ambient
    // level (<= 0.05), pixels clearly lit (beyond 1.05 r) are brighter than 0.1; and some
    // shadowed pixels lie within 1.5 of the contact point (the contact shadow is there).
    let (film, _) = check_scene("huge-ground-sphere");
    let e = crate::common::engine_with(&extreme("huge-ground-sphere"));
    let cam = *e
        .world()
        .query::<&raystage_core::Camera>()
        .iter()
        .next()
        .unwrap()
        .1;
    let light = e
        .world()
        .query::<&raystage_legacy_shading::Light>()
        .iter()
        .next()
        .unwrap()
        .1
        .position;
    let ball = DVec3::new(0.0, 0.0, 1.0);
    let b = cam.try_basis(film.width, film.height).unwrap();
    let (mut shadow_near_contact, mut bad) = (0, Vec::new());
    for y in 0..film.height {
        for x in 0..film.width {
            // The 2x2 samples sit at (x + i/2, y + j/2): predict each, and judge only pixels
            // whose four samples agree and do not look at the ball.
            let mut preds = Vec::new();
            for (i, j) in [(0.0, 0.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5)] {
                let r = b.ray(f64::from(x) + i, f64::from(y) + j);
                let to_ball = ball - r.origin;
                let u = r.dir.normalize();
                if r.dir.z >= 0.0 || (to_ball - u * to_ball.dot(u)).length() < 1.1 {
                    preds.push(None);
                    continue;
                }
                let p = r.at(-r.origin.z / r.dir.z);
                let seg = light - p;
                let s = ((ball - p).dot(seg) / seg.length_squared()).clamp(0.0, 1.0);
                preds.push(Some(((p + seg * s - ball).length(), p.length())));
            }
            if preds.iter().any(Option::is_none) {
                continue;
            }
            let preds: Vec<(f64, f64)> = preds.into_iter().flatten().collect();
            let dist = if preds.iter().all(|p| p.0 < 0.95) {
                0.0
            } else if preds.iter().all(|p| p.0 > 1.05) {
                2.0
            } else {
                continue;
            };
            let p_len = preds[0].1;
            let v = film.get(x, y).max_element();
            if dist < 0.95 {
                if v > 0.05 + 1e-9 {
                    bad.push((x, y, v, "should be shadowed"));
                }
                if p_len < 1.5 {
                    shadow_near_contact += 1;
                }
            } else if dist > 1.05 && v <= 0.1 {
                bad.push((x, y, v, "should be lit"));
            }
        }
    }
    assert!(bad.is_empty(), "{} pixels wrong: {bad:?}", bad.len());
    assert!(shadow_near_contact > 0, "no contact shadow visible");
}

#[test]
fn scene_tiny_far_light() {
    let (film, _) = check_scene("tiny-far-light");
    assert!(
        film.pixels.iter().any(|p| p.x > 0.3),
        "the far light lights nothing"
    );
}

#[test]
fn scene_glass_index_1_and_100() {
    check_scene("glass-index-1");
    check_scene("glass-index-100");
}

#[test]
fn scene_grazing_views_of_a_huge_polygon() {
    let (film, _) = check_scene("grazing-huge-polygon");
    // The bottom row looks at the polygon ground, not through it at the sky.
    let h = film.height - 1;
    for x in 0..film.width {
        let p = film.get(x, h);
        assert!(
            !(p.z == 1.0 && p.x == p.y && p.x < 1.0),
            "sky through the ground at x = {x}"
        );
    }
}

#[test]
fn scene_scale_1e_minus_3_and_1e5_look_the_same() {
    // The same scene at scale 1e-3 and 1e5 (every length scaled; the legacy model has no
    // distance falloff and the sky depends only on directions). Thresholds: per pixel,
    // |difference| < 1e-6 for at least 99.5% of pixels (rounding flips only samples within
    // ~1e-12 of a silhouette), and the mean absolute difference below 1e-3.
    let (a, _) = check_scene("scale-1e-3");
    let (b, _) = check_scene("scale-1e5");
    let diffs: Vec<f64> = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(x, y)| (*x - *y).abs().max_element())
        .collect();
    let close = diffs.iter().filter(|d| **d < 1e-6).count();
    let mean = diffs.iter().sum::<f64>() / diffs.len() as f64;
    let frac = close as f64 / diffs.len() as f64;
    eprintln!(
        "scale: {close}/{} pixels within 1e-6, mean |diff| {mean:e}",
        diffs.len()
    );
    assert!(frac >= 0.995, "only {close}/{} pixels match", diffs.len());
    assert!(mean < 1e-3, "mean difference {mean:e}");
}

#[test]
fn scene_hundred_thousand_copies_of_one_triangle() {
    // 10^5 entities with the same Triangle component (no mesh component exists, and 10^6
    // entities take ~20 s to build and scan linearly: 10^5 keeps the suite fast). Rendered at
    // 6x4 with a light (shadow rays scan all copies too): finite, and the triangle is lit.
    let mut w = World::new();
    w.spawn((raystage_core::Camera::legacy(
        DVec3::new(0.3, 0.3, 3.0),
        DVec3::new(0.0, 1e-9, -1.0),
        2.0,
    ),));
    w.spawn((raystage_legacy_shading::Light {
        position: DVec3::new(0.0, 0.0, 10.0),
        half_size: 0.0,
        color: DVec3::ONE,
        intensity: 1.0,
    },));
    for _ in 0..100_000 {
        w.spawn((Triangle {
            vertices: [DVec3::ZERO, DVec3::X, DVec3::Y],
            uvs: None,
        },));
    }
    let (film, c) = render(w, small(6, 4));
    assert_finite(&film, "copies");
    assert_eq!(c.nonfinite_dropped, 0);
    assert!(film.pixels.iter().any(|p| p.x > 0.5), "triangle not lit");
}

#[test]
fn scene_million_copies_of_one_triangle_in_a_mesh() {
    // Embree's overlapping_primitives at full size: one OBJ mesh holding 10^6 copies of the
    // same triangle (written to a scratch file; 6 MB is too big to keep in scenes/). The
    // mesh BVH must build (every centroid is the same point, so no split separates them) and
    // the render must be finite and lit, with nothing dropped.
    let dir = crate::common::scratch("robustness-million-triangles");
    let obj = dir.join("copies.obj");
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    text.reserve(8_000_000);
    for _ in 0..1_000_000 {
        text.push_str("f 1 2 3\n");
    }
    std::fs::write(&obj, text).unwrap();
    let mut w = World::new();
    w.spawn((raystage_core::Camera::legacy(
        DVec3::new(0.3, 0.3, 3.0),
        DVec3::new(0.0, 1e-9, -1.0),
        2.0,
    ),));
    w.spawn((raystage_legacy_shading::Light {
        position: DVec3::new(0.0, 0.0, 10.0),
        half_size: 0.0,
        color: DVec3::ONE,
        intensity: 1.0,
    },));
    w.spawn((raystage_shapes::Mesh {
        path: obj.display().to_string(),
        scale: DVec3::ONE,
        rotate: DVec3::ZERO,
        translate: DVec3::ZERO,
        smooth: false,
        to_world: Default::default(),
        flip_normals: false,
        vertex_normals: Default::default(),
    },));
    let start = std::time::Instant::now();
    let (film, c) = render(w, small(6, 4));
    let secs = start.elapsed().as_secs_f64();
    assert_finite(&film, "million copies");
    assert_eq!(c.nonfinite_dropped, 0);
    assert!(film.pixels.iter().any(|p| p.x > 0.5), "triangle not lit");
    eprintln!("million copies: loaded, built and rendered in {secs:.2} s");
}
