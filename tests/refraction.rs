//! Refraction measured: the sky colour `(1 - d.z, 1 - d.z, 1)` of a ray that leaves the glass
//! encodes its direction's z, so a pixel's colour reads back how much its ray was bent. The
//! predictions below use angles (Snell's law as `sin t = sin i / n`, rotations in the plane of
//! incidence), not the engine's vector formula; the legacy model keeps `|d|` through every
//! bounce, so the refracted direction is `|d|` times the unit one.
//!
//! Thresholds: 1e-9 on colours and on `n1 sin t1 - n2 sin t2`; both sides are f64 maths on the
//! same geometry and agree to about 1e-14, so 1e-9 leaves room without hiding a wrong bend (a
//! mistake of 1e-6 radians already fails it).

use hecs::World;
use raystage_core::{Camera, DVec3, RenderSettings};
use raystage_engine::{Film, SceneGeometry};
use raystage_legacy_shading::Surface;
use raystage_shapes::{Plane, Sphere};

const TOL: f64 = 1e-9;

/// The legacy sky seen along `d`.
fn sky(d: DVec3) -> DVec3 {
    DVec3::new(1.0 - d.z, 1.0 - d.z, 1.0)
}

/// Clear glass: everything transmitted, nothing reflected, index `ior`.
fn glass(ior: f64) -> Surface {
    Surface {
        transmission: 1.0,
        ior,
        ..Surface::default()
    }
}

fn settings(size: u32, recursion: u32) -> RenderSettings {
    RenderSettings {
        width: size,
        height: size,
        recursion,
        output: None,
        ..RenderSettings::default()
    }
}

/// Renders `world`; returns the float film, and the engine for queries.
fn render(world: World, s: RenderSettings) -> (Film, raystage_engine::Engine) {
    let mut e = raystage_plugins::default_engine();
    e.set_scene(world, s, None);
    e.run().expect("render");
    let film = e.resources().get::<Film>().expect("film").clone();
    (film, e)
}

/// `v` rotated by angle `a` towards the unit vector `s` perpendicular to the unit `v`.
fn turn(v: DVec3, s: DVec3, a: f64) -> DVec3 {
    v * a.cos() + s * a.sin()
}

/// The unit part of `v` perpendicular to the unit `n` (None when `v` is along `n`).
fn tangent(v: DVec3, n: DVec3) -> Option<DVec3> {
    (v - n * v.dot(n)).try_normalize()
}

const EYE: DVec3 = DVec3::new(0.0, -5.0, 0.0);
const CENTRE: DVec3 = DVec3::ZERO;

fn sphere_scene(ior: f64) -> World {
    let mut w = World::new();
    w.spawn((Camera::legacy(EYE, DVec3::Y, 2.0),));
    w.spawn((
        Sphere {
            center: CENTRE,
            radius: 1.0,
        },
        glass(ior),
    ));
    w
}

/// Where the camera ray `(o, d)` through a unit glass sphere of index `n` ends up: `None` if
/// it misses, else the incidence angle and the direction it leaves with (length `|d|`).
/// Entering, the ray turns from the inward normal by `t = asin(sin i / n)`; the chord makes
/// the same angle `t` with both normals, so it leaves at `i` again, turned the other way.
fn through_sphere(o: DVec3, d: DVec3, n: f64) -> Option<(f64, DVec3)> {
    let u = d.normalize();
    let oc = o - CENTRE;
    let h = oc.dot(u);
    let disc = h * h - (oc.length_squared() - 1.0);
    if disc <= 0.0 {
        return None;
    }
    let p1 = o + u * (-h - disc.sqrt());
    let n1 = (p1 - CENTRE).normalize();
    let i = (-u.dot(n1)).clamp(-1.0, 1.0).acos();
    let t = (i.sin() / n).asin();
    let Some(s) = tangent(u, n1) else {
        return Some((0.0, d)); // along the normal: no bend
    };
    let inside = turn(-n1, s, t);
    let p2 = p1 + inside * (2.0 * t.cos());
    let n2 = (p2 - CENTRE).normalize();
    let s2 = tangent(inside, n2).expect("the chord is not along the normal");
    Some((i, turn(n2, s2, i) * d.length()))
}

#[test]
fn a_glass_sphere_bends_each_ray_by_snells_law_twice() {
    // 64 x 64 pixels, one sample each at the pixel's corner, a unit sphere 5 ahead. Every
    // pixel must show the sky along the ray predicted by `through_sphere` (misses: the camera
    // ray itself), except a ring within 2% of the silhouette, where the bend is too
    // ill-conditioned to compare at 1e-9 (the grazing limit), and which is skipped.
    for ior in [1.0, 1.33, 1.5, 2.4] {
        let (film, _) = render(sphere_scene(ior), settings(64, 2));
        let cam = Camera::legacy(EYE, DVec3::Y, 2.0);
        let b = cam.try_basis(64, 64).unwrap();
        let (mut bent, mut straight, mut worst) = (0, 0, 0.0f64);
        for y in 0..64 {
            for x in 0..64 {
                let r = b.ray(f64::from(x), f64::from(y));
                let u = r.dir.normalize();
                let miss = (EYE - CENTRE).cross(u).length(); // the ray's distance from the centre
                if (0.98..1.02).contains(&miss) {
                    continue;
                }
                let expected = match through_sphere(r.origin, r.dir, ior) {
                    Some((_, out)) => {
                        bent += 1;
                        sky(out)
                    }
                    None => {
                        straight += 1;
                        sky(r.dir)
                    }
                };
                let e = (film.get(x, y) - expected).abs().max_element();
                worst = worst.max(e);
                assert!(
                    e < TOL,
                    "index {ior}, pixel ({x}, {y}): {} vs {expected}",
                    film.get(x, y)
                );
            }
        }
        eprintln!("index {ior}: {bent} bent and {straight} straight pixels, worst {worst:e}");
        assert!(bent > 1000 && straight > 1000, "{bent} {straight}");
    }
}

#[test]
fn the_bend_read_from_the_pixels_satisfies_snells_law() {
    // The centre column's rays lie in the plane x = 0 with the sphere's centre, so they stay
    // there: each leaves at elevation `asin(out.z / |d|)`, read from its pixel's colour
    // (`out.z = 1 - red`). The ray turns by `i - t` on entry and again on exit, so the
    // measured turn `delta` gives the refraction angle `t = i - delta / 2`, with `i` from the
    // engine's own hit (SceneGeometry::closest and its surface normal). Then
    // `sin i = n sin t` must hold (air outside, index n inside).
    for ior in [1.33, 1.5] {
        let (film, e) = render(sphere_scene(ior), settings(64, 2));
        let geometry = e.resources().get::<SceneGeometry>().expect("geometry");
        let cam = *e.world().query::<&Camera>().iter().next().unwrap().1;
        let b = cam.try_basis(64, 64).unwrap();
        let (mut measured, mut worst) = (0, 0.0f64);
        for y in 0..64 {
            let r = b.ray(32.0, f64::from(y));
            assert_eq!(r.dir.x, 0.0, "the centre column");
            let Some(hit) = geometry.closest(&r, f64::INFINITY) else {
                continue;
            };
            let s = geometry.surface(&r, &hit);
            let len = r.dir.length();
            let i = (-r.dir.dot(s.n) / len).acos();
            if i.sin() > 0.95 || i.sin() < 1e-3 {
                continue; // near grazing, or so central that the turn is below rounding
            }
            let rising = (r.dir.z / len).asin();
            let leaving = ((1.0 - film.get(32, y).x) / len).asin();
            // Rays above the centre turn down, rays below turn up.
            let delta = (rising - leaving) * s.n.z.signum();
            let t = i - delta / 2.0;
            let residual = i.sin() - ior * t.sin();
            worst = worst.max(residual.abs());
            assert!(
                residual.abs() < TOL,
                "index {ior}, row {y}: i = {i}, measured t = {t}, sin i - n sin t = {residual:e}"
            );
            // A real bend: refraction turned this ray by a visible angle.
            assert!(delta > 0.01, "row {y}: turned by {delta}");
            measured += 1;
        }
        eprintln!("index {ior}: {measured} rows measured, worst residual {worst:e}");
        assert!(measured >= 20, "{measured} rows");
    }
}

#[test]
fn glass_needs_two_bounces_to_see_through() {
    // Recursion 1: the refracted ray reaches the inside of the sphere at depth 0, where no
    // further ray is cast; it shows the glass's own lit colour, black without lights.
    let (film, _) = render(sphere_scene(1.5), settings(64, 1));
    assert_eq!(film.get(32, 32), DVec3::ZERO);
    assert_eq!(film.get(0, 0), sky(film_ray(0, 0)));
}

fn film_ray(x: u32, y: u32) -> DVec3 {
    let cam = Camera::legacy(EYE, DVec3::Y, 2.0);
    cam.try_basis(64, 64)
        .unwrap()
        .ray(f64::from(x), f64::from(y))
        .dir
}

#[test]
fn leaving_a_flat_glass_refracts_below_the_critical_angle_and_reflects_beyond() {
    // The camera is inside glass of index n filling z < 0 (the plane's normal +z points out,
    // so rays going up leave the glass), looking up at 45 degrees: incidence angles from about
    // 18 to 72 degrees. A ray at incidence i leaves at t with sin t = n sin i, where that is
    // below 1; beyond the critical angle it is totally reflected (the legacy fallback: the
    // mirror direction) and sees the sky below the horizon, brighter than 1. The pixel's red
    // channel gives the leaving ray's z: `cos t = (1 - red) / |d|` for refracted rays.
    for ior in [1.33, 1.5] {
        let mut w = World::new();
        let cam = Camera::legacy(DVec3::new(0.0, 0.0, -1.0), DVec3::new(0.0, 1.0, 1.0), 1.0);
        w.spawn((cam,));
        w.spawn((
            Plane {
                point: DVec3::ZERO,
                normal: DVec3::Z,
            },
            glass(ior),
        ));
        let (film, _) = render(w, settings(48, 1));
        let b = cam.try_basis(48, 48).unwrap();
        let (mut refracted, mut reflected) = (0, 0);
        for y in 0..48 {
            for x in 0..48 {
                let d = b.ray(f64::from(x), f64::from(y)).dir;
                let len = d.length();
                let i = (d.z / len).acos();
                let sin_t = ior * i.sin();
                if (sin_t - 1.0).abs() < 1e-6 {
                    continue; // at the critical angle itself
                }
                let p = film.get(x, y);
                if sin_t > 1.0 {
                    reflected += 1;
                    let mirror = DVec3::new(d.x, d.y, -d.z);
                    assert!(
                        (p - sky(mirror)).abs().max_element() < TOL,
                        "index {ior}, ({x}, {y}): {p}, expected total internal reflection"
                    );
                    continue;
                }
                refracted += 1;
                // Predicted: turned away from the normal in the plane of incidence.
                let horizontal = DVec3::new(d.x, d.y, 0.0).normalize();
                let out = turn(DVec3::Z, horizontal, sin_t.asin()) * len;
                assert!(
                    (p - sky(out)).abs().max_element() < TOL,
                    "index {ior}, ({x}, {y}): {p} vs {}",
                    sky(out)
                );
                // Measured: Snell's law from the colour (air outside, index n inside).
                let cos_t = (1.0 - p.x) / len;
                let residual = ior * i.sin() - (1.0 - cos_t * cos_t).sqrt();
                assert!(residual.abs() < TOL, "({x}, {y}): {residual:e}");
            }
        }
        eprintln!("index {ior}: {refracted} refracted, {reflected} totally reflected");
        assert!(
            refracted > 200 && reflected > 200,
            "{refracted} {reflected}"
        );
    }
}
