//! A.5: acceleration and traversal (cases 27-35), through the engine's `SceneGeometry`.
//!
//! The root package cannot name `raystage_bvh` (not a dev-dependency), so these cases test
//! what renders use: `SceneGeometry::closest` / `occluded`, with the top-level BVH that the
//! `build-bvh` stage builds for 8 or more bounded primitives (`linked` runs it), must equal a
//! brute-force loop over every primitive (`brute_closest`).

use hecs::World;
use raystage_core::{Aabb, DVec3, Ray, Validate};
use raystage_shapes::{Plane, Sphere, Triangle};

use super::*;

fn tri(v: [DVec3; 3]) -> Triangle {
    Triangle {
        vertices: v,
        uvs: None,
    }
}

/// `closest` agrees with brute force: same primitive, or the same t (ties).
fn agrees(g: &SceneGeometry, ray: &Ray) -> Result<(), String> {
    let fast = g.closest(ray, f64::INFINITY);
    let slow = brute_closest(g, ray);
    match (fast, slow) {
        (None, None) => Ok(()),
        (Some(f), Some((t, s, p))) if (f.set, f.prim) == (s, p) || f.hit.t == t => Ok(()),
        (f, s) => Err(format!("closest {f:?} vs brute force {s:?}")),
    }
}

#[test]
fn case_27_signed_zero_directions_on_box_planes_give_one_answer() {
    // A unit cube of 12 triangles; rays o = (x, 0.5, -1) with x on and next to the slab plane
    // x = 0 / x = 1 and d = (+-0, 0, 1). Threshold: +0 and -0 give the same hit (or miss) with
    // the same t, and both agree with brute force.
    let corners: Vec<DVec3> = (0..8)
        .map(|i| DVec3::new(f64::from(i & 1), f64::from((i >> 1) & 1), f64::from(i >> 2)))
        .collect();
    let faces = [
        [0, 1, 3, 2],
        [4, 6, 7, 5],
        [0, 4, 5, 1],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 5, 7, 3],
    ];
    let mut w = World::new();
    for f in faces {
        let q = f.map(|i| corners[i]);
        w.spawn((tri([q[0], q[1], q[2]]),));
        w.spawn((tri([q[0], q[2], q[3]]),));
    }
    let e = linked(w);
    let g = geometry(&e);
    for x in [0.0, 1.0, 0.5, -1e-7, 1.0 + 1e-7, -0.0] {
        for (o, dp, dm) in [
            (
                DVec3::new(x, 0.5, -1.0),
                DVec3::new(0.0, 0.0, 1.0),
                DVec3::new(-0.0, 0.0, 1.0),
            ),
            (
                DVec3::new(0.5, x, -1.0),
                DVec3::new(0.0, 0.0, 1.0),
                DVec3::new(0.0, -0.0, 1.0),
            ),
            (
                DVec3::new(-1.0, 0.5, x),
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(1.0, -0.0, -0.0),
            ),
        ] {
            let a = g.closest(&Ray::new(o, dp), f64::INFINITY).map(|h| h.hit.t);
            let b = g.closest(&Ray::new(o, dm), f64::INFINITY).map(|h| h.hit.t);
            assert_eq!(a, b, "o = {o}: +0 gives {a:?}, -0 gives {b:?}");
            agrees(g, &Ray::new(o, dp)).unwrap();
            agrees(g, &Ray::new(o, dm)).unwrap();
        }
    }
}

#[test]
fn case_28_every_primitive_hit_by_the_exact_test_is_found() {
    // Random triangles (size 1e-3 .. 1e3, positions up to 1e5) plus spheres; rays aimed at
    // vertices (bounding-box corners). Threshold: closest == brute force for all 6000 rays.
    let mut rng = Rng(28);
    let mut w = World::new();
    let mut verts = Vec::new();
    for _ in 0..300 {
        let s = 10f64.powf(rng.range(-3.0, 3.0));
        let c = rng.cube() * 1e5;
        let v = [c, c + rng.cube() * s, c + rng.cube() * s];
        verts.extend(v);
        w.spawn((tri(v),));
        w.spawn((Sphere {
            center: rng.cube() * 1e5,
            radius: s,
        },));
    }
    let e = linked(w);
    let g = geometry(&e);
    assert!(
        g.has_top_level(),
        "600 bounded primitives: the top-level BVH must be built"
    );
    let mut hits = 0;
    for _ in 0..6000 {
        let v = verts[rng.below(verts.len())];
        let o = v + rng.dir() * 10f64.powf(rng.range(-2.0, 4.0));
        let ray = Ray::new(o, v - o);
        agrees(g, &ray).unwrap();
        hits += usize::from(g.closest(&ray, f64::INFINITY).is_some());
    }
    assert!(hits > 3000, "only {hits}/6000 vertex rays hit anything");
}

#[test]
fn case_29_flat_axis_aligned_geometry() {
    // A 20x20 grid of triangles at z = 3 (zero-thickness boxes): 20000 rays at triangle
    // centres. Threshold: 0 misses.
    let mut w = World::new();
    let mut centres = Vec::new();
    for i in 0..20 {
        for j in 0..20 {
            let p = DVec3::new(f64::from(i), f64::from(j), 3.0);
            w.spawn((tri([p, p + DVec3::X, p + DVec3::Y]),));
            centres.push(p + DVec3::new(1.0 / 3.0, 1.0 / 3.0, 0.0));
        }
    }
    let e = linked(w);
    let g = geometry(&e);
    let mut rng = Rng(29);
    let mut miss = 0;
    for k in 0..20_000 {
        let c = centres[k % centres.len()];
        let o = c + DVec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(1.0, 5.0),
        );
        miss += usize::from(g.closest(&Ray::new(o, c - o), f64::INFINITY).is_none());
    }
    assert_eq!(miss, 0, "{miss}/20000 rays missed flat triangles");
}

#[test]
fn case_30_invalid_rays_are_rejected_before_traversal() {
    // NaN / inf origins and directions, zero directions, NaN t_max: no hit, not occluded, and
    // cheap (10^5 invalid rays over 2000 primitives must not take longer than 10^3 valid rays
    // would need to traverse everything: < 1 s).
    let mut w = World::new();
    let mut rng = Rng(30);
    for _ in 0..1000 {
        let c = rng.cube() * 10.0;
        w.spawn((tri([c, c + DVec3::X, c + DVec3::Y]),));
        w.spawn((Sphere {
            center: rng.cube() * 10.0,
            radius: 0.5,
        },));
    }
    w.spawn((Plane {
        point: DVec3::ZERO,
        normal: DVec3::Z,
    },));
    let e = linked(w);
    let g = geometry(&e);
    let bad = [
        Ray::new(DVec3::new(f64::NAN, 0.5, -1.0), DVec3::Z),
        Ray::new(DVec3::ZERO, DVec3::new(f64::NAN, 0.0, 1.0)),
        Ray::new(DVec3::new(f64::INFINITY, 0.0, 0.0), DVec3::Z),
        Ray::new(DVec3::ZERO, DVec3::new(0.0, f64::NEG_INFINITY, 1.0)),
        Ray::new(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO),
    ];
    let start = std::time::Instant::now();
    for i in 0..100_000 {
        let r = bad[i % bad.len()];
        assert!(g.closest(&r, f64::INFINITY).is_none(), "{r:?} hit");
        assert!(!g.occluded(&r, f64::INFINITY), "{r:?} occluded");
    }
    let valid = Ray::new(DVec3::new(0.0, 0.0, 20.0), -DVec3::Z);
    assert!(
        g.closest(&valid, f64::NAN).is_none(),
        "NaN t_max must not hit"
    );
    assert!(!g.occluded(&valid, f64::NAN), "NaN t_max must not occlude");
    let secs = start.elapsed().as_secs_f64();
    assert!(secs < 1.0, "10^5 invalid rays took {secs} s");
}

#[test]
fn case_31_garbage_geometry_is_rejected_with_a_message() {
    // Embree's GarbageGeometryTest: vertex coordinates from random 64-bit patterns. Every
    // triangle that validation accepts is finite and within +-1e18 and non-degenerate; the
    // rest are rejected with a message (never a panic). A world of accepted ones links and
    // answers queries like brute force.
    let mut rng = Rng(31);
    let mut w = World::new();
    let (mut accepted, mut rejected) = (0, 0);
    for _ in 0..5000 {
        let v = [0; 3].map(|_| {
            DVec3::new(
                f64::from_bits(rng.next_u64()),
                f64::from_bits(rng.next_u64()),
                f64::from_bits(rng.next_u64()),
            )
        });
        // Half of them: small random bit patterns (denormals, tiny, moderate exponents).
        let v = if rng.f() < 0.5 {
            v.map(|p| {
                p.map(|x| {
                    if x.is_finite() {
                        (x.abs().log2() % 60.0).exp2() * x.signum()
                    } else {
                        x
                    }
                })
            })
        } else {
            v
        };
        let t = tri(v);
        match t.validate() {
            Ok(()) => {
                accepted += 1;
                assert!(
                    v.iter()
                        .all(|p| p.is_finite() && p.abs().max_element() <= 1e18)
                );
                w.spawn((t,));
            }
            Err(msg) => {
                rejected += 1;
                assert!(!msg.message.is_empty());
            }
        }
    }
    assert!(
        accepted > 100 && rejected > 100,
        "{accepted} accepted, {rejected} rejected"
    );
    let e = linked(w);
    let g = geometry(&e);
    for _ in 0..300 {
        let ray = Ray::new(rng.cube() * 1e10, rng.dir());
        agrees(g, &ray).unwrap();
        if let Some(h) = g.closest(&ray, f64::INFINITY) {
            let s = g.surface(&ray, &h);
            assert!(
                h.hit.t.is_finite() && s.p.is_finite() && s.n.is_finite(),
                "{s:?}"
            );
        }
    }
}

#[test]
fn case_32_hundred_thousand_copies_of_one_triangle() {
    // Embree's overlapping_primitives: 10^5 identical triangles (10^6 entities take too long
    // to spawn and scan without a mesh component or BVH: ~2 s per 10^5 here). Threshold: the
    // scene links, a ray hits at the right t, ties go to the lowest object id (object 0).
    let mut w = World::new();
    let v = [DVec3::ZERO, DVec3::X, DVec3::Y];
    for _ in 0..100_000 {
        w.spawn((tri(v),));
    }
    let e = linked(w);
    let g = geometry(&e);
    assert_eq!(g.primitive_count(), 100_000);
    let ray = Ray::new(DVec3::new(0.2, 0.2, 1.0), -DVec3::Z);
    let h = g.closest(&ray, f64::INFINITY).expect("hit");
    assert!((h.hit.t - 1.0).abs() < 1e-12);
    assert_eq!(h.object, 0, "ties go to the lowest object id");
    assert!(g.occluded(&ray, 2.0));
    assert!(
        g.closest(
            &Ray::new(DVec3::new(0.8, 0.8, 1.0), -DVec3::Z),
            f64::INFINITY
        )
        .is_none()
    );
}

#[test]
fn case_33_scene_extent_beyond_the_documented_range_is_rejected() {
    // Extents of 1e20 and 1e30 are rejected at load (MAX_COORDINATE = 1e18); 1e18 itself is
    // accepted and geometry spanning +-1e18 answers like brute force.
    for big in [1e20, 1e30, f64::MAX] {
        assert!(
            Sphere {
                center: DVec3::splat(big),
                radius: 1.0
            }
            .validate()
            .is_err()
        );
        assert!(
            Sphere {
                center: DVec3::ZERO,
                radius: big
            }
            .validate()
            .is_err()
        );
        assert!(
            tri([DVec3::ZERO, DVec3::X * big, DVec3::Y])
                .validate()
                .is_err()
        );
    }
    let mut w = World::new();
    let mut rng = Rng(33);
    for i in 0..16 {
        let c = DVec3::new(-1e18 + f64::from(i) * 1.3e17, 0.0, 0.0);
        let t = tri([c, c + DVec3::Y * 1e16, c + DVec3::Z * 1e16]);
        t.validate().unwrap();
        w.spawn((t,));
    }
    let e = linked(w);
    let g = geometry(&e);
    for _ in 0..500 {
        let ray = Ray::new(
            DVec3::new(rng.range(-1e18, 1e18), 1e15, 1e15),
            DVec3::new(rng.range(-1.0, 1.0), -0.01, -0.01),
        );
        agrees(g, &ray).unwrap();
    }
}

#[test]
fn case_34_adversarial_depth() {
    // Centroids at 2^0 .. 2^59 on x (each split peels off one primitive: a degenerate tree);
    // 2^60 and up exceed the coordinate range. Threshold: links and equals brute force.
    let mut w = World::new();
    for k in 0..60 {
        let x = 2f64.powi(k);
        w.spawn((tri([
            DVec3::new(x, 0.0, 0.0),
            DVec3::new(x, 1.0, 0.0),
            DVec3::new(x, 0.0, 1.0),
        ]),));
    }
    let e = linked(w);
    let g = geometry(&e);
    let mut rng = Rng(34);
    for k in 0..60 {
        let ray = Ray::new(
            DVec3::new(-1.0, 0.2, 0.2),
            DVec3::new(1.0, rng.range(-1e-3, 1e-3) / 2f64.powi(k), 0.0),
        );
        agrees(g, &ray).unwrap();
        assert!(g.closest(&ray, f64::INFINITY).is_some());
    }
}

#[test]
fn case_35_long_thin_criss_crossing_triangles_equal_brute_force() {
    // 2000 triangles 1e4 long and 1e-3 wide, criss-crossing the origin; 2000 random rays.
    let mut rng = Rng(35);
    let mut w = World::new();
    for _ in 0..2000 {
        let a = rng.dir() * 5e3;
        let side = a.cross(rng.dir()).normalize() * 1e-3;
        let z = rng.range(-10.0, 10.0) * DVec3::Z;
        w.spawn((tri([-a + z, a + z, a + side + z]),));
    }
    let e = linked(w);
    let g = geometry(&e);
    let mut hits = 0;
    for _ in 0..2000 {
        let o = rng.cube() * 100.0 + DVec3::Z * 50.0;
        let ray = Ray::new(
            o,
            DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), -1.0),
        );
        agrees(g, &ray).unwrap();
        hits += usize::from(g.closest(&ray, f64::INFINITY).is_some());
    }
    assert!(hits > 0);
}

#[test]
fn case_56_nan_in_boxes_is_empty() {
    // min/max NaN semantics the box code relies on: a box with a NaN corner reports empty (the
    // top-level build skips such boxes), and growing the empty box by a NaN point stays empty.
    let nan_box = Aabb {
        min: DVec3::new(f64::NAN, 0.0, 0.0),
        max: DVec3::ONE,
    };
    assert!(nan_box.is_empty());
    assert!(Aabb::EMPTY.grow(DVec3::NAN).is_empty());
    assert_eq!(nan_box.surface_area(), 0.0);
    // Pinned scalar semantics: f64::min / max drop NaN in either position.
    assert_eq!(f64::NAN.min(1.0), 1.0);
    assert_eq!(1.0f64.min(f64::NAN), 1.0);
    assert_eq!(f64::NAN.max(1.0), 1.0);
}
