//! A.3: spheres (cases 18-22).

use hecs::World;
use raystage_core::{DVec3, Ray};
use raystage_shapes::Sphere;

use super::*;

fn sphere_geometry(center: DVec3, radius: f64) -> Engine {
    let mut w = World::new();
    w.spawn((Sphere { center, radius },));
    linked(w)
}

#[test]
fn case_18_small_sphere_far_away_classifies_like_exact_geometry() {
    // r = 1 at distance 1e3, 1e4, 1e5 and r = 0.01 at 1e4; a 201 x 201 grid of rays from the
    // origin covering 1.2x the silhouette. Reference: the exact line-to-centre distance
    // |off| |c| / |c + off| (no cancellation). Thresholds: 0 misclassified rays among those
    // more than 1e-3 r from the silhouette (naive b^2 - 4ac lost 46% at 1e4); |dt| / r < 1e-6
    // (the f64 RTG7 form gives ~1e-9; f32 RTG7 had 5.9e-4 at 1e4).
    for (dist, r) in [(1e3, 1.0), (1e4, 1.0), (1e5, 1.0), (1e4, 0.01)] {
        let c = DVec3::new(0.3, 1.0, 0.2).normalize() * dist;
        let e = sphere_geometry(c, r);
        let g = geometry(&e);
        let u = c.cross(DVec3::Z).normalize();
        let v = u.cross(c).normalize();
        let (mut wrong, mut worst) = (0, 0f64);
        for i in 0..201 {
            for j in 0..201 {
                let a = (f64::from(i) / 100.0 - 1.0) * 1.2 * r;
                let b = (f64::from(j) / 100.0 - 1.0) * 1.2 * r;
                let off = u * a + v * b;
                let aim = c + off;
                let line_dist = off.length() * c.length() / aim.length();
                if (line_dist - r).abs() < 1e-3 * r {
                    continue;
                }
                let ray = Ray::new(DVec3::ZERO, aim);
                let h = g.closest(&ray, f64::INFINITY);
                let expect = line_dist < r;
                if h.is_some() != expect {
                    wrong += 1;
                    continue;
                }
                if let Some(h) = h {
                    let along = c.dot(aim) / aim.length();
                    let t_true = along - (r * r - line_dist * line_dist).sqrt();
                    let t = h.hit.t * aim.length();
                    worst = worst.max((t - t_true).abs() / r);
                }
            }
        }
        assert_eq!(wrong, 0, "r = {r} at {dist:e}: {wrong} misclassified");
        assert!(worst < 1e-6, "r = {r} at {dist:e}: |dt|/r = {worst:e}");
    }
}

#[test]
fn case_19_tangent_rays_are_monotonic_and_never_nan() {
    // Rays passing the centre at r + k ulp(|c| + r), k = -200..200: hit for small offsets, miss for
    // large, switching once (monotonic), t always finite. Also at scale 1e5 and far away.
    for (c, r) in [(DVec3::ZERO, 1.0), (FAR, 1.0), (DVec3::ZERO, 1e5)] {
        let e = sphere_geometry(c, r);
        let g = geometry(&e);
        let mut seen_miss = false;
        let mut switches = 0;
        for k in -200i32..=200 {
            // One step is an ulp of the largest coordinate involved (at FAR an ulp of 1 is
            // below the resolution of the origin's coordinates).
            let step = (c.abs().max_element() + r) * f64::EPSILON;
            let y = r + f64::from(k) * step;
            let ray = Ray::new(c + DVec3::new(-5.0 * r, y, 0.0), DVec3::X);
            match g.closest(&ray, f64::INFINITY) {
                Some(h) => {
                    assert!(h.hit.t.is_finite(), "NaN/inf t at k = {k}");
                    let s = g.surface(&ray, &h);
                    assert!(s.p.is_finite() && s.n.is_finite(), "k = {k}: {s:?}");
                    if seen_miss {
                        switches += 1;
                    }
                }
                None => seen_miss = true,
            }
        }
        assert!(seen_miss, "c = {c}: a ray 200 ulps outside still hit");
        assert_eq!(
            switches, 0,
            "c = {c}: hit/miss is not monotonic in the offset"
        );
    }
}

/// Exact-ish reference distance from `o` along unit-length `d` to the ground sphere
/// (centre (0,0,-r), radius r) for `o = (x, y, h)`: c = x^2 + y^2 + h^2 + 2 r h has no
/// cancellation, and t = c / q with q = -b/2 + sqrt(b^2/4 - c) adds same-sign terms.
fn ground_t(o: DVec3, d: DVec3, r: f64) -> f64 {
    let f = DVec3::new(o.x, o.y, o.z + r);
    let c = o.x * o.x + o.y * o.y + o.z * o.z + 2.0 * r * o.z;
    let b2 = f.dot(d);
    let q = -b2 + (b2 * b2 - c).sqrt();
    c / q
}

#[test]
fn case_20_huge_sphere_as_ground() {
    // r = 1e5, centre (0, 0, -1e5) (z up); origins at h in {10, 1, 0.1, 0.01} above the top,
    // rays down with tilt up to 0.3. Threshold: relative t error < 1e-6 for all 10^4 rays per
    // height (the catalog asks for 1e-3 at h = 0.01, where f32 RTG7 failed 97% of rays; the
    // engine's f64 form leaves ~1e-8 here, pinned at 1e-6).
    let r = 1e5;
    let e = sphere_geometry(DVec3::new(0.0, 0.0, -r), r);
    let g = geometry(&e);
    let mut rng = Rng(20);
    for h in [10.0, 1.0, 0.1, 0.01] {
        let mut bad = 0;
        let mut worst = 0f64;
        for _ in 0..10_000 {
            let o = DVec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), h);
            let d = DVec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), -1.0).normalize();
            let t_ref = ground_t(o, d, r);
            match g.closest(&Ray::new(o, d), f64::INFINITY) {
                Some(hit) => {
                    let rel = (hit.hit.t - t_ref).abs() / t_ref;
                    worst = worst.max(rel);
                    bad += usize::from(rel > 1e-6);
                }
                None => bad += 1,
            }
        }
        assert_eq!(
            bad, 0,
            "h = {h}: {bad}/10000 rays off by more than 1e-6 (worst {worst:e})"
        );
    }
}

#[test]
fn case_21_hit_exactly_at_a_pole_has_a_finite_frame() {
    // Unit sphere hit at (0, 0, -1) and (0, 0, 1): n = -z / +z exactly, finite uv.
    let e = sphere_geometry(DVec3::ZERO, 1.0);
    let g = geometry(&e);
    for (o, d, nz) in [
        (DVec3::new(0.0, 0.0, -5.0), DVec3::Z, -1.0),
        (DVec3::new(0.0, 0.0, 5.0), -DVec3::Z, 1.0),
        (DVec3::ZERO, DVec3::Z, 1.0),
    ] {
        let ray = Ray::new(o, d);
        let h = g.closest(&ray, f64::INFINITY).expect("pole");
        let s = g.surface(&ray, &h);
        assert_eq!(s.n, DVec3::new(0.0, 0.0, nz), "normal at the pole");
        assert!(
            s.uv.is_finite() && s.p.is_finite() && s.p_error.is_finite(),
            "{s:?}"
        );
    }
}

#[test]
fn case_22_origin_inside_or_on_the_sphere() {
    // Camera at the centre of r = 10: the first hit is the far root at t = r (not behind); the
    // normal stays outward (back-facing to the ray). Origin on the sphere at c + (r, 0, 0):
    // inward rays hit the far side at 2r, outward rays hit nothing. Also at FAR.
    for c in [DVec3::ZERO, FAR] {
        let e = sphere_geometry(c, 10.0);
        let g = geometry(&e);
        let mut rng = Rng(22);
        for _ in 0..1000 {
            let d = rng.dir();
            let ray = Ray::new(c, d);
            let h = g.closest(&ray, f64::INFINITY).expect("from inside");
            assert!((h.hit.t - 10.0).abs() < 1e-9, "t = {}", h.hit.t);
            let s = g.surface(&ray, &h);
            assert!(s.n.dot(d) > 0.0, "normal must be outward (back-facing)");
        }
        let on = c + DVec3::new(10.0, 0.0, 0.0);
        let inward = g.closest(&Ray::new(on, -DVec3::X), f64::INFINITY);
        assert!(
            inward.is_some_and(|h| (h.hit.t - 20.0).abs() < 1e-9),
            "inward from the surface: {inward:?}"
        );
        assert!(g.closest(&Ray::new(on, DVec3::X), f64::INFINITY).is_none());
    }
}
