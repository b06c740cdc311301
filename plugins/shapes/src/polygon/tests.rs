use super::*;
use proptest::prelude::*;
use raystage_core::float::offset_ray_origin;

fn poly(v: &[(f64, f64, f64)]) -> PolygonShape {
    let vertices = v.iter().map(|&(x, y, z)| DVec3::new(x, y, z)).collect();
    PolygonShape::try_new(&Polygon { vertices }).unwrap()
}

fn flat(v: &[(f64, f64)]) -> PolygonShape {
    poly(&v.iter().map(|&(x, y)| (x, y, 0.0)).collect::<Vec<_>>())
}

/// L-shaped hexagon; the reflex vertex is (1, 1).
fn l_shape() -> PolygonShape {
    flat(&[
        (0.0, 0.0),
        (2.0, 0.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (0.0, 2.0),
    ])
}

/// A slightly slanted ray from above through (x, y, 0).
fn down_at(x: f64, y: f64) -> Ray {
    let d = DVec3::new(0.1, -0.05, -1.0) * 1.5;
    Ray::new(DVec3::new(x, y, 0.0) - d * 2.0, d)
}

fn hits(p: &PolygonShape, ray: &Ray) -> bool {
    p.intersect(ray, f64::INFINITY).is_some()
}

/// A ray from above through the point (x, y, 0) of the z = 0 plane.
fn through(x: f64, y: f64, dir: DVec3) -> Ray {
    let target = DVec3::new(x, y, 0.0);
    Ray::new(target - dir * 3.0, dir)
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn dir(&mut self) -> DVec3 {
        DVec3::new(self.next() - 0.5, self.next() - 0.5, -1.0)
    }
}

#[test]
fn concave_polygon_hits_inside_and_misses_the_notch() {
    let l = l_shape();
    let h = l
        .intersect(&Ray::new(DVec3::new(0.5, 0.5, 2.0), -DVec3::Z * 2.0), 1e9)
        .unwrap();
    assert!((h.t - 1.0).abs() < 1e-12, "t in units of the direction");
    assert!(hits(&l, &down_at(1.5, 0.5)));
    assert!(hits(&l, &down_at(0.5, 1.5)));
    assert!(!hits(&l, &down_at(1.5, 1.5)), "the notch is empty");
    assert!(!hits(&l, &down_at(3.0, 0.5)));
    // Two-sided, and nothing behind the origin or beyond t_max.
    assert!(hits(&l, &Ray::new(DVec3::new(0.5, 0.5, -1.0), DVec3::Z)));
    assert!(!hits(&l, &Ray::new(DVec3::new(0.5, 0.5, 1.0), DVec3::Z)));
    assert!(
        l.intersect(&Ray::new(DVec3::new(0.5, 0.5, 1.0), -DVec3::Z), 0.5)
            .is_none()
    );
}

#[test]
fn nan_zero_and_parallel_rays_miss() {
    let l = l_shape();
    assert!(!hits(&l, &Ray::new(DVec3::NAN, DVec3::Z)));
    assert!(!hits(&l, &Ray::new(DVec3::new(0.5, 0.5, 1.0), DVec3::ZERO)));
    assert!(!hits(&l, &Ray::new(DVec3::new(0.5, 0.5, 1.0), DVec3::NAN)));
    assert!(
        !hits(&l, &Ray::new(DVec3::new(-1.0, 0.5, 0.0), DVec3::X)),
        "in the plane"
    );
    assert!(
        !hits(&l, &Ray::new(DVec3::new(-1.0, 0.5, 1.0), DVec3::X)),
        "parallel above"
    );
}

#[test]
fn legacy_normal_follows_the_first_non_collinear_triple() {
    // Counter-clockwise from above: (a - b) x (a - c) points up (as for triangles).
    let ccw = flat(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
    assert_eq!(ccw.normal(), DVec3::Z);
    let cw = flat(&[(0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (1.0, 0.0)]);
    assert_eq!(cw.normal(), -DVec3::Z);
    // First three collinear: the triple skips to the next vertex.
    let mid = flat(&[(0.0, 0.0), (0.5, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
    assert_eq!(mid.normal(), DVec3::Z);
    // Concave, first triple at the reflex vertex: the legacy rule flips the normal.
    // (Counter-clockwise L starting so that the first turn is at the reflex vertex.)
    let reflex = flat(&[
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 2.0),
        (0.0, 2.0),
        (0.0, 0.0),
        (2.0, 0.0),
    ]);
    assert_eq!(reflex.normal(), -DVec3::Z);
    // The triangle of the same three vertices has the same normal.
    let t = crate::triangle::TriangleShape::try_new(&crate::Triangle {
        vertices: [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0)],
        uvs: None,
    })
    .unwrap();
    assert_eq!(t.normal(), ccw.normal());
}

#[test]
fn validation() {
    let v = |pts: &[(f64, f64, f64)]| {
        Polygon {
            vertices: pts.iter().map(|&(x, y, z)| DVec3::new(x, y, z)).collect(),
        }
        .validate()
        .map_err(|e| e.message)
    };
    assert!(
        v(&[(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)])
            .unwrap_err()
            .contains("3 or more")
    );
    let e = v(&[
        (0.0, 0.0, 0.0),
        (1.0, 0.0, 0.0),
        (2.0, 0.0, 0.0),
        (3.0, 0.0, 0.0),
    ]);
    assert!(e.unwrap_err().contains("zero area"));
    let e = v(&[(0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]);
    assert!(e.unwrap_err().contains("zero area"));
    // Symmetric bow-tie: the two lobes cancel.
    let e = v(&[
        (0.0, 0.0, 0.0),
        (1.0, 1.0, 0.0),
        (1.0, 0.0, 0.0),
        (0.0, 1.0, 0.0),
    ]);
    assert!(e.unwrap_err().contains("zero area"));
    let e = v(&[
        (0.0, 0.0, 0.0),
        (1.0, 0.0, 0.0),
        (1.0, 1.0, 0.1),
        (0.0, 1.0, 0.0),
    ]);
    assert!(e.unwrap_err().contains("not planar"));
    assert!(
        v(&[
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 0.0),
            (1.0, 1.0, 1e-9),
            (0.0, 1.0, 0.0)
        ])
        .is_ok()
    );
    assert!(v(&[(0.0, 0.0, 0.0), (1.0, 0.0, f64::NAN), (0.0, 1.0, 0.0)]).is_err());
    assert!(v(&[(0.0, 0.0, 0.0), (1.0, 0.0, 1e19), (0.0, 1.0, 0.0)]).is_err());
    // Repeated consecutive vertices are harmless.
    assert!(
        v(&[
            (0.0, 0.0, 0.0),
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 0.0),
            (0.0, 1.0, 0.0)
        ])
        .is_ok()
    );
}

#[test]
fn fan_diagonals_hit_exactly_once() {
    // A convex hexagon, the L and a 5-pointed star, each with every fan diagonal from a
    // vertex that sees the whole polygon (vertex 0; the star's centre-facing fan is from a
    // point vertex, so use its inner ring instead).
    let hex: Vec<(f64, f64)> = (0..6)
        .map(|i| {
            let a = f64::from(i) * std::f64::consts::TAU / 6.0;
            (a.cos() * 1.3, a.sin())
        })
        .collect();
    let shapes = [
        (flat(&hex), hex.clone()),
        (
            l_shape(),
            vec![
                (0.0, 0.0),
                (2.0, 0.0),
                (2.0, 1.0),
                (1.0, 1.0),
                (1.0, 2.0),
                (0.0, 2.0),
            ],
        ),
    ];
    let mut rng = Lcg(3);
    for (p, v) in &shapes {
        for k in 2..v.len() - 1 {
            let (a, b) = (v[0], v[k]);
            for _ in 0..5000 {
                let s = 0.001 + 0.998 * rng.next();
                let (x, y) = (a.0 + (b.0 - a.0) * s, a.1 + (b.1 - a.1) * s);
                assert!(hits(p, &through(x, y, rng.dir())), "diagonal 0-{k} at {s}");
            }
        }
    }
    // Star: the inner pentagon's diagonals lie inside the star.
    let star = star(5, 1.0, 0.4);
    let inner: Vec<DVec3> = star.vertices.iter().skip(1).step_by(2).copied().collect();
    for k in 2..inner.len() - 1 {
        for _ in 0..5000 {
            let s = 0.001 + 0.998 * rng.next();
            let q = inner[0] + (inner[k] - inner[0]) * s;
            assert!(hits(&star, &through(q.x, q.y, rng.dir())));
        }
    }
}

fn star(points: u32, outer: f64, inner: f64) -> PolygonShape {
    let v: Vec<(f64, f64)> = (0..2 * points)
        .map(|i| {
            let a = f64::from(i) * std::f64::consts::PI / f64::from(points);
            let r = if i % 2 == 0 { outer } else { inner };
            (a.cos() * r, a.sin() * r)
        })
        .collect();
    flat(&v)
}

#[test]
fn star_points_and_notches() {
    let s = star(5, 1.0, 0.4);
    assert!(hits(&s, &down_at(0.0, 0.0)));
    assert!(hits(&s, &down_at(0.9, 0.0)), "a point of the star");
    let notch = DVec2::from_angle(std::f64::consts::PI / 5.0) * 0.7;
    assert!(!hits(&s, &down_at(notch.x, notch.y)), "between two points");
}

#[test]
fn shared_edges_and_vertices_hit_exactly_one() {
    // A 2 x 2 grid of unit squares, windings mixed, plus a folded neighbour on top.
    let sq = |x0: f64, y0: f64, ccw: bool| {
        let mut v = vec![
            (x0, y0),
            (x0 + 1.0, y0),
            (x0 + 1.0, y0 + 1.0),
            (x0, y0 + 1.0),
        ];
        if !ccw {
            v.reverse();
        }
        flat(&v)
    };
    let grid = [
        sq(0.0, 0.0, true),
        sq(1.0, 0.0, false),
        sq(0.0, 1.0, false),
        sq(1.0, 1.0, true),
    ];
    let mut rng = Lcg(11);
    let count = |ps: &[PolygonShape], r: &Ray| ps.iter().filter(|p| hits(p, r)).count();
    for _ in 0..20_000 {
        let d = rng.dir();
        let s = 2.0 * rng.next();
        // On the interior shared lines x = 1 and y = 1, and through the centre vertex.
        assert_eq!(count(&grid, &through(1.0, s, d)), 1, "x = 1 at y = {s}");
        assert_eq!(count(&grid, &through(s, 1.0, d)), 1, "y = 1 at x = {s}");
        assert_eq!(count(&grid, &through(1.0, 1.0, d)), 1, "centre vertex");
    }
    // Folded: two faces of a roof sharing the ridge y = 0.5, z = 0.5.
    let roof = [
        poly(&[
            (0.0, 0.0, 0.0),
            (2.0, 0.0, 0.0),
            (2.0, 0.5, 0.5),
            (0.0, 0.5, 0.5),
        ]),
        poly(&[
            (0.0, 0.5, 0.5),
            (2.0, 0.5, 0.5),
            (2.0, 1.0, 0.0),
            (0.0, 1.0, 0.0),
        ]),
    ];
    for _ in 0..20_000 {
        let target = DVec3::new(0.01 + 1.98 * rng.next(), 0.5, 0.5);
        let d = rng.dir();
        let ray = Ray::new(target - d * 3.0, d);
        assert_eq!(count(&roof, &ray), 1, "ridge at {target}");
    }
}

#[test]
fn result_is_independent_of_vertex_order() {
    let l = l_shape();
    let mut v = l.vertices.to_vec();
    v.reverse();
    v.rotate_left(2);
    let r = PolygonShape::try_new(&Polygon { vertices: v }).unwrap();
    let mut rng = Lcg(5);
    for _ in 0..10_000 {
        // Points on the grid of the vertex coordinates hit edges and vertices exactly.
        let (x, y) = (
            (rng.next() * 6.0).floor() * 0.5 - 0.5,
            (rng.next() * 6.0).floor() * 0.5 - 0.5,
        );
        let ray = through(x, y, rng.dir());
        assert_eq!(hits(&l, &ray), hits(&r, &ray), "at ({x}, {y})");
    }
}

#[test]
fn planar_uvs_and_bounds() {
    let l = l_shape();
    let ray = Ray::new(DVec3::new(0.25, 1.5, 1.0), -DVec3::Z);
    let s = l.surface(&ray, &l.intersect(&ray, 9.0).unwrap());
    assert_eq!(s.uv_kind, raystage_core::UvKind::Planar);
    assert!((s.uv - DVec2::new(0.25, 1.5)).length() < 1e-12);
    let b = l.bounds().unwrap();
    assert_eq!((b.min, b.max), (DVec3::ZERO, DVec3::new(2.0, 2.0, 0.0)));
}

proptest! {
    #[test]
    fn aimed_rays_hit_and_spawned_rays_do_not_rehit(
        scale_exp in -3.0f64..5.0, far in 0.0f64..1e5,
        radii in prop::collection::vec(0.2f64..1.0, 3..12),
        nx in -1.0f64..1.0, ny in -1.0f64..1.0, nz in 0.05f64..1.0,
        wedge in 0usize..12, r1 in 0.01f64..0.99, r2 in 0.01f64..0.99,
        od in prop::array::uniform3(-1.0f64..1.0),
    ) {
        // A star-shaped (often concave) polygon around `c`, in a random plane.
        let s = 10f64.powf(scale_exp);
        let n = DVec3::new(nx, ny, nz).normalize();
        let (t1, t2) = n.any_orthonormal_pair();
        let c = DVec3::new(far, -far * 0.6, far * 0.3);
        let k = radii.len();
        let ring: Vec<DVec3> = radii
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let a = i as f64 * std::f64::consts::TAU / k as f64;
                c + (t1 * a.cos() + t2 * a.sin()) * (r * s)
            })
            .collect();
        let p = PolygonShape::try_new(&Polygon { vertices: ring.clone() }).unwrap();
        // A point inside the wedge (c, ring[i], ring[i + 1]) is inside the polygon.
        let i = wedge % k;
        let (u, v) = if r1 + r2 < 1.0 { (r1, r2) } else { (1.0 - r1, 1.0 - r2) };
        let target = c + (ring[i] - c) * u + (ring[(i + 1) % k] - c) * v;
        let mut off = DVec3::from(od);
        if off.dot(n).abs() < 0.2 {
            off += n;
        }
        let origin = target + off * (2.0 * s);
        let ray = Ray::new(origin, target - origin);
        let h = p.intersect(&ray, f64::INFINITY);
        prop_assert!(h.is_some(), "aimed ray missed");
        let sh = p.surface(&ray, &h.unwrap());
        let d = ray.dir;
        let refl = d - 2.0 * d.dot(sh.n) * sh.n;
        let o = offset_ray_origin(sh.p, sh.p_error, sh.n, refl);
        prop_assert!(p.intersect(&Ray::new(o, refl), f64::INFINITY).is_none(), "re-hit");
        let o = offset_ray_origin(sh.p, sh.p_error, sh.n, d);
        prop_assert!(p.intersect(&Ray::new(o, d), f64::INFINITY).is_none(), "re-hit through");
    }
}
