//! A.2: triangles: watertightness, degeneracy, extremes (cases 9-17).

use hecs::World;
use raystage_core::{DVec3, Ray, Validate};
use raystage_shapes::{Plane, Triangle};

use super::*;

pub fn tri(v: [DVec3; 3]) -> Triangle {
    Triangle {
        vertices: v,
        uvs: None,
    }
}

/// A fan of 8 slightly non-planar triangles around `c`: returns (triangles, rim vertices).
fn fan(c: DVec3, scale: f64) -> (Vec<Triangle>, Vec<DVec3>) {
    let rim: Vec<DVec3> = (0..8)
        .map(|i| {
            let a = f64::from(i) * std::f64::consts::TAU / 8.0 + 0.1;
            let bump = if i % 2 == 0 { 0.03 } else { -0.02 };
            c + DVec3::new(a.cos(), a.sin(), bump) * scale
        })
        .collect();
    let hub = c + DVec3::new(0.0, 0.0, 0.01 * scale);
    let tris = (0..8)
        .map(|i| tri([hub, rim[i], rim[(i + 1) % 8]]))
        .collect();
    let mut points = vec![hub];
    points.extend(rim);
    (tris, points)
}

fn world_of(tris: Vec<Triangle>) -> World {
    let mut w = World::new();
    for t in tris {
        w.spawn((t,));
    }
    w
}

/// Number of rays (of 20000) aimed at points on the fan's shared edges (`vertex`: at the hub)
/// that hit nothing, and the number that hit two or more triangles.
fn fan_misses(c: DVec3, vertex: bool, seed: u64) -> (usize, usize) {
    let (tris, pts) = fan(c, 1.0);
    let e = linked(world_of(tris));
    let g = geometry(&e);
    let mut rng = Rng(seed);
    let (mut miss, mut double) = (0, 0);
    for _ in 0..20_000 {
        let target = if vertex {
            pts[0]
        } else {
            let k = 1 + rng.below(8);
            pts[0] + (pts[k] - pts[0]) * rng.f()
        };
        let o = target
            + DVec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(0.5, 3.0),
            );
        let ray = Ray::new(o, target - o);
        if g.closest(&ray, f64::INFINITY).is_none() {
            miss += 1;
        }
        let n = (0..8)
            .filter(|&p| g.sets()[0].intersect_prim(p, &ray, f64::INFINITY).is_some())
            .count();
        double += usize::from(n >= 2);
    }
    (miss, double)
}

#[test]
fn case_09_rays_through_a_shared_edge_hit() {
    // 20000 rays at random points of the fan's shared edges, at the origin and far away.
    // Threshold: 0 misses (the catalog measured 1600 for Moller-Trumbore).
    for c in [DVec3::ZERO, FAR] {
        let (miss, _) = fan_misses(c, false, 9);
        assert_eq!(
            miss, 0,
            "fan at {c}: {miss}/20000 edge rays missed both triangles"
        );
    }
}

/// A closed 16x16 (or `n x n`) tessellated sphere around `c` with radii perturbed by up to
/// `perturb`, coincident poles and a closed seam: (triangles, vertices).
pub fn tess_sphere(
    c: DVec3,
    r: f64,
    n: usize,
    perturb: f64,
    seed: u64,
) -> (Vec<Triangle>, Vec<DVec3>) {
    let mut rng = Rng(seed);
    let mut verts = Vec::new();
    let south = c - DVec3::Z * (r + rng.f() * perturb);
    let north = c + DVec3::Z * (r + rng.f() * perturb);
    for i in 1..n {
        let th = std::f64::consts::PI * i as f64 / n as f64;
        for j in 0..n {
            let ph = std::f64::consts::TAU * j as f64 / n as f64;
            let rr = r + rng.f() * perturb;
            verts.push(c + DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), -th.cos()) * rr);
        }
    }
    let at = |i: usize, j: usize| verts[(i - 1) * n + j % n];
    let mut tris = Vec::new();
    for j in 0..n {
        tris.push(tri([south, at(1, j + 1), at(1, j)]));
        tris.push(tri([north, at(n - 1, j), at(n - 1, j + 1)]));
    }
    for i in 1..n - 1 {
        for j in 0..n {
            tris.push(tri([at(i, j), at(i, j + 1), at(i + 1, j + 1)]));
            tris.push(tri([at(i, j), at(i + 1, j + 1), at(i + 1, j)]));
        }
    }
    let mut all = vec![south, north];
    all.extend(verts);
    (tris, all)
}

#[test]
fn case_10_rays_through_a_shared_vertex_hit() {
    // (a) 20000 rays at the fan's hub vertex; (b) pbrt's disabled Triangle.Watertight: a 16x16
    // sphere with radii perturbed by up to 5, rays from within radius 0.5 of the centre aimed
    // at random vertices. At the origin and far away. Threshold: 0 misses everywhere.
    for c in [DVec3::ZERO, FAR] {
        let (miss, _) = fan_misses(c, true, 10);
        assert_eq!(miss, 0, "fan hub at {c}: {miss}/20000 missed");
        let (tris, verts) = tess_sphere(c, 1.0, 16, 5.0, 10);
        let e = linked(world_of(tris));
        let g = geometry(&e);
        let mut rng = Rng(11);
        let mut miss = 0;
        for _ in 0..20_000 {
            let o = c + rng.dir() * 0.5 * rng.f().cbrt();
            let v = verts[rng.below(verts.len())];
            if g.closest(&Ray::new(o, v - o), f64::INFINITY).is_none() {
                miss += 1;
            }
        }
        assert_eq!(
            miss, 0,
            "closed mesh at {c}: {miss}/20000 vertex rays escaped"
        );
    }
}

#[test]
fn case_11_closed_mesh_seen_from_inside() {
    // Embree's protocol: a 50x50-segment sphere, r = 2, at (148376, 1234, -223423); origins
    // in [-1, 1]^3 around the centre, random directions. Plane variant: a 12x12 grid at
    // x = pos.x, rays from pos - (3, 0, 0) along (1, rand, rand). Threshold: 0 escapes of
    // 4000 + 4000 (Embree fails above 2e-5).
    let (tris, _) = tess_sphere(FAR, 2.0, 50, 0.0, 0);
    let e = linked(world_of(tris));
    let g = geometry(&e);
    let mut rng = Rng(11);
    let mut escaped = 0;
    for _ in 0..4000 {
        let o = FAR + rng.cube();
        if g.closest(&Ray::new(o, rng.dir()), f64::INFINITY).is_none() {
            escaped += 1;
        }
    }
    assert_eq!(escaped, 0, "{escaped}/4000 rays escaped the closed mesh");

    let mut tris = Vec::new();
    let cell = 2.0 / 12.0;
    for i in 0..12 {
        for j in 0..12 {
            let p = |a: usize, b: usize| {
                FAR + DVec3::new(0.0, -1.0 + a as f64 * cell, -1.0 + b as f64 * cell)
            };
            tris.push(tri([p(i, j), p(i + 1, j), p(i + 1, j + 1)]));
            tris.push(tri([p(i, j), p(i + 1, j + 1), p(i, j + 1)]));
        }
    }
    let e = linked(world_of(tris));
    let g = geometry(&e);
    let mut missed = 0;
    for _ in 0..4000 {
        let o = FAR - DVec3::new(3.0, 0.0, 0.0);
        let d = DVec3::new(1.0, rng.range(-0.3, 0.3), rng.range(-0.3, 0.3));
        if g.closest(&Ray::new(o, d), f64::INFINITY).is_none() {
            missed += 1;
        }
    }
    assert_eq!(missed, 0, "{missed}/4000 rays went through the 12x12 grid");
}

#[test]
fn case_12_watertight_means_at_least_one_hit_and_inside_is_decided_by_the_normal() {
    // Far-offset fan edges: every ray hits >= 1 triangle; double hits are allowed (counted and
    // documented, not asserted). Inside/outside from the sign of dot(d, n_g) at the first hit
    // (not by counting crossings) is right for every ray from inside a closed mesh.
    let (miss, double) = fan_misses(FAR, false, 12);
    assert_eq!(miss, 0, "{miss}/20000 missed");
    eprintln!("case 12: {double}/20000 edge rays reported by two triangles (allowed)");
    let (tris, _) = tess_sphere(DVec3::ZERO, 2.0, 16, 0.0, 0);
    let e = linked(world_of(tris));
    let g = geometry(&e);
    let mut rng = Rng(12);
    let mut wrong = 0;
    for _ in 0..4000 {
        let o = rng.cube() * 0.9;
        let ray = Ray::new(o, rng.dir());
        let hit = g.closest(&ray, f64::INFINITY).expect("closed");
        let s = g.surface(&ray, &hit);
        let outward = if s.n.dot(s.p) > 0.0 { s.n } else { -s.n };
        wrong += usize::from(!(ray.dir.dot(outward) > 0.0));
    }
    assert_eq!(
        wrong, 0,
        "{wrong}/4000 rays from inside classified as outside"
    );
}

#[test]
fn case_13_degenerate_triangles_are_rejected_not_nan() {
    // pbrt's Triangle.BadCases (collinear) and v0 = v1 = v2: rejected at validation with a
    // message, and a world built in code fails to link with an error (no panic, no NaN normal).
    let bad = [
        [
            DVec3::new(-1113.45459, -79.049614, -56.2431908),
            DVec3::new(-1113.45459, -87.0922699, -56.2431908),
            DVec3::new(-1113.45459, -79.2090149, -56.2431908),
        ],
        [DVec3::ONE; 3],
    ];
    for v in bad {
        let t = tri(v);
        let err = t.validate().expect_err("degenerate triangle accepted");
        assert!(err.message.contains("zero area"), "{err}");
        let mut w = World::new();
        w.spawn((camera(),));
        w.spawn((t,));
        let mut e = raystage_plugins::default_engine();
        e.set_scene(w, small(2, 2), None);
        let msg = e.run_until("link").expect_err("link must fail").to_string();
        assert!(msg.contains("zero area"), "{msg}");
    }
}

#[test]
fn case_14_nan_and_inf_vertices_are_rejected() {
    // A NaN vertex: validation rejects it (the intersector would otherwise need NaN-safe
    // acceptance tests; it has them too, but the load-time check is the contract).
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let t = tri([DVec3::new(bad, 0.0, 0.0), DVec3::X, DVec3::Y]);
        let err = t.validate().expect_err("non-finite vertex accepted");
        assert!(err.message.contains("finite"), "{err}");
    }
}

#[test]
fn case_15_tiny_and_huge_triangles_hit_head_on() {
    // Scale sweep: legs 1e-6 .. 1e6, head-on rays at 9 interior points each. Threshold: every
    // ray hits (no absolute epsilon anywhere).
    let mut k = -6;
    while k <= 6 {
        let s = 10f64.powi(k);
        let e = linked(world_of(vec![tri([
            DVec3::ZERO,
            DVec3::X * s,
            DVec3::Y * s,
        ])]));
        let g = geometry(&e);
        for (u, v) in [(0.1, 0.1), (0.3, 0.3), (0.8, 0.1), (0.1, 0.8), (0.45, 0.45)] {
            let target = DVec3::new(u, v, 0.0) * s;
            let ray = Ray::new(target + DVec3::Z * s, -DVec3::Z * s);
            let h = g.closest(&ray, f64::INFINITY);
            assert!(h.is_some(), "legs {s:e}: head-on ray at ({u}, {v}) missed");
            assert!((h.unwrap().hit.t - 1.0).abs() < 1e-12);
        }
        k += 1;
    }
}

#[test]
fn case_16_grazing_rays_on_a_long_triangle() {
    // Triangle (0,-1,0), (1000,-1,0), (0,1,0); rays d = (1, 0, -slope) hitting at t = 10.
    // The engine's watertight test runs in f64, so its conservative t > delta_t rejection is
    // ~1e9 smaller than pbrt's f32 one. Pinned: 0 misses of 1000 for every slope down to 1e-9
    // (pbrt f32 loses all rays at 1e-5). Below that the ray's origin is within rounding of
    // the plane and a miss is correct. Option (a) too: the analytic infinite plane is hit at
    // the horizon from height 1.7 at distance 1e4.
    let e = linked(world_of(vec![tri([
        DVec3::new(0.0, -1.0, 0.0),
        DVec3::new(1000.0, -1.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
    ])]));
    let g = geometry(&e);
    let mut rng = Rng(16);
    for k in 1..=9 {
        let slope = 10f64.powi(-k);
        let mut miss = 0;
        for _ in 0..1000 {
            // Inside, 0.05 from the edges: the hypotenuse is y = 1 - x / 500.
            let x = rng.range(1.0, 400.0);
            let target = DVec3::new(x, rng.range(-0.95, 0.95 - x / 500.0), 0.0);
            let d = DVec3::new(1.0, 0.0, -slope);
            if g.closest(&Ray::new(target - d * 10.0, d), f64::INFINITY)
                .is_none()
            {
                miss += 1;
            }
        }
        assert_eq!(miss, 0, "slope {slope:e}: {miss}/1000 missed");
    }
    let mut w = World::new();
    w.spawn((Plane {
        point: DVec3::ZERO,
        normal: DVec3::Z,
    },));
    let e = linked(w);
    let d = DVec3::new(1e4, 0.0, -1.7);
    let h = geometry(&e).closest(&Ray::new(DVec3::new(0.0, 0.0, 1.7), d), f64::INFINITY);
    assert!(h.is_some_and(|h| (h.hit.t - 1.0).abs() < 1e-9), "{h:?}");
}

#[test]
fn case_17_huge_coordinates() {
    // Vertices near 1e7 (f32 ulp 1; fine in f64) and near the documented limit 1e18 hit with
    // finite t; a 1e30 component is rejected at load (|x| <= 1e18 keeps products finite).
    for base in [1e7, 1e17, 5e17] {
        let c = DVec3::new(base, -base, base);
        let s = base * 1e-3;
        let e = linked(world_of(vec![tri([c, c + DVec3::X * s, c + DVec3::Y * s])]));
        let g = geometry(&e);
        let target = c + DVec3::new(0.25, 0.25, 0.0) * s;
        let ray = Ray::new(target + DVec3::Z * s, -DVec3::Z);
        let h = g
            .closest(&ray, f64::INFINITY)
            .expect("hit near the range limit");
        assert!(
            h.hit.t.is_finite() && (h.hit.t / s - 1.0).abs() < 1e-9,
            "{h:?}"
        );
        let sh = g.surface(&ray, &h);
        assert!(sh.p.is_finite() && sh.p_error.is_finite() && sh.n.is_finite());
    }
    let t = tri([DVec3::new(1e30, 0.0, 0.0), DVec3::X, DVec3::Y]);
    let err = t.validate().expect_err("1e30 accepted");
    assert!(err.message.contains("1e18"), "{err}");
}
