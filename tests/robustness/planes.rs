//! A.4: planes and polygons (cases 23-26).

use hecs::World;
use raystage_core::{DVec3, Ray, Validate};
use raystage_shapes::{Plane, Polygon, Triangle};

use super::*;

fn poly(v: &[(f64, f64)], offset: DVec3) -> Polygon {
    Polygon {
        vertices: v
            .iter()
            .map(|&(x, y)| DVec3::new(x, y, 0.0) + offset)
            .collect(),
    }
}

#[test]
fn case_23_rays_parallel_to_a_plane() {
    // Plane z = 0 (and a polygon in it); d = (1, 0, 0), (1, 0, -1e-30), (1, 0, -0.0) from on
    // the plane and from above. Thresholds: no hit when n . d == 0; never a NaN t or point.
    let mut w = World::new();
    w.spawn((Plane {
        point: DVec3::ZERO,
        normal: DVec3::Z,
    },));
    w.spawn((poly(
        &[(-1e3, -1e3), (1e3, -1e3), (1e3, 1e3), (-1e3, 1e3)],
        DVec3::ZERO,
    ),));
    let e = linked(w);
    let g = geometry(&e);
    for o in [
        DVec3::ZERO,
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(0.0, 0.0, 1e-300),
    ] {
        for d in [
            DVec3::X,
            DVec3::new(1.0, 0.0, -1e-30),
            DVec3::new(1.0, 0.0, -0.0),
            DVec3::new(1.0, 0.0, 0.0),
        ] {
            let ray = Ray::new(o, d);
            match g.closest(&ray, f64::INFINITY) {
                None => {}
                Some(h) => {
                    assert!(d.z != 0.0, "parallel ray from {o} hit: {h:?}");
                    assert!(h.hit.t.is_finite(), "t = {}", h.hit.t);
                    assert!(g.surface(&ray, &h).p.is_finite());
                }
            }
            assert!(!g.occluded(&ray, f64::INFINITY) || d.z != 0.0);
        }
    }
}

#[test]
fn case_24_infinite_plane_next_to_many_triangles() {
    // A plane with 10^4 small triangles above it: geometry builds, rays that miss every
    // triangle return the plane, rays at triangles return the triangle. Works with or without
    // a top-level BVH (planes have no bounds and must stay outside it).
    let mut w = World::new();
    w.spawn((Plane {
        point: DVec3::ZERO,
        normal: DVec3::Z,
    },));
    let mut rng = Rng(24);
    let mut centres = Vec::new();
    for _ in 0..10_000 {
        let c = DVec3::new(rng.range(-100.0, 100.0), rng.range(-100.0, 100.0), 1.0);
        centres.push(c);
        w.spawn((Triangle {
            vertices: [c, c + DVec3::X * 0.1, c + DVec3::Y * 0.1],
            uvs: None,
        },));
    }
    let e = linked(w);
    let g = geometry(&e);
    for c in centres.iter().take(100) {
        let target = *c + DVec3::new(0.02, 0.02, 0.0);
        let h = g
            .closest(&Ray::new(target + DVec3::Z, -DVec3::Z), f64::INFINITY)
            .expect("triangle");
        assert_ne!(h.object, 0, "the triangle is in front of the plane");
    }
    let mut plane_hits = 0;
    for _ in 0..100 {
        let o = DVec3::new(rng.range(-100.0, 100.0), rng.range(-100.0, 100.0), 0.5);
        if let Some(h) = g.closest(&Ray::new(o, -DVec3::Z), f64::INFINITY) {
            plane_hits += usize::from(h.object == 0);
        }
    }
    assert_eq!(
        plane_hits, 100,
        "rays below the triangles must hit the plane"
    );
}

/// Hits of `ray` over every polygon primitive.
fn poly_hits(g: &SceneGeometry, ray: &Ray) -> usize {
    g.sets()
        .iter()
        .map(|s| {
            (0..s.len() as u32)
                .filter(|&p| s.intersect_prim(p, ray, f64::INFINITY).is_some())
                .count()
        })
        .sum()
}

#[test]
fn case_25_concave_polygon_edges_and_vertices_hit_exactly_one_neighbour() {
    // The L-hexagon and the square that completes it to [0,2]^2 share two edges and the reflex
    // vertex. Rays through every vertex, every edge midpoint and 2000 random points of the
    // shared edges, with either vertex order, near and far from the origin. Threshold: exactly
    // one of the two polygons is hit by every ray whose target lies inside the union (the
    // polygon module documents "exactly one").
    let l = [
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (0.0, 2.0),
    ];
    let sq = [(1.0, 1.0), (2.0, 1.0), (2.0, 2.0), (1.0, 2.0)];
    for offset in [DVec3::ZERO, FAR] {
        for reversed in [false, true] {
            let mut lv = l.to_vec();
            let mut sv = sq.to_vec();
            if reversed {
                lv.reverse();
                sv.reverse();
            }
            let mut w = World::new();
            w.spawn((poly(&lv, offset),));
            w.spawn((poly(&sv, offset),));
            let e = linked(w);
            let g = geometry(&e);
            // (2, 1) and (1, 2) lie on the union's outer boundary: at most one hit there.
            let mut targets: Vec<(f64, f64)> = vec![(1.0, 1.0), (1.5, 1.0), (1.0, 1.5)];
            let mut rng = Rng(25);
            for _ in 0..1000 {
                targets.push((rng.range(1.0, 2.0), 1.0));
                targets.push((1.0, rng.range(1.0, 2.0)));
            }
            // Interior points next to the reflex corner.
            for (x, y) in [(0.5, 1.0), (1.5, 0.5), (0.999, 1.001), (1.001, 0.999)] {
                targets.push((x, y));
            }
            let mut bad = 0;
            for (x, y) in [
                (2.0, 1.0),
                (1.0, 2.0),
                (0.0, 0.0),
                (2.0, 0.0),
                (0.0, 2.0),
                (2.0, 2.0),
                (0.0, 0.5),
                (0.5, 0.0),
                (2.0, 0.5),
                (0.5, 2.0),
            ] {
                let target = offset + DVec3::new(x, y, 0.0);
                let d = DVec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), -1.0);
                bad += usize::from(poly_hits(g, &Ray::new(target - d * 3.0, d)) > 1);
            }
            for (x, y) in &targets {
                let target = offset + DVec3::new(*x, *y, 0.0);
                let d = DVec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), -1.0);
                let n = poly_hits(g, &Ray::new(target - d * 3.0, d));
                bad += usize::from(n != 1);
            }
            assert_eq!(
                bad,
                0,
                "offset {offset}, reversed {reversed}: {bad}/{} rays hit 0 or 2 polygons",
                targets.len()
            );
        }
    }
}

#[test]
fn case_26_degenerate_polygons_are_rejected_or_have_a_unit_normal() {
    // Collinear points, fewer than 3 distinct vertices, a symmetric bow-tie: rejected at load.
    // Repeated consecutive vertices of an otherwise fine polygon: accepted with a finite unit
    // normal (Newell's method over the whole ring).
    let rejected: [&[(f64, f64, f64)]; 4] = [
        &[
            (0.0, 0.0, 0.0),
            (1.0, 1.0, 1.0),
            (2.0, 2.0, 2.0),
            (3.0, 3.0, 3.0),
        ],
        &[(0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)],
        &[(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)],
        &[
            (0.0, 0.0, 0.0),
            (1.0, 1.0, 0.0),
            (1.0, 0.0, 0.0),
            (0.0, 1.0, 0.0),
        ],
    ];
    let mk = |v: &[(f64, f64, f64)]| Polygon {
        vertices: v.iter().map(|&(x, y, z)| DVec3::new(x, y, z)).collect(),
    };
    for v in rejected {
        assert!(
            mk(v).validate().is_err(),
            "accepted degenerate polygon {v:?}"
        );
    }
    let repeated = mk(&[
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0),
        (0.0, 0.0, 0.0),
        (1.0, 0.0, 0.0),
        (1.0, 1.0, 0.0),
        (1.0, 1.0, 0.0),
        (0.0, 1.0, 0.0),
    ]);
    repeated.validate().expect("repeated vertices are fine");
    let mut w = World::new();
    w.spawn((repeated,));
    let e = linked(w);
    let g = geometry(&e);
    let ray = Ray::new(DVec3::new(0.5, 0.5, 1.0), -DVec3::Z);
    let h = g.closest(&ray, f64::INFINITY).expect("hit");
    let n = g.surface(&ray, &h).n;
    assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-12 && n.z.abs() > 0.999_999);
}
