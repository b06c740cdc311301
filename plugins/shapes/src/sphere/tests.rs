use super::*;
use proptest::prelude::*;
use raystage_core::LANES;
use raystage_core::float::offset_ray_origin;

fn unit_dir(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

#[test]
fn hits_from_outside_and_inside() {
    let s = Sphere {
        center: DVec3::ZERO,
        radius: 1.0,
    };
    let h = s
        .intersect(
            &Ray::new(DVec3::new(0.0, 0.0, -5.0), DVec3::Z),
            f64::INFINITY,
        )
        .unwrap();
    assert!((h.t - 4.0).abs() < 1e-12);
    let h = s
        .intersect(&Ray::new(DVec3::ZERO, DVec3::Z * 2.0), f64::INFINITY)
        .unwrap();
    assert!((h.t - 0.5).abs() < 1e-12, "t in units of the direction");
    let sh = s.surface(&Ray::new(DVec3::ZERO, DVec3::Z), &ShapeHit { t: 1.0, ..h });
    assert!(
        (sh.n - DVec3::Z).length() < 1e-12,
        "outward normal from inside"
    );
}

#[test]
fn nan_and_zero_rays_miss() {
    let s = Sphere {
        center: DVec3::ZERO,
        radius: 1.0,
    };
    assert!(s.intersect(&Ray::new(DVec3::NAN, DVec3::Z), 1e9).is_none());
    assert!(
        s.intersect(&Ray::new(DVec3::new(0.0, 0.0, -5.0), DVec3::ZERO), 1e9)
            .is_none()
    );
}

#[test]
fn huge_sphere_tangent_precision() {
    // A 1e5-radius ground sphere: a ray straight down from 1 unit above must hit at t = 1.
    let s = Sphere {
        center: DVec3::new(0.0, 0.0, -1e5),
        radius: 1e5,
    };
    let h = s
        .intersect(&Ray::new(DVec3::new(0.0, 0.0, 1.0), -DVec3::Z), 1e9)
        .unwrap();
    assert!((h.t - 1.0).abs() < 1e-9, "t = {}", h.t);
}

proptest! {
    #[test]
    fn aimed_rays_hit_and_spawned_rays_do_not_rehit(
        scale_exp in -3.0f64..5.0, cx in -1e3f64..1e3, cy in -1e3f64..1e3,
        theta in 0.01f64..3.13, phi in 0.0f64..std::f64::consts::TAU, theta2 in 0.01f64..3.13, phi2 in 0.0f64..std::f64::consts::TAU,
    ) {
        let r = 10f64.powf(scale_exp);
        let center = DVec3::new(cx, cy, 0.0) * r;
        let s = Sphere { center, radius: r };
        let target = center + unit_dir(theta, phi) * r;
        let origin = center + unit_dir(theta2, phi2) * r * 3.0;
        let ray = Ray::new(origin, target - origin);
        let h = s.intersect(&ray, f64::INFINITY);
        prop_assert!(h.is_some(), "aimed ray missed");
        let h = h.unwrap();
        let sh = s.surface(&ray, &h);
        // Reflected ray leaves outward: it must not hit the sphere again.
        let d = ray.dir;
        let refl = d - 2.0 * d.dot(sh.n) * sh.n;
        let o = offset_ray_origin(sh.p, sh.p_error, sh.n, refl);
        prop_assert!(s.intersect(&Ray::new(o, refl), f64::INFINITY).is_none(), "re-hit");
        // A ray going inward from the hit must hit the far side, not the near side again.
        let inward = -sh.n + unit_dir(theta, phi2) * 0.3;
        let o = offset_ray_origin(sh.p, sh.p_error, sh.n, inward);
        let h2 = s.intersect(&Ray::new(o, inward), f64::INFINITY);
        prop_assert!(h2.is_some_and(|h2| h2.t * inward.length() > r * 0.1), "self-hit inward");
    }
}

/// Light-sample bundles whose capsule passes the sphere at about its culling distance:
/// culled or not, the bundle answers equal the per-ray answers, and both outcomes occur.
#[test]
fn bundle_culling_near_the_threshold_matches_per_ray() {
    let mut seed = 12345u64;
    let mut u = move || {
        seed = raystage_core::sampling::mix64(seed.wrapping_add(1));
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut tally = [0usize; 3];
    for _ in 0..20000 {
        let s = Sphere {
            center: DVec3::new(u() * 10.0, u() * 10.0, u() * 10.0),
            radius: 0.1 + u() * 3.0,
        };
        let origin = DVec3::new(u() * 40.0 - 20.0, u() * 40.0 - 20.0, -5.0);
        // A light cube of half-size h whose axis segment passes the sphere at about
        // radius + cube radius.
        let h = u() * 1.0;
        let side = unit_dir(u() * 3.0 + 0.05, u() * std::f64::consts::TAU);
        let miss = s.radius + h * 3f64.sqrt() + (u() - 0.5) * 0.5;
        let through = s.center + side * miss;
        let light = origin + (through - origin) * (1.2 + u());
        check_light_bundle(&s, origin, &cube_dirs(&mut u, light, h, origin), &mut tally);
    }
    assert_both_outcomes(tally);
}

/// Light-sample bundles leaving a point on the sphere (its spawned shadow-ray origin on
/// either side), toward cubes around the tangent plane: culled or not, the bundle answers
/// equal the per-ray answers, and both outcomes occur.
#[test]
fn bundles_leaving_the_sphere_match_per_ray() {
    let mut seed = 777u64;
    let mut u = move || {
        seed = raystage_core::sampling::mix64(seed.wrapping_add(1));
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut tally = [0usize; 3];
    for _ in 0..20000 {
        let r = 10f64.powf(u() * 4.0 - 2.0);
        let s = Sphere {
            center: DVec3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 100.0 * r,
            radius: r,
        };
        let n = unit_dir(u() * 3.1 + 0.02, u() * std::f64::consts::TAU);
        let hit = Ray::new(s.center + n * 3.0 * r, -n);
        let Some(h) = s.intersect(&hit, f64::INFINITY) else {
            continue;
        };
        let sh = s.surface(&hit, &h);
        // A light above the tangent plane, grazing it, or below it.
        let t = unit_dir(u() * 3.1 + 0.02, u() * std::f64::consts::TAU);
        let tangent = (t - n * t.dot(n)).normalize();
        let elevation = (u() - 0.3) * 0.4;
        let dist = r * (2.0 + 20.0 * u());
        let light = sh.p + (tangent + n * elevation).normalize() * dist;
        let half = dist * 0.05 * u();
        let side = if u() < 0.8 { sh.n } else { -sh.n };
        let origin = offset_ray_origin(sh.p, sh.p_error, sh.n, side);
        let dirs = cube_dirs(&mut u, light, half, origin);
        check_light_bundle(&s, origin, &dirs, &mut tally);
    }
    assert_both_outcomes(tally);
}

/// Directions from `origin` to `LANES` random points of the cube of half-size `half`
/// around `light`.
fn cube_dirs(u: &mut impl FnMut() -> f64, light: DVec3, half: f64, origin: DVec3) -> Vec<DVec3> {
    (0..LANES)
        .map(|_| {
            light + DVec3::new(u() * 2.0 - 1.0, u() * 2.0 - 1.0, u() * 2.0 - 1.0) * half - origin
        })
        .collect()
}

/// Culled and kept bundles and hit rays all occur often (the tests are not vacuous).
fn assert_both_outcomes([culled, kept, hits]: [usize; 3]) {
    assert!(
        culled > 1000 && kept > 1000 && hits > 1000,
        "{culled} {kept} {hits}"
    );
}

/// One shadow-ray bundle (to light points) against the per-ray answers, as a bundle and
/// as a packet; tallies `[culled, kept, rays hit]`.
fn check_light_bundle(s: &Sphere, origin: DVec3, dirs: &[DVec3], tally: &mut [usize; 3]) {
    let t_max = 1.0 - 1.0 / f64::from(1u32 << 30);
    let b = RayBundle::from_dirs(origin, dirs);
    tally[usize::from(!s.bundle_misses(&b, t_max))] += 1;
    let mut done = [false; LANES];
    s.occluded_bundle(&b, t_max, &mut done);
    // The same rays as a packet (own origins: here all equal).
    let rays: Vec<Ray> = dirs.iter().map(|d| Ray::new(origin, *d)).collect();
    let mut packet_done = [false; LANES];
    s.occluded_packet(&RayPacket::from_rays(&rays), t_max, &mut packet_done);
    for (i, r) in rays.iter().enumerate() {
        let want = s.occluded(r, t_max);
        assert_eq!(done[i], want, "bundle lane {i}");
        assert_eq!(packet_done[i], want, "packet lane {i}");
        tally[2] += usize::from(want);
    }
}

proptest! {
    /// The bundle test gives exactly the per-ray answers, for origins outside, inside
    /// and on the sphere (a spawned shadow-ray origin), SIMD copy or not.
    #[test]
    fn occluded_bundle_matches_per_ray(
        scale_exp in -3.0f64..5.0, cx in -1e3f64..1e3,
        theta in 0.01f64..3.13, phi in 0.0f64..std::f64::consts::TAU,
        where_ in 0u8..3, dirs in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, 0.01f64..4.0), 1..=LANES),
        t_max in 0.1f64..10.0,
    ) {
        let r = 10f64.powf(scale_exp);
        let s = Sphere { center: DVec3::new(cx, 0.5 * cx, -cx), radius: r };
        let n = unit_dir(theta, phi);
        let origin = match where_ {
            0 => s.center + n * r * 3.0,
            1 => s.center + n * r * 0.3,
            _ => s.center + n * r,
        };
        // Scattered directions, or a light-sample bundle: points of a small cube
        // somewhere around the sphere (where culling decides).
        let aim = s.center + unit_dir(phi / 2.0 + 0.3, theta * 2.0) * r * (1.5 + 3.0 * t_max) - origin;
        let dirs: Vec<DVec3> = dirs
            .iter()
            .map(|&(x, y, z, l)| {
                if where_ == 0 && l > 2.0 {
                    aim + DVec3::new(x, y, z) * r * 0.2
                } else {
                    DVec3::new(x, y, z) * l * r
                }
            })
            .collect();
        let t_max = if where_ == 0 && t_max > 5.0 { 1.0 - 1e-9 } else { t_max };
        let b = RayBundle::from_dirs(origin, &dirs);
        let mut done = [false; LANES];
        s.occluded_bundle(&b, t_max, &mut done);
        let mut lanes = [false; LANES];
        occluded_bundle_lanes(&s, &b, t_max, &mut lanes);
        for (i, d) in dirs.iter().enumerate() {
            let want = s.occluded(&Ray::new(origin, *d), t_max);
            prop_assert_eq!(done[i], want, "ray {}", i);
            prop_assert_eq!(lanes[i], want, "ray {} (portable copy)", i);
        }
        prop_assert!(done[dirs.len()..].iter().all(|&d| !d), "lanes past the bundle stay clear");
        // Closest hits lane by lane, for this segment and for unbounded rays.
        for t_max in [t_max, f64::INFINITY] {
            let mut hits = LaneHits::default();
            s.intersect_bundle(&b, t_max, &mut hits);
            for (i, d) in dirs.iter().enumerate() {
                let want = s.intersect(&Ray::new(origin, *d), t_max);
                prop_assert_eq!(hits.hit[i], want.is_some(), "ray {} hit", i);
                if let Some(h) = want {
                    prop_assert_eq!(hits.t[i].to_bits(), h.t.to_bits(), "ray {} t", i);
                }
            }
            prop_assert!(hits.hit[dirs.len()..].iter().all(|&h| !h));
        }
    }
}
