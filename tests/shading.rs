//! Pixel values where the legacy model's maths says what they must be.

use raystage_core::{Camera, DVec3, RenderSettings};
use raystage_legacy_shading::{Light, Surface};
use raystage_shapes::{Plane, Sphere};
use raystage_textures::Solid;

fn render(world: hecs::World, settings: RenderSettings) -> raystage_engine::Film {
    let mut e = raystage_plugins::default_engine();
    e.set_scene(world, settings, None);
    e.run().expect("render");
    e.resources()
        .get::<raystage_engine::Film>()
        .unwrap()
        .clone()
}

fn settings(w: u32, h: u32) -> RenderSettings {
    RenderSettings {
        width: w,
        height: h,
        ..RenderSettings::default()
    }
}

#[test]
fn empty_scene_is_the_legacy_sky_from_unnormalised_directions() {
    let mut world = hecs::World::new();
    let cam = Camera::legacy(DVec3::ZERO, DVec3::new(0.0, 1.0, 0.0), 1.0);
    world.spawn((cam,));
    let film = render(world, settings(16, 12));
    let basis = cam.try_basis(16, 12).unwrap();
    for (x, y) in [(0, 0), (8, 6), (15, 11)] {
        let d = basis.ray(f64::from(x), f64::from(y)).dir;
        let c = film.get(x, y);
        assert!(
            (c.x - (1.0 - d.z)).abs() < 1e-12 && (c.z - 1.0).abs() < 1e-12,
            "{c} vs {d}"
        );
    }
    // The top row looks upward: sky below 1 there; bottom row above 1 (kept until output).
    assert!(film.get(8, 0).x < 1.0 && film.get(8, 11).x > 1.0);
}

#[test]
fn lambert_plane_brightness_is_the_cosine_without_falloff() {
    // Camera looking straight down at a white plane; light far off at 60 degrees from the normal.
    let mut world = hecs::World::new();
    world.spawn((Camera::legacy(
        DVec3::new(0.0, 0.0, 5.0),
        DVec3::new(0.0, 1e-9, -1.0),
        1.0,
    ),));
    let theta = 60f64.to_radians();
    world.spawn((Light {
        position: DVec3::new(1e4 * theta.sin(), 0.0, 1e4 * theta.cos()),
        half_size: 0.0,
        color: DVec3::ONE,
        intensity: 1.0,
    },));
    world.spawn((
        Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        Solid { color: DVec3::ONE },
    ));
    let film = render(world, settings(9, 9));
    let c = film.get(4, 4);
    assert!(
        (c.x - theta.cos()).abs() < 1e-3,
        "got {c}, expected {}",
        theta.cos()
    );
    assert!((c - DVec3::splat(c.x)).abs().max_element() < 1e-12, "grey");
}

#[test]
fn shadow_and_full_bright_and_ambient() {
    // A sphere between the plane and the light: the point under it is in shadow, so only the
    // ambient term is left. The unlit sphere shows its colour exactly.
    let mut world = hecs::World::new();
    world.spawn((Camera::legacy(
        DVec3::new(0.0, 0.0, 10.0),
        DVec3::new(0.0, 1e-9, -1.0),
        1.0,
    ),));
    world.spawn((Light {
        position: DVec3::new(0.0, 0.0, 100.0),
        half_size: 0.0,
        color: DVec3::ONE,
        intensity: 1.0,
    },));
    world.spawn((
        Sphere {
            center: DVec3::new(0.0, 0.0, 50.0),
            radius: 1.0,
        },
        Solid { color: DVec3::ONE },
    ));
    world.spawn((
        Sphere {
            center: DVec3::new(3.0, 0.0, 1.0),
            radius: 0.5,
        },
        Solid {
            color: DVec3::new(0.2, 0.4, 0.6),
        },
        Surface {
            unlit: true,
            ..Surface::default()
        },
    ));
    world.spawn((
        Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        Solid {
            color: DVec3::new(0.5, 0.5, 0.5),
        },
    ));
    let mut s = settings(33, 33);
    s.ambient = DVec3::splat(0.1);
    let film = render(world, s);
    let centre = film.get(16, 16);
    assert!(
        (centre - DVec3::splat(0.05)).abs().max_element() < 1e-9,
        "shadowed: {centre}"
    );
    let lit = film.get(1, 16);
    assert!(lit.x > 0.5, "lit plane: {lit}");
    // Find the unlit sphere's pixel: x = 3 at z = 1 seen from z = 10 is 3/9 = 1/3 of the way out.
    let px = 16 + (33.0_f64 / 3.0 * 1.0) as u32;
    let unlit = film.get(px, 16);
    assert!(
        (unlit - DVec3::new(0.2, 0.4, 0.6)).abs().max_element() < 1e-12,
        "unlit: {unlit}"
    );
}

#[test]
fn reflection_adds_three_quarters_of_the_reflected_colour() {
    // A perfect mirror plane (reflection 1) shows only 0.75 * the sky it reflects.
    let mut world = hecs::World::new();
    let cam = Camera::legacy(DVec3::new(0.0, 0.0, 1.0), DVec3::new(0.0, 1.0, -0.5), 1.0);
    world.spawn((cam,));
    world.spawn((
        Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        Surface {
            reflection: 1.0,
            ..Surface::default()
        },
    ));
    let mut s = settings(8, 8);
    s.recursion = 1;
    let film = render(world, s);
    let d = cam.try_basis(8, 8).unwrap().ray(4.0, 6.0).dir;
    let r = DVec3::new(d.x, d.y, -d.z);
    let expected = 0.75 * DVec3::new(1.0 - r.z, 1.0 - r.z, 1.0);
    let c = film.get(4, 6);
    assert!(
        (c - expected).abs().max_element() < 1e-9,
        "{c} vs {expected}"
    );
}
