use super::*;
use proptest::prelude::*;
use raystage_core::float::offset_ray_origin;

fn tri(v0: DVec3, v1: DVec3, v2: DVec3) -> TriangleShape {
    TriangleShape::try_new(&Triangle {
        vertices: [v0, v1, v2],
        uvs: None,
    })
    .unwrap()
}

fn unit() -> TriangleShape {
    tri(DVec3::ZERO, DVec3::X, DVec3::Y)
}

#[test]
fn hits_inside_and_misses_outside() {
    let t = unit();
    let h = t.intersect(&Ray::new(DVec3::new(0.25, 0.25, 2.0), -DVec3::Z * 2.0), 1e9);
    let h = h.unwrap();
    assert!((h.t - 1.0).abs() < 1e-12, "t in units of the direction");
    // Barycentrics: the point (0.25, 0.25) = 0.5 v0 + 0.25 v1 + 0.25 v2.
    assert!((h.param - DVec2::new(0.5, 0.25)).length() < 1e-12);
    assert!(
        t.intersect(&Ray::new(DVec3::new(0.6, 0.6, 2.0), -DVec3::Z), 1e9)
            .is_none()
    );
    // From behind: two-sided.
    assert!(
        t.intersect(&Ray::new(DVec3::new(0.2, 0.2, -2.0), DVec3::Z), 1e9)
            .is_some()
    );
    // Behind the origin, and beyond t_max.
    assert!(
        t.intersect(&Ray::new(DVec3::new(0.2, 0.2, 2.0), DVec3::Z), 1e9)
            .is_none()
    );
    assert!(
        t.intersect(&Ray::new(DVec3::new(0.2, 0.2, 2.0), -DVec3::Z), 2.0)
            .is_none()
    );
}

#[test]
fn legacy_normal_is_not_flipped() {
    // (v0 - v1) x (v0 - v2) = (-X) x (-Y) = +Z.
    assert_eq!(unit().normal(), DVec3::Z);
    let flipped = tri(DVec3::ZERO, DVec3::Y, DVec3::X);
    assert_eq!(flipped.normal(), -DVec3::Z);
    let h = flipped
        .intersect(&Ray::new(DVec3::new(0.2, 0.2, 1.0), -DVec3::Z), 9.0)
        .unwrap();
    let s = flipped.surface(&Ray::new(DVec3::new(0.2, 0.2, 1.0), -DVec3::Z), &h);
    assert_eq!(s.n, -DVec3::Z);
}

#[test]
fn nan_zero_and_parallel_rays_miss() {
    let t = unit();
    assert!(t.intersect(&Ray::new(DVec3::NAN, DVec3::Z), 1e9).is_none());
    assert!(
        t.intersect(&Ray::new(DVec3::new(0.2, 0.2, 1.0), DVec3::NAN), 1e9)
            .is_none()
    );
    assert!(
        t.intersect(&Ray::new(DVec3::new(0.2, 0.2, 1.0), DVec3::ZERO), 1e9)
            .is_none()
    );
    assert!(
        t.intersect(&Ray::new(DVec3::new(-1.0, 0.2, 0.0), DVec3::X), 1e9)
            .is_none()
    );
    assert!(
        t.intersect(&Ray::new(DVec3::new(0.2, 0.2, 1.0), -DVec3::Z), f64::NAN)
            .is_none()
    );
}

#[test]
fn validation_rejects_degenerate_and_bad_input() {
    let v = |vertices| {
        Triangle {
            vertices,
            uvs: None,
        }
        .validate()
        .map_err(|e| e.message)
    };
    let err = v([DVec3::ZERO, DVec3::X, DVec3::X * 2.0]).unwrap_err();
    assert!(err.contains("zero area"), "{err}");
    assert!(
        v([DVec3::ZERO, DVec3::ZERO, DVec3::Y])
            .unwrap_err()
            .contains("zero area")
    );
    assert!(v([DVec3::ZERO, DVec3::X, DVec3::splat(f64::NAN)]).is_err());
    assert!(v([DVec3::ZERO, DVec3::X, DVec3::splat(1e19)]).is_err());
    assert!(v([DVec3::ZERO, DVec3::X, DVec3::Y]).is_ok());
    let bad_uv = Triangle {
        vertices: [DVec3::ZERO, DVec3::X, DVec3::Y],
        uvs: Some([DVec2::ZERO, DVec2::ONE, DVec2::NAN]),
    };
    assert_eq!(bad_uv.validate().unwrap_err().field, Some("uvs"));
    let flat = Triangle {
        vertices: [DVec3::ZERO, DVec3::X, DVec3::X],
        ..bad_uv
    };
    // The vertices are checked first: a degenerate triangle blames them, not its uvs.
    assert_eq!(flat.validate().unwrap_err().field, Some("vertices"));
}

#[test]
fn barycentric_uvs_at_the_corners() {
    let uvs = [
        DVec2::new(0.1, 0.2),
        DVec2::new(0.9, 0.3),
        DVec2::new(0.5, 0.8),
    ];
    let vertices = [
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(3.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 2.0),
    ];
    let t = TriangleShape::try_new(&Triangle {
        vertices,
        uvs: Some(uvs),
    })
    .unwrap();
    for (i, v) in vertices.iter().enumerate() {
        // Aim a hair inside the corner, towards the centroid.
        let c = (vertices[0] + vertices[1] + vertices[2]) / 3.0;
        let target = *v + (c - *v) * 1e-9;
        let origin = target - DVec3::Y * 3.0;
        let ray = Ray::new(origin, target - origin);
        let h = t.intersect(&ray, f64::INFINITY).unwrap();
        let s = t.surface(&ray, &h);
        assert_eq!(s.uv_kind, UvKind::Barycentric);
        assert!((s.uv - uvs[i]).length() < 1e-8, "corner {i}: {}", s.uv);
        assert!((s.p - target).length() < 1e-12);
    }
    let plain = unit();
    let ray = Ray::new(DVec3::new(0.2, 0.2, 1.0), -DVec3::Z);
    let s = plain.surface(&ray, &plain.intersect(&ray, 9.0).unwrap());
    assert_eq!(s.uv_kind, UvKind::None);
}

#[test]
fn ron_lists_round_trip() {
    let t: Triangle = ron::from_str(
        "(vertices: [(0, 0, 0), (1, 0, 0), (0, 1, 0)], uvs: Some([(0, 1), (1, 1), (0, 0)]))",
    )
    .unwrap();
    assert_eq!(t.vertices[1], DVec3::X);
    assert_eq!(t.uvs.unwrap()[2], DVec2::ZERO);
    assert_eq!(
        ron::from_str::<Triangle>(&ron::to_string(&t).unwrap()).unwrap(),
        t
    );
    let plain: Triangle = ron::from_str("(vertices: [(0, 0, 0), (1, 0, 0), (0, 1, 0)])").unwrap();
    assert_eq!(plain.uvs, None);
    assert!(!ron::to_string(&plain).unwrap().contains("uvs"));
    let e = ron::from_str::<Triangle>("(vertices: [(0, 0, 0), (1, 0, 0)])").unwrap_err();
    assert!(e.to_string().contains("expected 3 entries, got 2"), "{e}");
}

#[test]
fn bounds_cover_the_vertices() {
    let b = tri(
        DVec3::new(-1.0, 2.0, 0.0),
        DVec3::new(3.0, -1.0, 1.0),
        DVec3::Z * 5.0,
    )
    .bounds()
    .unwrap();
    assert_eq!(b.min, DVec3::new(-1.0, -1.0, 0.0));
    assert_eq!(b.max, DVec3::new(3.0, 2.0, 5.0));
}

/// Tiny deterministic generator (no dev-dependency needed for a plain loop).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn shared_edge_rays(offset: DVec3, scale: f64, nonplanar: f64) -> (usize, usize) {
    // Two triangles sharing the edge a-b, slightly non-planar.
    let a = offset + DVec3::new(-1.0, -0.7, 0.0) * scale;
    let b = offset + DVec3::new(0.9, 1.1, 0.0) * scale;
    let c = offset + DVec3::new(1.3, -1.2, nonplanar) * scale;
    let d = offset + DVec3::new(-1.1, 1.0, -nonplanar) * scale;
    let t1 = tri(a, b, c);
    let t2 = tri(b, a, d);
    let mut rng = Lcg(0x5eed ^ scale.to_bits());
    let (mut zero, mut two) = (0, 0);
    for _ in 0..100_000 {
        let s = rng.next();
        let target = a + (b - a) * s;
        let dir = DVec3::new(rng.next() - 0.5, rng.next() - 0.5, -1.0);
        let origin = target - dir * (3.0 * scale);
        let ray = Ray::new(origin, target - origin);
        let n = usize::from(t1.intersect(&ray, f64::INFINITY).is_some())
            + usize::from(t2.intersect(&ray, f64::INFINITY).is_some());
        zero += usize::from(n == 0);
        two += usize::from(n == 2);
    }
    (zero, two)
}

#[test]
fn shared_edge_is_watertight() {
    for (offset, scale) in [
        (DVec3::ZERO, 1.0),
        (DVec3::new(148_376.0, 1234.0, -223_423.0), 1.0),
        (DVec3::new(1e5, -1e5, 1e5), 1e-3),
        (DVec3::ZERO, 1e5),
    ] {
        let (zero, two) = shared_edge_rays(offset, scale, 0.05);
        assert_eq!(
            zero, 0,
            "rays through the shared edge missed both (offset {offset}, scale {scale})"
        );
        // Double hits happen only for rays that lie exactly on the edge's line after
        // rounding: rare.
        assert!(two < 1000, "{two} double hits");
    }
}

#[test]
fn shared_vertex_fan_is_watertight() {
    // A fan of 8 slightly non-planar triangles around the centre vertex.
    let c = DVec3::new(0.3, -0.2, 0.0);
    let ring: Vec<DVec3> = (0..8)
        .map(|i| {
            let a = f64::from(i) * std::f64::consts::TAU / 8.0;
            c + DVec3::new(a.cos(), a.sin(), if i % 2 == 0 { 0.05 } else { -0.05 })
        })
        .collect();
    let fan: Vec<TriangleShape> = (0..8).map(|i| tri(c, ring[i], ring[(i + 1) % 8])).collect();
    let mut rng = Lcg(7);
    for _ in 0..20_000 {
        let dir = DVec3::new(rng.next() - 0.5, rng.next() - 0.5, -1.0);
        let ray = Ray::new(c - dir * 3.0, dir);
        assert!(
            fan.iter()
                .any(|t| t.intersect(&ray, f64::INFINITY).is_some())
        );
    }
}

#[test]
fn grazing_and_tiny_triangles() {
    // Scale-invariance sweep (case 15): legs from 1e-6 to 1e6.
    for e in -6..=6 {
        let s = 10f64.powi(e);
        let t = tri(DVec3::ZERO, DVec3::X * s, DVec3::Y * s);
        let ray = Ray::new(DVec3::new(0.25 * s, 0.25 * s, s), -DVec3::Z);
        assert!(t.intersect(&ray, f64::INFINITY).is_some(), "scale {s}");
    }
    // Huge coordinates: finite hit or none, never NaN.
    let t = tri(
        DVec3::splat(1e17),
        DVec3::new(-1e17, 1e17, 1e17),
        DVec3::new(1e17, -1e17, 0.0),
    );
    if let Some(h) = t.intersect(&Ray::new(DVec3::ZERO, DVec3::splat(1.0)), f64::INFINITY) {
        assert!(h.t.is_finite() && h.param.is_finite());
    }
}

proptest! {
    #[test]
    fn aimed_rays_hit_and_spawned_rays_do_not_rehit(
        scale_exp in -3.0f64..5.0, far in 0.0f64..1e5,
        p in prop::array::uniform9(-1.0f64..1.0),
        b0 in 0.01f64..0.98, b1f in 0.01f64..0.99,
        od in prop::array::uniform3(-1.0f64..1.0),
    ) {
        let s = 10f64.powf(scale_exp);
        let base = DVec3::new(far, -far * 0.7, far * 0.3);
        let v = |i: usize| base + DVec3::new(p[3 * i], p[3 * i + 1], p[3 * i + 2]) * s;
        let triangle = Triangle { vertices: [v(0), v(1), v(2)], uvs: None };
        let Ok(t) = TriangleShape::try_new(&triangle) else { return Ok(()) };
        // Skip slivers: their normal is not meaningful for the aimed ray below.
        let area = (v(1) - v(0)).cross(v(2) - v(0)).length();
        prop_assume!(area > 1e-3 * s * s);
        let b1 = (1.0 - b0) * b1f;
        let (target, _) = t.point(b0, b1);
        let mut off = DVec3::from(od);
        if off.dot(t.normal()).abs() < 0.2 {
            off += t.normal();
        }
        let origin = target + off * (2.0 * s);
        let ray = Ray::new(origin, target - origin);
        let h = t.intersect(&ray, f64::INFINITY);
        prop_assert!(h.is_some(), "aimed ray missed");
        let sh = t.surface(&ray, &h.unwrap());
        prop_assert!((sh.p - target).length() <= 1e-9 * (s + far));
        let d = ray.dir;
        let refl = d - 2.0 * d.dot(sh.n) * sh.n;
        let o = offset_ray_origin(sh.p, sh.p_error, sh.n, refl);
        prop_assert!(t.intersect(&Ray::new(o, refl), f64::INFINITY).is_none(), "re-hit");
        let o = offset_ray_origin(sh.p, sh.p_error, sh.n, d);
        prop_assert!(t.intersect(&Ray::new(o, d), f64::INFINITY).is_none(), "re-hit through");
    }
}
