//! The shape contract every shape passes (`raystage-testing`), plus analytic cases of the
//! torus quartic: holes, equators, thin tori, far origins, grazing.

use proptest::prelude::*;
use raystage_core::float::offset_ray_origin;
use raystage_core::{DVec3, Ray, Shape, ShapeHit, SurfaceHit};
use raystage_testing::{ShapeContract, SurfacePoint};
use raystage_torus::Torus;

fn torus(center: DVec3, axis: DVec3, major: f64, minor: f64) -> Torus {
    Torus {
        center,
        axis,
        major,
        minor,
    }
}

fn at_origin(major: f64, minor: f64) -> Torus {
    torus(DVec3::ZERO, DVec3::Z, major, minor)
}

/// Exact signed distance of `p` to the torus (independent of the crate's code path).
fn signed_distance(t: &Torus, p: DVec3) -> f64 {
    let a = t.axis.normalize();
    let l = p - t.center;
    let z = l.dot(a);
    let rho = (l - a * z).length();
    (rho - t.major).hypot(z) - t.minor
}

/// The point and outward normal at ring angle `phi` and tube angle `theta`.
fn point(t: &Torus, phi: f64, theta: f64) -> (DVec3, DVec3) {
    let a = t.axis.normalize();
    let (e1, e2) = a.any_orthonormal_pair();
    let radial = e1 * phi.cos() + e2 * phi.sin();
    let n = radial * theta.cos() + a * theta.sin();
    (t.center + radial * t.major + n * t.minor, n)
}

fn hit(t: &Torus, o: DVec3, d: DVec3) -> Option<(ShapeHit, SurfaceHit)> {
    let ray = Ray::new(o, d);
    let h = t.intersect(&ray, f64::INFINITY)?;
    Some((h, t.surface(&ray, &h)))
}

#[test]
fn ray_along_the_axis_through_the_hole_misses() {
    let t = at_origin(2.0, 0.5);
    assert!(hit(&t, DVec3::new(0.0, 0.0, -10.0), DVec3::Z).is_none());
    assert!(hit(&t, DVec3::new(0.0, 0.0, 1e6), -DVec3::Z).is_none());
    // Tilted torus, axis ray from far away.
    let a = DVec3::new(1.0, -2.0, 0.5).normalize();
    let t = torus(DVec3::new(1e4, 3.0, -7.0), a, 1.0, 0.3);
    assert!(hit(&t, t.center - a * 1e5, a).is_none());
}

#[test]
fn ray_in_the_equatorial_plane_hits_at_major_minus_and_plus_minor() {
    for (big_r, r) in [(2.0, 0.5), (1.0, 1e-3), (1e5, 1e2), (1e-3, 0.9e-3)] {
        let t = at_origin(big_r, r);
        // From outside: the outer equator at x = -(R + r).
        let far = 10.0 * big_r;
        let (h, s) = hit(&t, DVec3::new(-far, 0.0, 0.0), DVec3::X).unwrap();
        let want = far - (big_r + r);
        assert!(
            (h.t - want).abs() <= 4e-16 * far,
            "R {big_r} r {r}: t {} want {want}",
            h.t
        );
        assert!((s.n + DVec3::X).length() < 1e-9);
        // From the centre (in the hole): the inner equator at R - r, normal towards the axis.
        let (h, s) = hit(&t, DVec3::ZERO, DVec3::X).unwrap();
        assert!(
            (h.t - (big_r - r)).abs() <= 4e-16 * big_r,
            "R {big_r} r {r}: t {} want {}",
            h.t,
            big_r - r
        );
        assert!((s.n + DVec3::X).length() < 1e-9, "inner normal {}", s.n);
        // Through the whole torus: four crossings; t_max just past each one exposes the next.
        let o = DVec3::new(-far, 0.0, 0.0);
        let crossings = [
            far - big_r - r,
            far - big_r + r,
            far + big_r - r,
            far + big_r + r,
        ];
        let mut from = o;
        let mut travelled = 0.0;
        for want in crossings {
            let ray = Ray::new(from, DVec3::X);
            let h = t.intersect(&ray, f64::INFINITY).expect("crossing");
            let s = t.surface(&ray, &h);
            assert!(
                (travelled + h.t - want).abs() <= 1e-15 * far + 1e-12 * r,
                "R {big_r} r {r}: crossing at {} want {want}",
                travelled + h.t
            );
            from = offset_ray_origin(s.p, s.p_error, s.n, DVec3::X);
            travelled = from.x + far;
        }
        let ray = Ray::new(from, DVec3::X);
        assert!(t.intersect(&ray, f64::INFINITY).is_none());
    }
}

#[test]
fn t_is_in_units_of_the_direction_and_respects_t_max() {
    let t = at_origin(2.0, 0.5);
    let (h, _) = hit(&t, DVec3::new(-10.0, 0.0, 0.0), DVec3::X * 4.0).unwrap();
    assert!((h.t - 7.5 / 4.0).abs() < 1e-15);
    let ray = Ray::new(DVec3::new(-10.0, 0.0, 0.0), DVec3::X);
    assert!(t.intersect(&ray, 7.5).is_none());
    assert!(t.intersect(&ray, 7.5 + 1e-12).is_some());
    assert!(!t.occluded(&ray, 7.0) && t.occluded(&ray, 8.0));
}

#[test]
fn invalid_rays_and_tori_miss() {
    let t = at_origin(2.0, 0.5);
    let o = DVec3::new(-10.0, 0.0, 0.0);
    assert!(hit(&t, DVec3::NAN, DVec3::X).is_none());
    assert!(hit(&t, o, DVec3::ZERO).is_none());
    assert!(hit(&t, o, DVec3::new(f64::NAN, 0.0, 0.0)).is_none());
    assert!(t.intersect(&Ray::new(o, DVec3::X), f64::NAN).is_none());
    for bad in [
        at_origin(1.0, 1.0),
        at_origin(1.0, 0.0),
        at_origin(f64::NAN, 0.1),
    ] {
        assert!(hit(&bad, o, DVec3::X).is_none());
    }
    assert!(hit(&torus(DVec3::ZERO, DVec3::ZERO, 2.0, 0.5), o, DVec3::X).is_none());
}

#[test]
fn inside_the_tube_the_ray_exits_at_the_minor_radius() {
    let t = at_origin(2.0, 0.5);
    for d in [DVec3::X, DVec3::Z, -DVec3::Z, -DVec3::X] {
        let (h, s) = hit(&t, DVec3::new(2.0, 0.0, 0.0), d).unwrap();
        assert!((h.t - 0.5).abs() < 1e-15, "{d}: {}", h.t);
        assert!((s.n - d).length() < 1e-12, "outward normal from inside");
    }
}

#[test]
fn thin_torus_minor_over_major_1e_minus_3() {
    let t = at_origin(1.0, 1e-3);
    // Straight down through the tube's centre line: hits the top at z = r.
    let (h, s) = hit(&t, DVec3::new(1.0, 0.0, 5.0), -DVec3::Z).unwrap();
    assert!((h.t - (5.0 - 1e-3)).abs() < 1e-15, "t {}", h.t);
    assert!((s.n - DVec3::Z).length() < 1e-12);
    // Just inside and just outside the tube's silhouette (0.1% of r either side).
    assert!(hit(&t, DVec3::new(1.0 + 0.999e-3, 0.0, 5.0), -DVec3::Z).is_some());
    assert!(hit(&t, DVec3::new(1.0 + 1.001e-3, 0.0, 5.0), -DVec3::Z).is_none());
    assert!(hit(&t, DVec3::new(1.0 - 1.001e-3, 0.0, 5.0), -DVec3::Z).is_none());
    // Thinner still: r / R = 1e-6, seen from 1000 R away.
    let t = at_origin(1.0, 1e-6);
    let (h, s) = hit(&t, DVec3::new(0.0, -1e3, 0.5e-6), DVec3::Y).unwrap();
    let want = 1e3 - 1.0 - 1e-6 * (0.75f64).sqrt();
    assert!((h.t - want).abs() < 1e-12, "t {} want {want}", h.t);
    assert!(signed_distance(&t, s.p).abs() < 1e-15);
}

#[test]
fn far_origins_and_far_tori() {
    // Torus 1e8 from the origin, seen from 1e6 further.
    let c = DVec3::new(1e8, -3e7, 2e7);
    let t = torus(c, DVec3::new(0.3, 0.2, 1.0), 1.0, 0.25);
    let (p, n) = point(&t, 0.7, 0.4);
    let o = p + n * 1e6;
    let (h, s) = hit(&t, o, p - o).unwrap();
    assert!((h.t - 1.0).abs() < 1e-8, "t {}", h.t);
    assert!(
        (s.p - p).length() < 1e-6,
        "hit point off by {}",
        (s.p - p).length()
    );
    assert!(signed_distance(&t, s.p).abs() <= s.p_error.x * 3.0);
}

#[test]
fn grazing_rays_never_produce_nan() {
    // Rays tangent to the tube (top, outer and inner equators, at many azimuths), shifted by
    // +-k ulps: hit or miss is legitimately either, but never NaN, never a point off the torus.
    let mut hits = 0;
    let mut total = 0;
    for &(big_r, r) in &[(2.0, 0.5), (1.0, 1e-3), (1e4, 1.0)] {
        let t = at_origin(big_r, r);
        for k in -50..=50 {
            let eps = f64::from(k) * 1e-15 * r;
            for i in 0..32 {
                let phi = f64::from(i) * 0.19635;
                let radial = DVec3::new(phi.cos(), phi.sin(), 0.0);
                let tangent = DVec3::new(-phi.sin(), phi.cos(), 0.0);
                let rays = [
                    // Along the top circle's tangent, at height r + eps.
                    (
                        radial * big_r + DVec3::Z * (r + eps) - tangent * 3.0 * big_r,
                        tangent,
                    ),
                    // Vertical, touching the outer equator.
                    (radial * (big_r + r + eps) + DVec3::Z * 5.0 * r, -DVec3::Z),
                    // Vertical, touching the inner equator.
                    (radial * (big_r - r - eps) + DVec3::Z * 5.0 * r, -DVec3::Z),
                ];
                for (o, d) in rays {
                    total += 1;
                    if let Some((h, s)) = hit(&t, o, d) {
                        hits += 1;
                        assert!(h.t.is_finite() && h.t > 0.0);
                        assert!(s.p.is_finite() && s.n.is_finite() && s.uv.is_finite());
                        assert!(signed_distance(&t, s.p).abs() <= 8.0 * s.p_error.x);
                    }
                }
            }
        }
    }
    eprintln!("grazing: {hits} of {total} rays hit");
}

#[test]
fn bounds_contain_the_surface() {
    let t = torus(
        DVec3::new(3.0, -1.0, 2.0),
        DVec3::new(1.0, 2.0, -0.3),
        2.0,
        0.4,
    );
    let b = t.bounds().unwrap();
    for i in 0..64 {
        for j in 0..32 {
            let (p, _) = point(&t, f64::from(i) * 0.0982, f64::from(j) * 0.19635);
            assert!(p.cmpge(b.min).all() && p.cmple(b.max).all());
        }
    }
}

/// Tori from 1e-3 to 1e5 in size, r / R from 1e-3 to 0.9, centres up to 1e3 sizes from the
/// origin, any axis.
fn tori() -> impl Strategy<Value = Torus> {
    (
        -3.0f64..5.0,
        -3.0f64..-0.05,
        (-1e3f64..1e3, -1e3f64..1e3, -1e3f64..1e3),
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0),
    )
        .prop_filter_map("axis too short", |(scale, ratio, c, a)| {
            let axis = DVec3::new(a.0, a.1, a.2);
            let big_r = 10f64.powf(scale);
            (axis.length() > 0.1).then(|| {
                let center = DVec3::new(c.0, c.1, c.2) * big_r;
                torus(center, axis, big_r, big_r * 10f64.powf(ratio))
            })
        })
}

/// The shape contract (`raystage-testing`): aimed rays, error bounds, spawned rays, bundles.
#[test]
fn shape_contract() {
    ShapeContract::new(tori(), |t: &Torus, u| {
        let (p, n) = point(t, u.x * std::f64::consts::TAU, u.y * std::f64::consts::TAU);
        Some(SurfacePoint::new(p, n).clearance(t.minor.min(t.major - t.minor)))
    })
    .distance(signed_distance)
    .closed(|t| point(t, 0.0, 0.0).0 - point(t, 0.0, 0.0).1 * t.minor)
    .run();
}

/// The measured error, over 100 000 deterministic cases per scale (run with `--nocapture` to
/// see the table): distance along a normal-aimed ray, in ulps of the largest coordinate, and
/// the re-projected point's distance to the torus, as a fraction of its bound `p_error`.
#[test]
fn measured_error_over_scales() {
    let mut state = 0x1234_5678_9abc_def0u64;
    let mut rnd = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for scale in [1e-3, 1.0, 1e3, 1e5] {
        let (mut worst_t, mut worst_p, mut rehits) = (0.0f64, 0.0f64, 0);
        for _ in 0..100_000 {
            let ratio = 10f64.powf(-3.0 + 2.9 * rnd());
            let c = (DVec3::new(rnd(), rnd(), rnd()) * 2.0 - 1.0) * 1e3 * scale;
            let axis = DVec3::new(rnd(), rnd(), rnd()) * 2.0 - 1.0;
            if axis.length() < 0.1 {
                continue;
            }
            let t = torus(c, axis, scale, scale * ratio);
            let (p, n) = point(&t, rnd() * 6.3, rnd() * 6.3);
            let k = 0.5 * t.minor.min(t.major - t.minor);
            let o = p + n * k;
            let Some((h, s)) = hit(&t, o, p - o) else {
                panic!("miss at scale {scale}");
            };
            let ulp = f64::EPSILON * (c.abs().max_element() + scale);
            worst_t = worst_t.max((h.t - 1.0).abs() * k / ulp);
            worst_p = worst_p.max(signed_distance(&t, s.p).abs() / s.p_error.x);
            let d = p - o;
            let refl = d - 2.0 * d.dot(s.n) * s.n;
            let o2 = offset_ray_origin(s.p, s.p_error, s.n, refl);
            // Across the hole the other side is hit legitimately; near the point it is not.
            if let Some(h2) = t.intersect(&Ray::new(o2, refl), f64::INFINITY)
                && h2.t * refl.length() < 1e-4 * t.minor
            {
                rehits += 1;
            }
        }
        eprintln!(
            "scale {scale:e}: t error <= {worst_t:.1} ulp(max|c| + R); |residual| <= {worst_p:.3} p_error; {rehits} re-hits of 100000"
        );
        assert!(worst_t < 64.0 && worst_p < 1.0 && rehits == 0);
    }
}
