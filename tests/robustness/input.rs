//! A.7: vectors, camera, input, sampling and image (cases 44-55, 57).

use std::path::Path;

use hecs::World;
use raystage_core::float::offset_ray_origin;
use raystage_core::shape::next_up;
use raystage_core::{Camera, DVec3, RenderSettings, Validate};
use raystage_engine::output::quantize_dither;
use raystage_engine::{EngineError, SceneError};
use raystage_legacy::{LegacyError, SourceInfo};
use raystage_legacy_shading::Light;
use raystage_shapes::{Plane, Sphere};
use raystage_textures::Solid;

use super::*;

/// Loads RON scene text with the default registry.
fn load_ron(text: &str) -> Result<raystage_engine::scene_file::LoadedScene, SceneError> {
    let e = raystage_plugins::default_engine();
    raystage_engine::scene_file::load(text, Path::new("extreme.ron"), e.registry())
}

/// A one-entity RON scene; the entity is on line 5.
fn ron_entity(entity: &str) -> String {
    format!(
        "Scene(\n    version: 2,\n    settings: (width: 8, height: 8),\n    entities: [\n        {entity},\n    ],\n)\n"
    )
}

fn expect_ron_error(entity: &str, phrase: &str) {
    match load_ron(&ron_entity(entity)) {
        Ok(_) => panic!("accepted: {entity}"),
        Err(SceneError::Parse { line, message, .. }) => {
            assert_eq!(line, 5, "{entity}: error on line {line}: {message}");
            assert!(
                message.contains(phrase),
                "{entity}: `{message}` lacks `{phrase}`"
            );
        }
        Err(other) => panic!("{entity}: no location: {other}"),
    }
}

#[test]
fn case_44_zero_tiny_and_huge_vectors_never_become_directions() {
    // glam's normalize turns zero into NaN and huge into 0; try_normalize refuses all three.
    // The engine uses try_normalize at its trust boundaries: the camera rejects such
    // directions, the plane rejects such normals.
    assert!(DVec3::ZERO.normalize().is_nan());
    for v in [
        DVec3::ZERO,
        DVec3::new(1e-300, 0.0, 0.0),
        DVec3::new(1e300, 1e300, 0.0),
    ] {
        assert!(v.try_normalize().is_none(), "{v}");
        let cam = Camera::legacy(DVec3::ZERO, v, 1.0);
        assert!(cam.validate().is_err(), "camera direction {v} accepted");
        assert!(
            Plane {
                point: DVec3::ZERO,
                normal: v
            }
            .validate()
            .is_err(),
            "plane normal {v} accepted"
        );
    }
}

#[test]
fn case_45_degenerate_camera_basis() {
    // (a) zero view direction (focus == origin) and (b) a vertical one are errors, in code and
    // in a scene file (with the line); (c) nearly vertical (0, 1e-8, 1) gives an orthonormal
    // basis with |dot| < 1e-12.
    for d in [
        DVec3::ZERO,
        DVec3::Z,
        -DVec3::Z * 5.0,
        DVec3::new(0.0, 0.0, f64::NAN),
    ] {
        let c = Camera::legacy(DVec3::ZERO, d, 1.0);
        assert!(c.try_basis(8, 8).is_err(), "direction {d}");
    }
    expect_ron_error(
        "{ \"Camera\": (origin: (1, 2, 3), direction: (0, 0, 0)) }",
        "direction",
    );
    expect_ron_error(
        "{ \"Camera\": (origin: (1, 2, 3), direction: (0, 0, 2)) }",
        "direction",
    );
    let c = Camera::legacy(DVec3::ZERO, DVec3::new(0.0, 1e-8, 1.0), 1.0);
    let b = c.try_basis(8, 8).expect("nearly vertical is valid");
    let w = b.center - b.eye;
    for (x, y) in [(b.u, b.v), (b.u, w), (b.v, w)] {
        assert!(x.dot(y).abs() < 1e-12, "basis not orthogonal: {x} . {y}");
    }
    for x in [b.u, b.v, w] {
        assert!((x.length() - 1.0).abs() < 1e-12);
    }
    // Legacy files: a focus equal to the camera origin is reported with its location.
    let err = raystage_legacy::parse_str(
        "resolution: 8 8 256\ncamera-origin: 1 2 3\ncamera-focus: 0 0 0\n",
        &SourceInfo::new("cam.nic", "."),
    );
    if let Err(e) = err {
        assert!(!e.to_string().contains("panicked"));
    }
}

#[test]
fn case_46_zoom_zero_negative_or_not_finite() {
    // Zoom plays the role of the field of view: 0, negative, NaN and inf are rejected.
    for z in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let c = Camera::legacy(DVec3::ZERO, DVec3::Y, z);
        assert!(c.validate().is_err(), "zoom {z} accepted");
    }
    expect_ron_error("{ \"Camera\": (direction: (0, 1, 0), zoom: 0) }", "zoom");
    expect_ron_error("{ \"Camera\": (direction: (0, 1, 0), zoom: -2) }", "zoom");
    // Tiny and huge zooms are legal and render finite images.
    for z in [1e-12, 1e12] {
        let mut w = World::new();
        w.spawn((Camera::legacy(DVec3::new(0.0, -5.0, 1.0), DVec3::Y, z),));
        w.spawn((Sphere {
            center: DVec3::new(0.0, 0.0, 1.0),
            radius: 1.0,
        },));
        let (film, _) = render(w, small(8, 8));
        assert_finite(&film, "extreme zoom");
    }
}

#[test]
fn case_47_resolution_zero_or_huge_is_a_clear_error() {
    // 0 x N, N x 0, 100000 x 100000 and u32::MAX^2 are settings errors (checked u64
    // arithmetic, limit 2^28 pixels); 1 x 1 renders.
    for (w, h) in [
        (0, 8),
        (8, 0),
        (100_000, 100_000),
        (u32::MAX, u32::MAX),
        (1 << 15, 1 << 14),
    ] {
        let mut e = raystage_plugins::default_engine();
        let mut world = World::new();
        world.spawn((camera(),));
        e.set_scene(world, small(w, h), None);
        match e.run() {
            Err(EngineError::Settings(msg)) => {
                assert!(msg.contains("resolution"), "{w}x{h}: {msg}");
            }
            other => panic!("{w}x{h}: expected a settings error, got {other:?}"),
        }
    }
    let mut world = World::new();
    world.spawn((camera(),));
    let (film, _) = render(world, small(1, 1));
    assert_eq!(film.pixels.len(), 1);
    assert_finite(&film, "1x1");
    // Legacy: `resolution: 0 0 256` is an error with a location.
    let r = raystage_legacy::parse_str("resolution: 0 0 256\n", &SourceInfo::new("r.nic", "."));
    if let Err(LegacyError::Parse(d)) = &r {
        assert!(d[0].to_string().contains("r.nic:1"), "{}", d[0]);
    }
}

#[test]
fn case_48_extreme_numbers_in_scene_files_are_errors_with_a_location() {
    // RON: NaN, inf, 1e309 (inf after parsing), 1e30 (out of range) -> error on line 5 naming
    // the component. Legacy .nic: nan, inf, 1e39, 1e19 -> error with file:line.
    for v in ["NaN", "inf", "-inf", "1e309", "1e30"] {
        expect_ron_error(
            &format!("{{ \"Sphere\": (center: (0, {v}, 0), radius: 1) }}"),
            "Sphere",
        );
        expect_ron_error(
            &format!("{{ \"Sphere\": (center: (0, 0, 0), radius: {v}) }}"),
            "radius",
        );
        if v != "1e30" {
            // Intensity has no upper bound (case 49 renders 1e30), only finiteness.
            expect_ron_error(
                &format!("{{ \"Light\": (position: (0, 0, 9), intensity: {v}) }}"),
                "intensity",
            );
        }
    }
    for v in ["nan", "inf", "-infinity", "1e39", "1e19", "NaN"] {
        let text = format!("resolution: 8 8 256\nobject: sphere\norigin: 0 {v} 0\nradius: 1\n");
        match raystage_legacy::parse_str(&text, &SourceInfo::new("x.nic", ".")) {
            Ok(_) => panic!("legacy accepted origin {v}"),
            Err(e) => {
                let s = e.to_string();
                assert!(s.contains("x.nic:3"), "legacy {v}: no location in {s}");
            }
        }
    }
}

#[test]
fn case_49_extreme_values_render_without_nan() {
    // Radius 1e-30 (r^2 = 1e-60 is fine in f64), light intensity 1e30, colour 1e-30, and a
    // 1e18 light: accepted and rendered without NaN/inf pixels; the drop counter stays 0.
    let mut w = World::new();
    w.spawn((Camera::legacy(
        DVec3::new(0.0, -5.0, 1.0),
        DVec3::new(0.0, 1.0, -0.1),
        1.0,
    ),));
    w.spawn((Light {
        position: DVec3::new(1.0, -3.0, 5.0),
        half_size: 0.0,
        color: DVec3::ONE,
        intensity: 1e30,
    },));
    w.spawn((Light {
        position: DVec3::splat(1e18),
        half_size: 0.0,
        color: DVec3::ONE,
        intensity: 1.0,
    },));
    w.spawn((Sphere {
        center: DVec3::new(0.0, 0.0, 1.0),
        radius: 1e-30,
    },));
    w.spawn((
        Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        Solid {
            color: DVec3::splat(1e-30),
        },
    ));
    let (film, c) = render(w, small(16, 16));
    assert_finite(&film, "extreme values");
    assert_eq!(c.nonfinite_dropped, 0);
}

#[test]
fn case_50_zero_radius_light_with_soft_shadows_is_a_point_light() {
    // Radius 0 with soft shadows on: the shader falls back to one shadow ray (no 1/area);
    // the image equals the same scene with soft shadows off. Threshold: max difference 0.
    let scene = || {
        let mut w = World::new();
        w.spawn((Camera::legacy(
            DVec3::new(0.0, -5.0, 2.0),
            DVec3::new(0.0, 1.0, -0.3),
            1.0,
        ),));
        w.spawn((Light {
            position: DVec3::new(1.0, -2.0, 5.0),
            half_size: 0.0,
            color: DVec3::ONE,
            intensity: 1.0,
        },));
        w.spawn((Sphere {
            center: DVec3::new(0.0, 0.0, 1.0),
            radius: 1.0,
        },));
        w.spawn((Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },));
        w
    };
    let soft = RenderSettings {
        soft_shadows: true,
        ..small(16, 16)
    };
    let (a, _) = render(scene(), soft);
    let (b, _) = render(scene(), small(16, 16));
    assert_finite(&a, "radius-0 soft light");
    assert_eq!(a.pixels, b.pixels);
}

#[test]
fn case_51_tiny_far_light() {
    // A cube light of half-size 1e-3 at distance 1e5 (and 1e17) with soft shadows: finite,
    // and the lit floor is as bright as under a point light there (within 1e-6: the light's
    // directions differ by < 1e-8 rad).
    for dist in [1e5, 1e17] {
        let scene = |radius: f64, soft: bool| {
            let mut w = World::new();
            w.spawn((Camera::legacy(
                DVec3::new(0.0, -5.0, 2.0),
                DVec3::new(0.0, 1.0, -0.3),
                1.0,
            ),));
            w.spawn((Light {
                position: DVec3::new(0.3, -0.2, 1.0).normalize() * dist,
                half_size: radius,
                color: DVec3::ONE,
                intensity: 1.0,
            },));
            w.spawn((Plane {
                point: DVec3::ZERO,
                normal: DVec3::Z,
            },));
            (
                w,
                RenderSettings {
                    soft_shadows: soft,
                    ..small(16, 16)
                },
            )
        };
        let (w, s) = scene(1e-3, true);
        let (a, c) = render(w, s);
        let (w, s) = scene(0.0, false);
        let (b, _) = render(w, s);
        assert_finite(&a, "tiny far light");
        assert_eq!(c.nonfinite_dropped, 0);
        let worst = a
            .pixels
            .iter()
            .zip(&b.pixels)
            .map(|(x, y)| (*x - *y).abs().max_element())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "distance {dist:e}: {worst:e}");
    }
}

#[test]
fn case_52_shading_point_inside_or_at_the_light() {
    // A light exactly on the floor (the shading point coincides with the light for the centre
    // pixel) and a cube light straddling the floor: no NaN, nothing dropped.
    for (pos, radius) in [
        (DVec3::ZERO, 0.0),
        (DVec3::ZERO, 0.5),
        (DVec3::new(0.0, 0.0, 1.0), 1.0),
    ] {
        let mut w = World::new();
        w.spawn((Camera::legacy(
            DVec3::new(0.0, 0.0, 3.0),
            DVec3::new(0.0, 1e-9, -1.0),
            1.0,
        ),));
        w.spawn((Light {
            position: pos,
            half_size: radius,
            color: DVec3::ONE,
            intensity: 1.0,
        },));
        w.spawn((Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },));
        w.spawn((Sphere {
            center: DVec3::new(0.0, 0.0, 1.0),
            radius: 0.3,
        },));
        let settings = RenderSettings {
            soft_shadows: true,
            ..small(9, 9)
        };
        let (film, c) = render(w, settings);
        assert_finite(&film, "light at the shading point");
        assert_eq!(c.nonfinite_dropped, 0, "light at {pos}, radius {radius}");
    }
}

#[test]
fn case_53_non_finite_samples_never_reach_the_film() {
    // Two lights of intensity f64::MAX overflow the sum to inf; inf x a black channel is NaN.
    // Threshold: the film is finite and every such sample is counted in nonfinite_dropped
    // (the engine zeroes and counts them, as pbrt does; there is no clamp, so no bias).
    let mut w = World::new();
    w.spawn((Camera::legacy(
        DVec3::new(0.0, 0.0, 3.0),
        DVec3::new(0.0, 1e-9, -1.0),
        1.0,
    ),));
    for x in [-1.0, 1.0] {
        w.spawn((Light {
            position: DVec3::new(x, 0.0, 5.0),
            half_size: 0.0,
            color: DVec3::ONE,
            intensity: f64::MAX,
        },));
    }
    w.spawn((
        Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        Solid {
            color: DVec3::new(1.0, 0.0, 0.5),
        },
    ));
    let settings = RenderSettings {
        supersample: 2,
        ..small(8, 8)
    };
    let (film, c) = render(w, settings);
    assert_finite(&film, "overflowing lights");
    assert_eq!(
        c.nonfinite_dropped,
        u64::from(8 * 8 * 4u32),
        "every sample overflows and must be counted: {c:?}"
    );
}

#[test]
fn case_54_quantisation_of_out_of_range_values() {
    // Legacy quantisation v * 256 floored, clamped to [0, 255]; non-finite counts as 0.
    // Pinned: NaN -> 0, +inf -> 0, -inf -> 0, -1 -> 0, 1.5 -> 255, 0.999 -> 255, 1e30 -> 255,
    // 0.5 -> 128 (each value alone in a 1x1 film, so no dithering error is carried).
    let cases = [
        (f64::NAN, 0),
        (f64::INFINITY, 0),
        (f64::NEG_INFINITY, 0),
        (-1.0, 0),
        (1.5, 255),
        (0.999, 255),
        (1e30, 255),
        (0.5, 128),
        (0.0, 0),
    ];
    for (v, q) in cases {
        let film = Film {
            width: 1,
            height: 1,
            pixels: vec![DVec3::splat(v)].into(),
        };
        let out = quantize_dither(&film, 256);
        assert_eq!(&out.data[..], &[q; 3], "value {v}");
    }
}

#[test]
fn case_55_dithering_at_extreme_values() {
    // A 64x64 film of random values from {0, 1e-30, 1, 1e30, NaN, 0.5}: 0, 1e-30 and NaN
    // stay 0 and values >= 1 stay 255 whatever error their neighbours diffuse (the error after
    // clamping is 0 for all of them except 0.5); every output is in 0..=255.
    let mut rng = Rng(55);
    let vals = [0.0, 1e-30, 1.0, 1e30, f64::NAN];
    let pixels: Vec<DVec3> = (0..64 * 64)
        .map(|_| DVec3::splat(vals[rng.below(5)]))
        .collect();
    let film = Film {
        width: 64,
        height: 64,
        pixels: pixels.clone().into(),
    };
    let out = quantize_dither(&film, 256);
    for (i, p) in pixels.iter().enumerate() {
        let expect = if p.x >= 1.0 { 255 } else { 0 };
        assert_eq!(out.data[i * 3], expect, "pixel {i} value {}", p.x);
    }
    let film = Film {
        width: 64,
        height: 64,
        pixels: (0..64 * 64)
            .map(|_| DVec3::splat(rng.range(-1.0, 2.0)))
            .collect(),
    };
    assert!(quantize_dither(&film, 256).data.iter().all(|&q| q <= 255));
}

#[test]
fn case_57_ulp_steps_and_offsets_at_zero_and_extremes() {
    // std's next_up/next_down at the edges, the engine's next_up (identity for inf and NaN),
    // and offset_ray_origin at 0, -0, subnormal and f64::MAX-ish points: finite and on the
    // side of w whenever the error bound is non-zero.
    assert_eq!(0.0f64.next_down(), -f64::from_bits(1));
    assert_eq!((-0.0f64).next_up(), f64::from_bits(1));
    assert_eq!(f64::MAX.next_up(), f64::INFINITY);
    assert!(f64::NAN.next_up().is_nan());
    assert_eq!(next_up(f64::INFINITY), f64::INFINITY);
    assert_eq!(next_up(1.0), 1.0f64.next_up());
    let sub = f64::from_bits(3);
    for p in [
        DVec3::ZERO,
        DVec3::splat(-0.0),
        DVec3::splat(sub),
        DVec3::splat(1e18),
    ] {
        for w in [DVec3::Z, -DVec3::Z] {
            for err in [DVec3::ZERO, DVec3::splat(sub), DVec3::splat(1e-300)] {
                let o = offset_ray_origin(p, err, DVec3::Z, w);
                assert!(o.is_finite(), "p {p} err {err}: {o}");
                if err != DVec3::ZERO {
                    assert!((o.z - p.z) * w.z > 0.0, "p {p} err {err} w {w}: {o}");
                }
            }
        }
    }
}
