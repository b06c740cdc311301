//! Property tests of every shape through the engine's `SceneGeometry`, with all four shape
//! kinds present, at scales 1e-3 .. 1e5 and far from the origin: a ray aimed at a random point
//! of a shape hits it (or something in front of it), and rays spawned from a hit (reflected,
//! transmitted, random) never re-hit the primitive they leave, except for the far side of a
//! sphere entered from outside.

use hecs::World;
use raystage_core::{DVec3, Ray};
use raystage_shapes::{Plane, Polygon, Sphere, Triangle};

use super::*;

#[derive(Debug)]
struct Setup {
    scale: f64,
    base: DVec3,
    /// Random unit vectors and numbers that place the shapes and rays.
    frame: [DVec3; 4],
    uv: [(f64, f64); 8],
}

fn gen_setup(rng: &mut Rng) -> Setup {
    let scale = 10f64.powf(rng.range(-3.0, 5.0));
    let far = if rng.f() < 0.3 {
        FAR * rng.range(0.5, 2.0)
    } else {
        DVec3::ZERO
    };
    Setup {
        scale,
        base: rng.cube() * 10.0 * scale + far,
        frame: [rng.dir(), rng.dir(), rng.dir(), rng.dir()],
        uv: [0; 8].map(|_| (rng.f(), rng.f())),
    }
}

/// The world: a sphere, a plane, a triangle and a polygon around `base`, and the points to aim
/// at on each (kind index 0..4).
fn build(s: &Setup) -> (World, Vec<(usize, DVec3)>) {
    let (sc, b) = (s.scale, s.base);
    let [a, bb, c, d] = s.frame;
    let mut w = World::new();
    let mut targets = Vec::new();
    // Sphere.
    let center = b + a * 3.0 * sc;
    w.spawn((Sphere { center, radius: sc },));
    targets.push((0, center + d * sc));
    // Plane through b with normal bb.
    w.spawn((Plane {
        point: b,
        normal: bb,
    },));
    let t1 = bb.any_orthonormal_vector();
    let t2 = bb.cross(t1);
    let (u, v) = s.uv[0];
    targets.push((1, b + (t1 * (u - 0.5) + t2 * (v - 0.5)) * 4.0 * sc));
    // Triangle.
    let v0 = b + c * 2.0 * sc;
    let v1 = v0 + a.cross(c).normalize_or(DVec3::X) * sc;
    let v2 = v0 + d * sc;
    w.spawn((Triangle {
        vertices: [v0, v1, v2],
        uvs: None,
    },));
    let (mut u, mut v) = s.uv[1];
    if u + v > 1.0 {
        (u, v) = (1.0 - u, 1.0 - v);
    }
    targets.push((2, v0 + (v1 - v0) * u + (v2 - v0) * v));
    // Polygon: a convex hexagon in the plane spanned by (t1', t2') around p0.
    let n = c.cross(d).normalize_or(DVec3::Z);
    let p1 = n.any_orthonormal_vector();
    let p2 = n.cross(p1);
    let p0 = b - c * 2.0 * sc;
    let ring: Vec<DVec3> = (0..6)
        .map(|k| {
            let ang = f64::from(k) * std::f64::consts::TAU / 6.0;
            p0 + (p1 * ang.cos() + p2 * ang.sin()) * sc
        })
        .collect();
    w.spawn((Polygon { vertices: ring },));
    let (u, v) = s.uv[2];
    targets.push((3, p0 + (p1 * (u - 0.5) + p2 * (v - 0.5)) * sc));
    (w, targets)
}

#[test]
fn prop_every_shape_is_hit_where_aimed_and_never_rehit() {
    // 150 random setups x 4 shapes x (1 aimed ray + 12 spawned rays). Thresholds: every aimed
    // ray hits (its target's shape, or something strictly in front of the target); 0 re-hits
    // of the primitive a spawned ray leaves (sphere: only towards the outside).
    check_prop("shapes", 0x5eed, 150, gen_setup, |s| {
        let (w, targets) = build(s);
        let e = linked(w);
        let g = geometry(&e);
        let mut rng = Rng(s.scale.to_bits());
        for (kind, target) in targets {
            let o = target + rng.dir() * s.scale * 10f64.powf(rng.range(-1.0, 1.5));
            let ray = Ray::new(o, target - o);
            let Some(hit) = g.closest(&ray, f64::INFINITY) else {
                return Err(format!(
                    "ray at shape {kind} ({target}) from {o} missed everything"
                ));
            };
            let set_kind = g.sets()[hit.set as usize].kind();
            // t of the target is 1 (the direction is target - o), up to the rounding of the
            // target point itself (a few ulps of its coordinates) relative to the ray length.
            let tol =
                1e-9 + 64.0 * f64::EPSILON * target.abs().max_element() / (target - o).length();
            if hit.hit.t > 1.0 + tol {
                return Err(format!(
                    "shape {kind}: closest hit {set_kind} beyond the target"
                ));
            }
            let sf = g.surface(&ray, &hit);
            let mut dirs = vec![ray.dir - 2.0 * ray.dir.dot(sf.n) * sf.n, ray.dir];
            dirs.extend((0..10).map(|_| rng.dir()));
            for dir in dirs {
                let leaving_outward = dir.dot(sf.n) > 0.0;
                if set_kind == "sphere" && !leaving_outward {
                    continue; // into the sphere: its far side is a legitimate hit (case 6)
                }
                if rehits(g, &hit, &spawn(&sf, dir)) {
                    return Err(format!("{set_kind} re-hit by a ray spawned along {dir}"));
                }
            }
        }
        Ok(())
    });
}
