//! One test per rendering feature, each checking something the maths fixes: a pixel colour, a
//! count, an identity between two renders. Scenes are built in code where a value must be
//! exact; every example scene in `scenes/` also renders (small) without NaN.

use hecs::World;
use raystage_core::{Camera, DVec2, DVec3, Occlusion, RenderSettings, SampleMethod};
use raystage_engine::{Counters, Film};
use raystage_legacy_shading::{Light, Surface};
use raystage_shapes::{Plane, Polygon, Sphere, Triangle};
use raystage_textures::{Checker, Image, Solid};

use crate::common::*;

fn render(world: World, settings: RenderSettings) -> (Film, Counters) {
    let mut e = raystage_plugins::default_engine();
    e.set_scene(world, settings, Some(&scene("features.ron")));
    e.run().expect("render");
    let r = e.resources();
    (
        r.get::<Film>().unwrap().clone(),
        *r.get::<Counters>().unwrap(),
    )
}

fn small(w: u32, h: u32) -> RenderSettings {
    RenderSettings {
        width: w,
        height: h,
        ..RenderSettings::default()
    }
}

fn unlit() -> Surface {
    Surface {
        unlit: true,
        ..Surface::default()
    }
}

/// Looking straight down -z from height `z` (the direction's tiny y keeps the basis defined).
fn top_camera(z: f64) -> Camera {
    Camera::legacy(DVec3::new(0.0, 0.0, z), DVec3::new(0.0, 1e-9, -1.0), 1.0)
}

fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
    (a - b).abs().max_element() <= tol
}

#[test]
fn triangle_shows_its_colour_and_nothing_outside() {
    let mut w = World::new();
    w.spawn((top_camera(5.0),));
    let c = DVec3::new(0.2, 0.6, 0.9);
    w.spawn((
        Triangle {
            vertices: [
                DVec3::new(-1.0, -1.0, 0.0),
                DVec3::new(1.0, -1.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
            ],
            uvs: None,
        },
        Solid { color: c },
        unlit(),
    ));
    let (film, _) = render(w, small(21, 21));
    assert!(
        close(film.get(10, 10), c, 0.0),
        "centre {}",
        film.get(10, 10)
    );
    // Top corners of the image look past the triangle's apex: the sky.
    assert!(film.get(0, 0).z == 1.0 && film.get(20, 0).z == 1.0);
}

#[test]
fn textured_triangle_corners_show_their_texels() {
    // Texture coordinates of the three corners pick three different texels of the tile image.
    let tile = raystage_textures::image::ImageData::load(&scene("textures/tile.ppm")).unwrap();
    let (iw, ih) = (tile.width() as f64, tile.height() as f64);
    let uvs = [
        DVec2::new(0.1, 0.9),
        DVec2::new(0.9, 0.9),
        DVec2::new(0.5, 0.1),
    ];
    let mut w = World::new();
    w.spawn((top_camera(5.0),));
    let v = [
        DVec3::new(-2.0, -2.0, 0.0),
        DVec3::new(2.0, -2.0, 0.0),
        DVec3::new(0.0, 2.0, 0.0),
    ];
    w.spawn((
        Triangle {
            vertices: v,
            uvs: Some(uvs),
        },
        Image {
            path: "textures/tile.ppm".into(),
            scale: 1.0,
        },
        unlit(),
    ));
    let (film, _) = render(w, small(41, 41));
    // Pixel centre (20, 20) hits the world point (0, 0, 0) exactly: its barycentrics are
    // u = 1/4, v = 1/4, w = 1/2 (weights of v0, v1, v2).
    let uv = 0.25 * uvs[0] + 0.25 * uvs[1] + 0.5 * uvs[2];
    let expected = tile.nearest(uv.x * iw, uv.y * ih);
    let got = film.get(20, 20);
    // The sample is at the pixel corner (uniform grid from the corner, 1 spp), 1/41 of a unit
    // off the centre: compare with the texels around the expected one.
    let near: Vec<DVec3> = (-1..=1)
        .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
        .map(|(dx, dy)| tile.nearest(uv.x * iw + f64::from(dx), uv.y * ih + f64::from(dy)))
        .collect();
    assert!(
        near.iter().any(|t| close(*t, got, 1e-12)),
        "{got} not near texel {expected}"
    );
}

#[test]
fn concave_polygon_has_a_hole_in_its_notch() {
    let mut w = World::new();
    w.spawn((top_camera(5.0),));
    let c = DVec3::new(1.0, 0.5, 0.0);
    // An L: the square (0..2, 0..2) minus its top-right quarter (1..2, 1..2).
    let l = [
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (0.0, 2.0),
    ];
    w.spawn((
        Polygon {
            vertices: l
                .iter()
                .map(|&(x, y)| DVec3::new(x - 1.0, y - 1.0, 0.0))
                .collect(),
        },
        Solid { color: c },
        unlit(),
    ));
    let (film, _) = render(w, small(41, 41));
    let at = |x: f64, y: f64| {
        // World (x, y) on z = 0 seen from z = 5 with a 1-unit-wide plane at distance 1:
        // 41 px span 5 units; +x is to the image's right, +y is up.
        let px = (20.5 + x * 41.0 / 5.0) as u32;
        let py = (20.5 - y * 41.0 / 5.0) as u32;
        film.get(px, py)
    };
    assert!(close(at(-0.5, -0.5), c, 0.0), "arm");
    assert!(close(at(-0.5, 0.5), c, 0.0), "arm");
    assert!(close(at(0.5, -0.5), c, 0.0), "arm");
    assert!(
        at(0.5, 0.5).z == 1.0 && at(0.5, 0.5).x != c.x,
        "the notch shows the sky"
    );
}

#[test]
fn plane_checker_follows_the_legacy_parity_rule() {
    let mut w = World::new();
    w.spawn((top_camera(10.0),));
    let (a, b) = (DVec3::new(0.1, 0.1, 0.1), DVec3::ONE);
    let checker = Checker {
        color: a,
        color2: b,
        scale: 2.0,
    };
    w.spawn((
        Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        checker,
        unlit(),
    ));
    let (film, _) = render(w, small(64, 64));
    let cam = top_camera(10.0).try_basis(64, 64).unwrap();
    let mut flips = 0;
    for (x, y) in [(5, 5), (20, 40), (33, 33), (60, 2), (31, 31), (32, 32)] {
        let r = cam.ray(f64::from(x), f64::from(y));
        let p = r.at(-r.origin.z / r.dir.z);
        let want = if checker.parity_3d(p) { a } else { b };
        flips += usize::from(want == a);
        assert!(close(film.get(x, y), want, 0.0), "({x}, {y}) at {p}");
    }
    assert!(flips > 0 && flips < 6, "both colours appear");
}

#[test]
fn sphere_image_texture_uses_the_legacy_spherical_mapping() {
    let earth = raystage_textures::image::ImageData::load(&scene("textures/earth2.ppm")).unwrap();
    let mut w = World::new();
    // Looking along +y at a unit sphere: the centre pixel sees the normal (0, -1, 0).
    w.spawn((Camera::legacy(DVec3::new(0.0, -5.0, 0.0), DVec3::Y, 1.0),));
    w.spawn((
        Sphere {
            center: DVec3::ZERO,
            radius: 1.0,
        },
        Image {
            path: "textures/earth2.ppm".into(),
            scale: 1.0,
        },
        unlit(),
    ));
    let (film, _) = render(w, small(8, 8));
    // The sample of pixel (4, 4) is the image-plane centre: normal exactly -y.
    let uv = raystage_shapes::sphere::spherical_uv(DVec3::new(0.0, -1.0, 0.0));
    let (iw, ih) = (earth.width() as f64, earth.height() as f64);
    let expected = earth.nearest(uv.x * iw, ih - uv.y * ih);
    assert!(
        close(film.get(4, 4), expected, 1e-12),
        "{} vs {expected}",
        film.get(4, 4)
    );
}

#[test]
fn soft_shadow_penumbra_is_between_umbra_and_light_and_adapts() {
    // A small blocker under a cube light: directly below it is umbra-free only partly.
    let mut w = World::new();
    // The camera sits below the blocker, so it sees only the floor and its shadow.
    w.spawn((top_camera(3.0),));
    w.spawn((Light {
        position: DVec3::new(0.0, 0.0, 10.0),
        half_size: 1.0,
        color: DVec3::ONE,
        intensity: 1.0,
    },));
    w.spawn((
        Sphere {
            center: DVec3::new(0.0, 0.0, 5.0),
            radius: 0.5,
        },
        Solid { color: DVec3::ONE },
    ));
    w.spawn((
        Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        Solid { color: DVec3::ONE },
    ));
    let mut s = small(33, 33);
    s.soft_shadows = true;
    let (film, counters) = render(w, s);
    // Shadow centre under the blocker: the blocker covers part of the cube light; values
    // strictly between 0 and the unshadowed Lambert term (about 1 right below the light).
    let centre = film.get(16, 16).x;
    let far = film.get(0, 16).x;
    assert!(
        centre > 0.0 && centre < far,
        "penumbra {centre} vs lit {far}"
    );
    // Adaptive sampling took more than the 15 base samples per lit hit somewhere.
    let hits = 33 * 33;
    assert!(
        counters.light_samples > 15 * hits,
        "{} light samples",
        counters.light_samples
    );
}

#[test]
fn soft_shadows_add_no_samples_where_the_first_15_agree() {
    // Soft shadows on (light A has a radius), every camera ray hits the floor. Light A lies
    // below the floor, so every one of its 15 samples is 0 (the viewer's side faces away);
    // light B has radius 0, so its 15 samples are the same point and equal. The adaptive rule
    // adds floor(1000 (max - min)^3) samples only where max > min: here none, so exactly
    // 2 x 15 light samples per hit, 15 shadow rays (light B's), and the image of hard shadows.
    let build = || {
        let mut w = World::new();
        w.spawn((top_camera(3.0),));
        for (position, radius) in [
            (DVec3::new(0.0, 0.0, -10.0), 1.0),
            (DVec3::new(2.0, 1.0, 10.0), 0.0),
        ] {
            w.spawn((Light {
                position,
                half_size: radius,
                color: DVec3::ONE,
                intensity: 1.0,
            },));
        }
        w.spawn((
            Plane {
                point: DVec3::ZERO,
                normal: DVec3::Z,
            },
            Solid { color: DVec3::ONE },
        ));
        w
    };
    let mut s = small(24, 16);
    s.soft_shadows = true;
    let (soft, c) = render(build(), s.clone());
    let hits = 24 * 16;
    assert_eq!(c.camera_rays, hits);
    assert_eq!(c.light_samples, 30 * hits, "{c:?}");
    assert_eq!(c.shadow_rays, 15 * hits, "{c:?}");
    s.soft_shadows = false;
    let (hard, c) = render(build(), s);
    assert_eq!((c.light_samples, c.shadow_rays), (2 * hits, hits));
    for (a, b) in soft.pixels.iter().zip(&hard.pixels) {
        assert!(close(*a, *b, 1e-12) && a.x > 0.0, "soft {a} hard {b}");
    }
}

#[test]
fn random_sampling_differs_from_uniform_but_keeps_the_mean() {
    let build = |method| {
        let mut w = World::new();
        w.spawn((Camera::legacy(
            DVec3::new(0.0, -5.0, 1.0),
            DVec3::new(0.0, 1.0, -0.1),
            1.0,
        ),));
        w.spawn((
            Sphere {
                center: DVec3::new(0.0, 0.0, 1.0),
                radius: 1.0,
            },
            Solid { color: DVec3::ONE },
            unlit(),
        ));
        w.spawn((
            Plane {
                point: DVec3::ZERO,
                normal: DVec3::Z,
            },
            Checker {
                color: DVec3::ZERO,
                color2: DVec3::ONE,
                scale: 0.5,
            },
            unlit(),
        ));
        let mut s = small(48, 36);
        s.supersample = 4;
        s.sample_method = method;
        render(w, s).0
    };
    let (u, r) = (build(SampleMethod::Uniform), build(SampleMethod::Random));
    let mean = |f: &Film| f.pixels.iter().map(|p| p.x).sum::<f64>() / f.pixels.len() as f64;
    assert!(u.pixels != r.pixels);
    assert!(
        (mean(&u) - mean(&r)).abs() < 0.01,
        "{} vs {}",
        mean(&u),
        mean(&r)
    );
}

/// A camera over a lit checker floor (drawn unlit when `floor_unlit`), with a unit sphere of
/// surface `glass` in front when given.
fn glass_over_checker(floor_unlit: bool, glass: Option<Surface>) -> World {
    let mut w = World::new();
    w.spawn((Camera::legacy(
        DVec3::new(0.0, -5.0, 1.0),
        DVec3::new(0.0, 1.0, -0.1),
        1.0,
    ),));
    w.spawn((Light {
        position: DVec3::new(-3.0, -5.0, 8.0),
        half_size: 0.0,
        color: DVec3::ONE,
        intensity: 1.0,
    },));
    let floor = w.spawn((
        Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        Checker {
            color: DVec3::splat(0.2),
            color2: DVec3::ONE,
            scale: 0.5,
        },
    ));
    if floor_unlit {
        w.insert_one(floor, unlit()).expect("floor exists");
    }
    if let Some(surface) = glass {
        w.spawn((
            Sphere {
                center: DVec3::new(0.0, 0.0, 1.0),
                radius: 1.0,
            },
            surface,
        ));
    }
    w
}

#[test]
fn transparent_index_one_sphere_is_invisible() {
    // Opacity 1, index 1: light passes straight through; the image is the scene without it.
    let scene_with = |glass: bool| {
        let surface = Surface {
            transmission: 1.0,
            ior: 1.0,
            ..Surface::default()
        };
        let w = glass_over_checker(true, glass.then_some(surface));
        let mut s = small(40, 30);
        s.recursion = 4;
        render(w, s).0
    };
    let (with, without) = (scene_with(true), scene_with(false));
    let worst = with
        .pixels
        .iter()
        .zip(&without.pixels)
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "largest difference {worst}");
}

#[test]
fn refraction_at_index_1_5_and_100_over_a_checker_stays_finite() {
    // Only finiteness and that refraction ran; the bend itself is measured in `refraction.rs`.
    for ior in [1.5, 100.0] {
        let surface = Surface {
            transmission: 0.9,
            ior,
            ..Surface::default()
        };
        let w = glass_over_checker(false, Some(surface));
        let mut s = small(40, 30);
        s.recursion = 8;
        let (film, counters) = render(w, s);
        assert!(film.pixels.iter().all(|p| p.is_finite()));
        assert_eq!(counters.nonfinite_dropped, 0);
        assert!(
            counters.refraction_rays > 0,
            "ior {ior}: refraction rays cast"
        );
    }
}

#[test]
fn occlusion_darkens_contact_and_counts_its_rays() {
    let mut w = World::new();
    w.spawn((top_camera(6.0),));
    w.spawn((
        Sphere {
            center: DVec3::new(0.0, 0.0, 0.5),
            radius: 0.5,
        },
        Solid { color: DVec3::ONE },
    ));
    w.spawn((
        Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        Solid { color: DVec3::ONE },
    ));
    let mut s = small(41, 41);
    s.ambient = DVec3::ONE; // no lights: lighting is the ambient term, so only AO varies
    s.occlusion = Some(Occlusion {
        samples: 25,
        radius: 1.0,
        method: SampleMethod::Uniform,
    });
    let (film, counters) = render(w, s);
    // Floor right next to the ball (x = 0.55) is darker than floor far from it (x = 2.3).
    let near = film.get(20 + (0.55 * 41.0 / 6.0 + 0.5) as u32, 20).x;
    let far = film.get(20 + (2.3 * 41.0 / 6.0) as u32, 20).x;
    assert!(near < far, "near {near} far {far}");
    assert!(far <= 1.0 && near >= 0.5, "AO factor is 0.5 + AO/2");
    assert_eq!(
        counters.occlusion_rays,
        25 * 41 * 41,
        "25 rays per hit, every pixel hits"
    );
}

#[test]
fn every_feature_at_once_has_no_nan_or_infinity() {
    let mut e = engine_with(&scene("everything.ron"));
    e.settings_mut().width = 80;
    e.settings_mut().height = 60;
    e.settings_mut().output = None;
    let report = e.run().expect("render");
    let film = e.resources().get::<Film>().unwrap();
    assert!(film.pixels.iter().all(|p| p.is_finite()));
    assert_eq!(report.counters.nonfinite_dropped, 0);
    // It really used everything.
    let c = report.counters;
    assert!(c.reflection_rays > 0 && c.refraction_rays > 0 && c.occlusion_rays > 0);
    assert!(c.texture_lookups > 0 && c.light_samples > c.shadow_rays / 2);
    let plan = e.plan();
    for stage in [
        "gather-spheres",
        "gather-planes",
        "gather-triangles",
        "gather-polygons",
        "gather-meshes",
        "gather-checker",
        "gather-images",
        "reduce-supersamples",
    ] {
        assert!(plan.runs(stage), "{stage} runs");
    }
}

#[test]
fn example_scenes_render_without_nan() {
    for name in [
        "spheres.ron",
        "glass.ron",
        "occlusion.ron",
        "soft-shadows.ron",
        "triangles.ron",
        "polygon.ron",
        "textures.ron",
        "bunny.ron",
        "spot.ron",
    ] {
        let mut e = engine_with(&scene(name));
        e.settings_mut().width = 48;
        e.settings_mut().height = 36;
        e.settings_mut().output = None;
        let report = e.run().unwrap_or_else(|err| panic!("{name}: {err}"));
        assert!(
            e.resources()
                .get::<Film>()
                .unwrap()
                .pixels
                .iter()
                .all(|p| p.is_finite()),
            "{name}"
        );
        assert_eq!(report.counters.nonfinite_dropped, 0, "{name}");
    }
}

#[test]
fn plan_leaves_out_what_a_scene_does_not_use() {
    let details = |name: &str| {
        let e = engine_with(&scene(name));
        e.plan().entry("shade").unwrap().details.join("\n")
    };
    let bare = details("spheres-only.ron");
    for off in [
        "soft shadows: off",
        "refraction: off",
        "occlusion: off",
        "textures: off",
        "reflection: off",
    ] {
        assert!(bare.contains(off), "spheres-only: `{off}` in\n{bare}");
    }
    let all = details("everything.ron");
    for on in [
        "soft shadows: on",
        "refraction: on",
        "occlusion: on",
        "textures: on",
        "reflection: on",
    ] {
        assert!(all.contains(on), "everything: `{on}` in\n{all}");
    }
    let e = engine_with(&scene("spheres-only.ron"));
    let plan = e.plan();
    for skipped in [
        "gather-checker",
        "gather-images",
        "gather-meshes",
        "build-bvh",
        "reduce-supersamples",
    ] {
        assert!(!plan.runs(skipped), "spheres-only skips {skipped}");
    }
}
