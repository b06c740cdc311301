//! A.6: reflection, refraction, recursion (cases 36-40, 42).

use hecs::World;
use raystage_core::{Camera, DVec3};
use raystage_legacy_shading::shade::refract;
use raystage_legacy_shading::{Light, Surface};
use raystage_shapes::{Plane, Sphere};
use raystage_textures::Solid;

use super::*;

fn glass(ior: f64, reflection: f64) -> Surface {
    Surface {
        reflection,
        transmission: 1.0,
        ior,
        unlit: false,
    }
}

#[test]
fn case_36_total_internal_reflection() {
    // Leaving glass (eta 1.5) at 60 degrees: refract gives None (not a zero vector), and a
    // render where most refracted rays undergo TIR has no NaN (the shader reflects instead).
    let d = DVec3::new(60f64.to_radians().sin(), 0.0, 60f64.to_radians().cos());
    assert!(refract(d, DVec3::Z, 1.5).is_none(), "TIR expected");
    // Critical angle: asin(1/1.5) = 41.8 degrees; just below it refracts, with a finite result.
    let below = 41.8f64.to_radians() - 1e-6;
    let d = DVec3::new(below.sin(), 0.0, below.cos());
    let t = refract(d, DVec3::Z, 1.5).expect("just below the critical angle");
    assert!(t.is_finite() && t.z > 0.0, "{t}");
    let (film, c) = render(glass_scene(1.5, 0.0), settings_rec(24, 24, 8));
    assert_finite(&film, "TIR scene");
    assert_eq!(c.nonfinite_dropped, 0);
    assert!(c.refraction_rays > 0);
}

fn glass_scene(ior: f64, reflection: f64) -> World {
    let mut w = World::new();
    w.spawn((Camera::legacy(
        DVec3::new(0.0, -4.0, 1.0),
        DVec3::new(0.0, 1.0, -0.1),
        1.0,
    ),));
    w.spawn((Light {
        position: DVec3::new(-3.0, -5.0, 8.0),
        half_size: 0.0,
        color: DVec3::ONE,
        intensity: 1.0,
    },));
    w.spawn((
        Sphere {
            center: DVec3::new(0.0, 0.0, 1.0),
            radius: 1.0,
        },
        glass(ior, reflection),
    ));
    w.spawn((
        Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        Solid {
            color: DVec3::new(0.8, 0.7, 0.6),
        },
    ));
    w
}

fn settings_rec(w: u32, h: u32, recursion: u32) -> RenderSettings {
    RenderSettings {
        recursion,
        ..small(w, h)
    }
}

#[test]
fn case_37_cosines_beyond_one_from_rounding() {
    // "Unit" normals 1 + 1e-6 long and directions exactly along them: cos slightly > 1.
    // Threshold: every refracted direction finite, for both sides and eta in {1, 1.5, 100}.
    for scale in [1.0 + 1e-6, 1.0 + 1e-12, 1.0 - 1e-12] {
        let n = DVec3::Z * scale;
        for d in [DVec3::Z, -DVec3::Z, DVec3::new(1e-9, 0.0, -1.0)] {
            for ior in [1.0, 1.5, 100.0] {
                if let Some(t) = refract(d, n, ior) {
                    assert!(t.is_finite(), "d {d}, |n| {scale}, ior {ior}: {t}");
                }
            }
        }
    }
}

#[test]
fn case_38_refraction_continues_to_the_other_side() {
    // For random incident directions on both sides of n: dot(t, n) has the sign of dot(d, n)
    // (the ray goes through), and the result obeys Snell's law. 10^4 cases per eta.
    let mut rng = Rng(38);
    for ior in [1.0, 1.33, 1.5, 2.4, 100.0] {
        for _ in 0..10_000 {
            let n = rng.dir();
            let d = rng.dir();
            if d.dot(n) == 0.0 {
                continue;
            }
            let Some(t) = refract(d, n, ior) else {
                continue;
            };
            assert!(t.dot(n) * d.dot(n) > 0.0, "ior {ior}: d {d} n {n} -> t {t}");
            let (sin_i, sin_t) = (
                d.normalize().cross(n).length(),
                t.normalize().cross(n).length(),
            );
            let (ni, nt) = if d.dot(n) < 0.0 {
                (1.0, ior)
            } else {
                (ior, 1.0)
            };
            assert!(
                (ni * sin_i - nt * sin_t).abs() < 1e-9 * ior,
                "Snell: {ni} {sin_i} {nt} {sin_t}"
            );
        }
    }
}

#[test]
fn case_39_index_one_glass_is_invisible() {
    // A fully transparent sphere of index 1 in front of the sky: the render equals the render
    // without the sphere (directions unchanged, spawned twice, no double offset visible).
    // Threshold: max pixel difference < 1e-9; refract(d, n, 1) == d within 1e-12.
    let mut rng = Rng(39);
    for _ in 0..1000 {
        let (d, n) = (rng.dir(), rng.dir());
        let t = refract(d, n, 1.0).expect("no TIR at index 1");
        assert!((t - d).length() < 1e-12, "{d} -> {t}");
    }
    let scene = |with: bool| {
        let mut w = World::new();
        w.spawn((Camera::legacy(
            DVec3::new(0.0, -4.0, 1.0),
            DVec3::new(0.0, 1.0, 0.0),
            1.0,
        ),));
        if with {
            w.spawn((
                Sphere {
                    center: DVec3::new(0.0, 0.0, 1.0),
                    radius: 1.0,
                },
                glass(1.0, 0.0),
            ));
        }
        w
    };
    let (a, _) = render(scene(true), settings_rec(32, 32, 4));
    let (b, _) = render(scene(false), settings_rec(32, 32, 4));
    let worst = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(x, y)| (*x - *y).abs().max_element())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-9,
        "index-1 sphere visible: max difference {worst:e}"
    );
}

#[test]
fn case_40_very_high_index() {
    // Index 100 and 1e18 (the validation limit): refract is finite; a render of index-100
    // glass is finite; 1e30 and non-finite or non-positive indices are rejected at load.
    use raystage_core::Validate;
    for ior in [100.0, 1e18] {
        for d in [DVec3::new(0.3, 0.0, -1.0), DVec3::new(0.3, 0.0, 1.0)] {
            if let Some(t) = refract(d, DVec3::Z, ior) {
                assert!(t.is_finite(), "ior {ior}: {t}");
            }
        }
    }
    for bad in [1e30, f64::INFINITY, f64::NAN, 0.0, -1.5] {
        assert!(glass(bad, 0.0).validate().is_err(), "index {bad} accepted");
    }
    let (film, c) = render(glass_scene(100.0, 0.5), settings_rec(24, 24, 6));
    assert_finite(&film, "index 100");
    assert_eq!(c.nonfinite_dropped, 0);
}

/// Two facing perfect mirrors with the camera between them, looking along the normals.
pub fn mirrors() -> World {
    let mut w = World::new();
    w.spawn((Camera::legacy(DVec3::ZERO, DVec3::new(1.0, 0.0, 0.0), 4.0),));
    for x in [-1.0, 1.0] {
        w.spawn((
            Plane {
                point: DVec3::new(x, 0.0, 0.0),
                normal: DVec3::new(-x, 0.0, 0.0),
            },
            Surface {
                reflection: 1.0,
                ..Surface::default()
            },
        ));
    }
    w
}

#[test]
fn case_42_two_facing_mirrors_at_full_recursion() {
    // The largest recursion the engine accepts (1000): the render terminates and the film is
    // finite (0.75^1000 underflows towards 0, never NaN). Every camera ray has d.x = 1 and
    // nothing lies between the mirrors, so each path bounces until the depth runs out: the
    // hits at depths 1000..=1 each spawn one reflection ray, the one at depth 0 none, and a
    // perfect mirror shows no colour of its own, so every pixel is black. 1001 is rejected.
    let (film, c) = render(mirrors(), settings_rec(4, 4, 1000));
    assert_finite(&film, "mirrors");
    assert_eq!(c.nonfinite_dropped, 0);
    assert_eq!(c.camera_rays, 16);
    assert_eq!(c.reflection_rays, 1000 * c.camera_rays, "{c:?}");
    assert!(film.pixels.iter().all(|p| *p == DVec3::ZERO));
    let mut e = raystage_plugins::default_engine();
    e.set_scene(mirrors(), settings_rec(4, 4, 1001), None);
    let err = e
        .run()
        .expect_err("recursion 1001 must be rejected")
        .to_string();
    assert!(err.contains("recursion"), "{err}");
}
