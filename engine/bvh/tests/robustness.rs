//! Robustness and correctness tests (robustness.md cases 9-14, 27-34).
#![allow(
    clippy::excessive_precision,
    clippy::neg_cmp_op_on_partial_ord,
    reason = "pbrt test constants are copied verbatim; NaN-safe negated tests"
)]

use glam::{DVec3, Vec3};
use rayon::prelude::*;
use raystage_bvh::bench::subdivide_midpoint;
use raystage_bvh::{
    Aabb, Bvh, MAX_DEPTH, Ray, TraversalCounters, TriangleBvh, intersect_triangle, rayfile,
};

/// SplitMix64: small, seedable, good enough for test rays.
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn f32(&mut self) -> f32 {
        self.f64() as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }
    fn unit_dir(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(self.f64(), self.f64(), self.f64()) * 2.0 - 1.0;
            let l = v.length_squared();
            if l > 1e-6 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
    fn in_ball(&mut self, r: f64) -> DVec3 {
        loop {
            let v = DVec3::new(self.f64(), self.f64(), self.f64()) * 2.0 - 1.0;
            if v.length_squared() <= 1.0 {
                return v * r;
            }
        }
    }
}

fn icosphere(levels: u32, radius: f32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut v: Vec<Vec3> = [
        [-1., t, 0.],
        [1., t, 0.],
        [-1., -t, 0.],
        [1., -t, 0.],
        [0., -1., t],
        [0., 1., t],
        [0., -1., -t],
        [0., 1., -t],
        [t, 0., -1.],
        [t, 0., 1.],
        [-t, 0., -1.],
        [-t, 0., 1.],
    ]
    .map(Vec3::from_array)
    .to_vec();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        f = subdivide_midpoint(&mut v, &f);
    }
    for p in &mut v {
        *p = p.normalize() * radius;
    }
    (v, f)
}

/// Unit cube [-1, 1]^3, 12 triangles, subdivided `levels` times (flat faces).
fn cube(levels: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut v: Vec<Vec3> = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 != 0 { 1. } else { -1. },
                if i & 2 != 0 { 1. } else { -1. },
                if i & 4 != 0 { 1. } else { -1. },
            )
        })
        .collect();
    let quads = [
        [0, 1, 3, 2],
        [4, 6, 7, 5],
        [0, 4, 5, 1],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 5, 7, 3],
    ];
    let mut f: Vec<[u32; 3]> = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    for _ in 0..levels {
        f = subdivide_midpoint(&mut v, &f);
    }
    (v, f)
}

/// Rays from random points within `inner` of the centre (in f64, then rounded),
/// random directions; returns the number that escape. `mode` 0: mesh at the
/// origin; 1: vertex data translated by `offset`; 2: the ray is built in the
/// translated world (f32) and transformed back into the untranslated mesh's space.
fn escapes(v: &[Vec3], f: &[[u32; 3]], inner: f64, n: usize, seed: u64, mode: u32) -> usize {
    let offset = DVec3::new(148376.0, 1234.0, -223423.0);
    let verts: Vec<Vec3> = if mode == 1 {
        v.iter()
            .map(|p| (p.as_dvec3() + offset).as_vec3())
            .collect()
    } else {
        v.to_vec()
    };
    let bvh = TriangleBvh::build(&verts, f).unwrap();
    (0..n / 1000)
        .into_par_iter()
        .map(|chunk| {
            let mut rng = Rng(seed ^ (chunk as u64).wrapping_mul(0x1234_5678_9ABC_DEF1));
            let mut missed = 0;
            for _ in 0..1000 {
                let p = rng.in_ball(inner);
                let d = rng.unit_dir().as_vec3();
                let o = match mode {
                    0 => p.as_vec3(),
                    1 => (p + offset).as_vec3(),
                    _ => (p + offset).as_vec3() - offset.as_vec3(),
                };
                if bvh.intersect(&Ray::new(o, d), f32::INFINITY).is_none() {
                    missed += 1;
                }
            }
            missed
        })
        .sum()
}

#[test]
fn closed_icosphere_seen_from_inside_is_watertight() {
    let (v, f) = icosphere(5, 2.0); // 20480 triangles
    for mode in 0..3 {
        assert_eq!(
            escapes(&v, &f, 1.0, 1_000_000, 11 + mode as u64, mode),
            0,
            "mode {mode}"
        );
    }
}

#[test]
fn closed_subdivided_cube_seen_from_inside_is_watertight() {
    let (v, f) = cube(4); // 3072 triangles on flat faces: zero-thickness boxes
    for mode in 0..3 {
        assert_eq!(
            escapes(&v, &f, 0.99, 1_000_000, 21 + mode as u64, mode),
            0,
            "mode {mode}"
        );
    }
}

fn brute_force(v: &[Vec3], f: &[[u32; 3]], r: &Ray, t_max: f32) -> Option<(u32, f32)> {
    let mut best: Option<(u32, f32)> = None;
    for (i, t) in f.iter().enumerate() {
        let lim = best.map_or(t_max, |b| b.1);
        if let Some((th, _, _)) =
            intersect_triangle(r, v[t[0] as usize], v[t[1] as usize], v[t[2] as usize], lim)
        {
            best = Some((i as u32, th));
        }
    }
    best
}

#[test]
fn agrees_with_brute_force_on_random_rays() {
    let mut rng = Rng(7);
    // A soup of random triangles of very different sizes, plus long thin ones.
    let mut v = Vec::new();
    let mut f = Vec::new();
    for i in 0..3000u32 {
        let c = Vec3::new(
            rng.range(-10., 10.),
            rng.range(-10., 10.),
            rng.range(-10., 10.),
        );
        let s = if i % 10 == 0 {
            8.0
        } else {
            rng.range(0.01, 1.5)
        };
        for _ in 0..3 {
            v.push(c + s * Vec3::new(rng.range(-1., 1.), rng.range(-1., 1.), rng.range(-1., 1.)));
        }
        f.push([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    let bvh = TriangleBvh::build(&v, &f).unwrap();
    assert_eq!(bvh.triangle_count(), f.len());
    let mut counters = TraversalCounters::default();
    let (mut hits, mut mismatched) = (0, 0);
    for k in 0..20_000 {
        let o = Vec3::new(
            rng.range(-15., 15.),
            rng.range(-15., 15.),
            rng.range(-15., 15.),
        );
        let d = Vec3::new(rng.range(-1., 1.), rng.range(-1., 1.), rng.range(-1., 1.))
            * if k % 2 == 0 { 1.0 } else { 37.0 };
        let t_max = if k % 3 == 0 { 5.0 } else { f32::INFINITY };
        let r = Ray::new(o, d);
        let got = bvh.intersect(&r, t_max);
        let want = brute_force(&v, &f, &r, t_max);
        assert_eq!(got.is_some(), want.is_some(), "ray {k}");
        assert_eq!(bvh.occluded(&r, t_max), want.is_some(), "ray {k}");
        assert_eq!(bvh.intersect_counted(&r, t_max, &mut counters), got);
        if let (Some(g), Some(w)) = (got, want) {
            hits += 1;
            // Same test on the same operands: t is bit-identical; the triangle may
            // differ only on an exact tie.
            assert_eq!(g.t, w.1, "ray {k}");
            mismatched += usize::from(g.prim != w.0);
            let tri = f[g.prim as usize];
            let p = (1.0 - g.b1 - g.b2) * v[tri[0] as usize]
                + g.b1 * v[tri[1] as usize]
                + g.b2 * v[tri[2] as usize];
            assert!(
                (p - r.at(g.t)).length() < 1e-3 * (1.0 + r.at(g.t).length()),
                "ray {k}"
            );
        }
    }
    assert!(hits > 5000, "{hits}");
    assert!(mismatched <= 2, "{mismatched}");
    assert!(counters.nodes_visited > 0 && counters.triangles_tested > 0);
}

/// A fan of 8 slightly non-planar triangles around `centre` (case 9/10).
fn fan(centre: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut v = vec![centre];
    for k in 0..8 {
        let a = k as f32 * std::f32::consts::TAU / 8.0;
        v.push(centre + Vec3::new(a.cos(), a.sin(), if k % 2 == 0 { 0.05 } else { -0.03 }));
    }
    let f = (0..8u32).map(|k| [0, 1 + k, 1 + (k + 1) % 8]).collect();
    (v, f)
}

#[test]
fn rays_through_shared_edges_and_vertices_always_hit() {
    for centre in [Vec3::ZERO, Vec3::new(148376.0, 1234.0, -223423.0)] {
        let (v, f) = fan(centre);
        let bvh = TriangleBvh::build(&v, &f).unwrap();
        let mut rng = Rng(3);
        for i in 0..20_000 {
            let e = 1 + (i % 8);
            // Target and direction in f64 from the stored (f32) vertices, then
            // rounded: at the far offset the ray only passes within rounding of
            // the edge, so stay off the fan's outer rim (s <= 0.95).
            let (a, b) = (v[0].as_dvec3(), v[e].as_dvec3());
            let target = if i % 5 == 0 {
                a
            } else {
                a + 0.95 * rng.f64() * (b - a)
            };
            let o = centre + Vec3::new(rng.range(-2., 2.), rng.range(-2., 2.), rng.range(1., 3.));
            let r = Ray::new(o, (target - o.as_dvec3()).as_vec3());
            assert!(
                bvh.intersect(&r, f32::INFINITY).is_some(),
                "centre {centre} ray {i}"
            );
            assert!(bvh.occluded(&r, f32::INFINITY));
        }
    }
}

#[test]
fn degenerate_inputs() {
    // Zero triangles.
    let bvh = TriangleBvh::build(&[], &[]).unwrap();
    let r = Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::NEG_Z);
    assert!(bvh.intersect(&r, f32::INFINITY).is_none());
    assert!(!bvh.occluded(&r, f32::INFINITY));
    assert!(bvh.bounds().is_empty());
    assert_eq!(bvh.stats().triangles, 0);
    // One triangle.
    let v = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let bvh = TriangleBvh::build(&v, &[[0, 1, 2]]).unwrap();
    let h = bvh.intersect(&r, f32::INFINITY).unwrap();
    assert_eq!((h.prim, h.t), (0, 1.0));
    assert!((h.b1 - 0.2).abs() < 1e-6 && (h.b2 - 0.2).abs() < 1e-6);
    assert!(bvh.intersect(&r, 0.5).is_none(), "t_max is respected");
    // Invalid triangles are skipped: collinear, a point, NaN, huge, bad index.
    let v = [
        Vec3::new(-1113.45459, -79.049614, -56.2431908),
        Vec3::new(-1113.45459, -87.0922699, -56.2431908),
        Vec3::new(-1113.45459, -79.2090149, -56.2431908),
        Vec3::new(f32::NAN, 0.0, 0.0),
        Vec3::X,
        Vec3::Y,
        Vec3::new(1e30, 0.0, 0.0),
    ];
    let f = [[0, 1, 2], [4, 4, 4], [3, 4, 5], [6, 4, 5], [0, 1, 99]];
    let bvh = TriangleBvh::build(&v, &f).unwrap();
    assert_eq!(bvh.stats().skipped_triangles, 5);
    let nan_ray = Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::NEG_Z);
    assert!(bvh.intersect(&nan_ray, f32::INFINITY).is_none());
    let bad = Ray::new(
        Vec3::new(-1081.47925, 99.9999542, 87.7701111),
        Vec3::new(-32.1072998, -183.355865, -144.607635),
    );
    assert!(intersect_triangle(&bad, v[0], v[1], v[2], 0.9999).is_none());
    assert!(intersect_triangle(&nan_ray, v[3], v[4], v[5], f32::INFINITY).is_none());
}

#[test]
fn a_million_copies_of_one_triangle() {
    let v = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let f = vec![[0u32, 1, 2]; 1_000_000];
    let bvh = TriangleBvh::build(&v, &f).unwrap();
    let s = bvh.stats();
    assert_eq!(s.triangles, 1_000_000);
    assert!(s.max_depth <= MAX_DEPTH as usize, "{s:?}");
    assert!(
        s.leaf_size_histogram.len() <= 9,
        "leaves of at most 8: {:?}",
        s.leaf_size_histogram
    );
    let r = Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::NEG_Z);
    let h = bvh.intersect(&r, f32::INFINITY).unwrap();
    assert_eq!(h.t, 1.0);
    assert!(h.prim < 1_000_000);
    assert!(bvh.occluded(&r, f32::INFINITY));
    assert!(
        bvh.intersect(
            &Ray::new(Vec3::new(0.7, 0.7, 1.0), Vec3::NEG_Z),
            f32::INFINITY
        )
        .is_none()
    );
}

#[test]
fn exponential_centroids_keep_depth_bounded() {
    // Case 34: centroids at 2^0 .. 2^126 peel off one triangle per SAH split.
    let mut v = Vec::new();
    let mut f = Vec::new();
    for k in 0..127 {
        let x = 2f32.powi(k).min(1.8e18);
        let s = (x * 0.25).max(0.25);
        let i = v.len() as u32;
        v.extend([
            Vec3::new(x, 0., 0.),
            Vec3::new(x + s, 0., 0.),
            Vec3::new(x, s, 0.),
        ]);
        f.push([i, i + 1, i + 2]);
    }
    let bvh = TriangleBvh::build(&v, &f).unwrap();
    let s = bvh.stats();
    assert!(s.max_depth + 2 <= MAX_DEPTH as usize, "{s:?}");
    let r = Ray::new(Vec3::new(1.1, 0.1, 1.0), Vec3::NEG_Z);
    assert_eq!(bvh.intersect(&r, f32::INFINITY).unwrap().prim, 0);
}

#[test]
fn invalid_rays_never_hit_or_panic() {
    let (v, f) = icosphere(2, 1.0);
    let bvh = TriangleBvh::build(&v, &f).unwrap();
    let top = Bvh::build(&[Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0))]);
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    let rays = [
        (Ray::new(Vec3::new(nan, 0.5, -1.0), Vec3::Z), inf),
        (Ray::new(Vec3::ZERO, Vec3::new(nan, 0.0, 1.0)), inf),
        (Ray::new(Vec3::ZERO, Vec3::Z), nan),
        (Ray::new(Vec3::ZERO, Vec3::ZERO), inf),
        (Ray::new(Vec3::new(inf, 0.0, 0.0), Vec3::Z), inf),
        (Ray::new(Vec3::ZERO, Vec3::new(0.0, inf, 0.0)), inf),
        (Ray::new(Vec3::ZERO, Vec3::Z), 0.0),
        (Ray::new(Vec3::ZERO, Vec3::Z), -1.0),
    ];
    for (r, t) in rays {
        assert!(bvh.intersect(&r, t).is_none(), "{r:?} {t}");
        assert!(!bvh.occluded(&r, t));
        assert!(top.traverse(&r, t, |_, _| Some(0.5)).is_none());
        assert!(!top.traverse_any(&r, t, |_, _| true));
    }
}

#[test]
fn slab_boundary_and_signed_zero_are_consistent() {
    // Case 27: box [0,1]^3, o = (x, 0.5, -1), d = (±0, 0, 1): a closed box.
    let top = Bvh::build(&[Aabb::new(Vec3::ZERO, Vec3::ONE)]);
    for (x, want) in [(0.0, true), (1.0, true), (0.5, true), (-1e-7, false)] {
        for dx in [0.0f32, -0.0] {
            let r = Ray::new(Vec3::new(x, 0.5, -1.0), Vec3::new(dx, 0.0, 1.0));
            assert_eq!(
                top.traverse_any(&r, f32::INFINITY, |_, _| true),
                want,
                "x {x} dx {dx}"
            );
        }
    }
    // Case 29: a flat box (z = 0) is hit at its centre.
    let flat = Bvh::build(&[Aabb::new(Vec3::new(0., 0., 0.), Vec3::new(1., 1., 0.))]);
    let r = Ray::new(Vec3::new(0.5, 0.5, 1.0), Vec3::NEG_Z);
    assert!(flat.traverse_any(&r, f32::INFINITY, |_, _| true));
}

#[test]
fn top_level_matches_brute_force() {
    // Spheres through the closure interface.
    let mut rng = Rng(5);
    let spheres: Vec<(Vec3, f32)> = (0..2000)
        .map(|_| {
            (
                Vec3::new(
                    rng.range(-50., 50.),
                    rng.range(-50., 50.),
                    rng.range(-50., 50.),
                ),
                rng.range(0.1, 3.0),
            )
        })
        .collect();
    let boxes: Vec<Aabb> = spheres
        .iter()
        .map(|(c, r)| Aabb::new(*c - *r, *c + *r))
        .collect();
    let mut with_plane = boxes.clone();
    with_plane.push(Aabb::new(Vec3::splat(-inf()), Vec3::splat(inf()))); // left out
    let bvh = Bvh::build(&with_plane);
    assert_eq!(bvh.len(), 2000);
    let hit_sphere = |i: u32, r: &Ray, t_max: f32| -> Option<f32> {
        let (c, rad) = spheres[i as usize];
        let oc = r.origin - c;
        let a = r.dir.length_squared();
        let b = oc.dot(r.dir);
        let disc = b * b - a * (oc.length_squared() - rad * rad);
        if !(disc >= 0.0) {
            return None;
        }
        let s = disc.sqrt();
        [(-b - s) / a, (-b + s) / a]
            .into_iter()
            .find(|&t| t > 0.0 && t <= t_max)
    };
    for _ in 0..5000 {
        let o = Vec3::new(
            rng.range(-80., 80.),
            rng.range(-80., 80.),
            rng.range(-80., 80.),
        );
        let r = Ray::new(
            o,
            Vec3::new(rng.range(-1., 1.), rng.range(-1., 1.), rng.range(-1., 1.)),
        );
        let got = bvh.traverse(&r, f32::INFINITY, |i, t| hit_sphere(i, &r, t));
        let mut want: Option<(u32, f32)> = None;
        for i in 0..spheres.len() as u32 {
            if let Some(t) = hit_sphere(i, &r, want.map_or(f32::INFINITY, |w| w.1)) {
                want = Some((i, t));
            }
        }
        assert_eq!(got.map(|g| g.1), want.map(|w| w.1));
        assert_eq!(
            bvh.traverse_any(&r, f32::INFINITY, |i, t| hit_sphere(i, &r, t).is_some()),
            want.is_some()
        );
    }
}

fn inf() -> f32 {
    f32::INFINITY
}

#[test]
fn ray_and_hit_files_round_trip() {
    let rays = vec![
        Ray::new(Vec3::new(1., 2., 3.), Vec3::new(0., 0., -1.)),
        Ray::new(Vec3::ZERO, Vec3::X),
    ];
    let mut buf = Vec::new();
    rayfile::write_rays_to(&mut buf, &rays).unwrap();
    assert_eq!(&buf[..4], b"RAYS");
    assert_eq!(buf.len(), 16 + 24 * 2);
    assert_eq!(rayfile::read_rays_from(&buf[..]).unwrap(), rays);
    let hits = vec![
        rayfile::HitRecord { prim: 7, t: 1.5 },
        rayfile::HitRecord::MISS,
    ];
    let mut buf = Vec::new();
    rayfile::write_hits_to(&mut buf, &hits).unwrap();
    assert_eq!(buf.len(), 16 + 8 * 2);
    assert_eq!(rayfile::read_hits_from(&buf[..]).unwrap(), hits);
    assert!(rayfile::read_hits_from(&buf[..20]).is_err(), "truncated");
    assert!(rayfile::read_rays_from(&buf[..]).is_err(), "wrong magic");
    let c = rayfile::compare_hits(&hits, &hits);
    assert_eq!(
        (c.hit_miss_agree, c.same_triangle, c.max_rel_t_diff),
        (1.0, 1.0, 0.0)
    );
}
