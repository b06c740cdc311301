//! Bundle queries answer exactly as ray-by-ray queries: closest hits (with ties between
//! objects at equal `t`) and shadow rays, through `SceneGeometry` over sphere and plane
//! tables, for camera-like bundles (a narrow cone, often culled) and scattered ones.

use proptest::prelude::*;
use raystage_core::{
    BundleHits, DVec3, LANES, LaneHits, Ray, RayBundle, RayPacket, ShapeSet, ShapeTable,
};
use raystage_engine::{SceneGeometry, SceneHit};
use raystage_shapes::plane::{Plane, PlaneShape};
use raystage_shapes::sphere::Sphere;

fn geometry(spheres: &[(DVec3, f64)], planes: &[(DVec3, DVec3)]) -> SceneGeometry {
    let mut sets: Vec<Box<dyn ShapeSet>> = Vec::new();
    let mut object = 0;
    let mut ts = ShapeTable::new("sphere");
    for &(center, radius) in spheres {
        ts.push(Sphere { center, radius }, object);
        object += 1;
    }
    let mut tp = ShapeTable::new("plane");
    for &(point, normal) in planes {
        tp.push(
            PlaneShape::try_new(&Plane { point, normal }).unwrap(),
            object,
        );
        object += 1;
    }
    // Planes first in one of the two layouts, so table order is exercised both ways.
    if object % 2 == 0 {
        sets.push(Box::new(ts));
        sets.push(Box::new(tp));
    } else {
        sets.push(Box::new(tp));
        sets.push(Box::new(ts));
    }
    SceneGeometry::new(sets)
}

fn v3() -> impl Strategy<Value = DVec3> {
    (-5.0f64..5.0, -5.0f64..5.0, -5.0f64..5.0).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

proptest! {
    #[test]
    fn closest_and_occluded_bundles_equal_ray_by_ray(
        spheres in proptest::collection::vec((v3(), 0.05f64..3.0), 0..8),
        planes in proptest::collection::vec((v3(), v3()), 0..2),
        twin in proptest::bool::ANY,
        origin in v3(),
        aim in v3(),
        spread in prop_oneof![Just(1e-3), Just(0.05), Just(2.0)],
        jitter in proptest::collection::vec(v3(), LANES),
        len in 1usize..=LANES,
        t_max in prop_oneof![Just(f64::INFINITY), Just(1.0 - 1e-9), 0.5f64..20.0],
        top in proptest::bool::ANY,
    ) {
        let mut spheres = spheres;
        // An identical twin of the first sphere: equal t on two objects (the lower id wins).
        if twin && !spheres.is_empty() {
            spheres.push(spheres[0]);
        }
        let planes: Vec<_> = planes
            .into_iter()
            .filter(|(_, n)| n.length() > 0.1)
            .collect();
        let mut g = geometry(&spheres, &planes);
        // Through a top-level BVH too (planes stay outside it, tested as whole tables).
        if top && !spheres.is_empty() {
            g.build_top_level();
            prop_assert!(g.has_top_level());
        }
        let mut b = RayBundle::new(origin, len);
        for (l, j) in jitter.iter().enumerate().take(len) {
            b.set_dir(l, aim + *j * spread);
        }
        // Stale results from an earlier query must all be overwritten.
        let mut got = BundleHits {
            found: [true; LANES],
            ..BundleHits::default()
        };
        g.closest_bundle(&b, t_max, &mut got, &mut LaneHits::default());
        for l in len..LANES {
            prop_assert!(!got.found[l], "lane {} past the bundle has a hit", l);
        }
        let got: Vec<_> = (0..len).map(|l| SceneHit::from_lane(&got, l)).collect();
        let active = [true; LANES];
        let blocked = g.occluded_bundle(&b, t_max, &active);
        for l in 0..len {
            let ray = Ray::new(origin, b.dir(l));
            prop_assert_eq!(got[l], g.closest(&ray, t_max), "closest, lane {}", l);
            prop_assert_eq!(blocked[l], g.occluded(&ray, t_max), "occluded, lane {}", l);
        }
    }
}

proptest! {
    /// Shadow-ray packets (own origins, one target: a pixel's hit points toward a point
    /// light, or scattered rays) answer as ray by ray, with some lanes inactive.
    #[test]
    fn occluded_packets_equal_ray_by_ray(
        spheres in proptest::collection::vec((v3(), 0.05f64..3.0), 0..4),
        planes in proptest::collection::vec((v3(), v3()), 0..2),
        around in v3(),
        spread in prop_oneof![Just(1e-3), Just(0.05), Just(2.0)],
        jitter in proptest::collection::vec(v3(), LANES),
        target in v3(),
        scattered in proptest::bool::ANY,
        inactive in proptest::collection::vec(proptest::bool::weighted(0.2), LANES),
        len in 1usize..=LANES,
    ) {
        let planes: Vec<_> = planes
            .into_iter()
            .filter(|(_, n)| n.length() > 0.1)
            .collect();
        let g = geometry(&spheres, &planes);
        let t_max = 1.0 - 1.0 / f64::from(1u32 << 30);
        let mut p = RayPacket::new(len);
        let mut active = [false; LANES];
        for l in 0..len {
            let origin = around + jitter[l] * spread;
            let to = if scattered { target + jitter[(l + 3) % LANES] } else { target };
            p.set_ray(l, &Ray::new(origin, to - origin));
            active[l] = !inactive[l];
        }
        let blocked = g.occluded_packet(&p, t_max, &active);
        for l in 0..LANES {
            let want = l < len && active[l] && g.occluded(&p.ray(l), t_max);
            prop_assert_eq!(blocked[l], want, "lane {}", l);
        }
    }
}

/// Cones of directions from one origin: a tile's camera rays (`misses_cone`, planes and
/// spheres), and segments from a box of points to one light (`misses_segments`, spheres).
mod group_culls {
    use super::*;
    use raystage_core::{DirBox, Shape};

    /// Directions `aim + spread * jitter` and their box.
    fn cone(aim: DVec3, spread: f64, jitter: &[DVec3]) -> (Vec<DVec3>, DirBox) {
        let dirs: Vec<DVec3> = jitter.iter().map(|j| aim + *j * spread).collect();
        let lo = dirs.iter().fold(DVec3::INFINITY, |a, d| a.min(*d));
        let hi = dirs.iter().fold(DVec3::NEG_INFINITY, |a, d| a.max(*d));
        (dirs, DirBox::new(lo, hi))
    }

    proptest! {
        /// A culled cone has no ray that hits; cones nearly parallel to the plane (the
        /// threshold) come up often, and both outcomes occur (checked below).
        #[test]
        fn culled_cones_have_no_hits(
            point in v3(),
            normal in v3(),
            origin in v3(),
            aim in v3(),
            along in -1e-6f64..1e-6,
            spread in prop_oneof![Just(1e-9), Just(1e-3), Just(0.3)],
            jitter in proptest::collection::vec(v3(), 2..24),
            radius in 0.05f64..3.0,
        ) {
            prop_assume!(normal.length() > 0.1);
            let plane = PlaneShape::try_new(&Plane { point, normal }).unwrap();
            let n = plane.normal();
            // Aim almost in the plane, nudged to either side by `along`.
            let flat = aim - n * aim.dot(n) + n * along;
            for aim in [aim, flat] {
                let (dirs, bx) = cone(aim, spread, &jitter);
                if plane.misses_cone(origin, &bx, f64::INFINITY) {
                    for d in &dirs {
                        let ray = Ray::new(origin, *d);
                        prop_assert!(plane.intersect(&ray, f64::INFINITY).is_none(),
                            "plane culled a cone with a hit: {:?}", ray);
                    }
                }
                let sphere = Sphere { center: point, radius };
                if sphere.misses_cone(origin, &bx, f64::INFINITY) {
                    for d in &dirs {
                        let ray = Ray::new(origin, *d);
                        prop_assert!(sphere.intersect(&ray, f64::INFINITY).is_none(),
                            "sphere culled a cone with a hit: {:?}", ray);
                    }
                }
            }
        }

        /// Segments from a box of points to one light: culled only when no shadow ray hits
        /// the sphere.
        #[test]
        fn culled_segments_have_no_occluders(
            center in v3(),
            radius in 0.05f64..3.0,
            points in proptest::collection::vec(v3(), 1..24),
            spread in prop_oneof![Just(1e-3), Just(0.1), Just(1.0)],
            base in v3(),
            light in v3(),
        ) {
            let sphere = Sphere { center, radius };
            let pts: Vec<DVec3> = points.iter().map(|p| base + *p * spread).collect();
            let lo = pts.iter().fold(DVec3::INFINITY, |a, d| a.min(*d));
            let hi = pts.iter().fold(DVec3::NEG_INFINITY, |a, d| a.max(*d));
            if sphere.misses_segments(&DirBox::new(lo, hi), &DirBox::new(light, light)) {
                for p in &pts {
                    let ray = Ray::new(*p, light - *p);
                    prop_assert!(!sphere.occluded(&ray, 1.0 - 1e-9),
                        "culled a shadow ray the sphere blocks: {:?}", ray);
                }
            }
        }
    }

    /// Both outcomes of each cull occur on simple cases, so the properties above test
    /// something.
    #[test]
    fn culls_cull_and_keep() {
        let plane = PlaneShape::try_new(&Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        })
        .unwrap();
        let up = DirBox::new(DVec3::new(-0.1, -0.1, 0.5), DVec3::new(0.1, 0.1, 1.0));
        let down = DirBox::new(DVec3::new(-0.1, -0.1, -1.0), DVec3::new(0.1, 0.1, -0.5));
        let eye = DVec3::new(0.0, 0.0, 2.0);
        assert!(plane.misses_cone(eye, &up, f64::INFINITY));
        assert!(!plane.misses_cone(eye, &down, f64::INFINITY));
        let sphere = Sphere {
            center: DVec3::new(0.0, 0.0, -5.0),
            radius: 1.0,
        };
        assert!(sphere.misses_cone(eye, &up, f64::INFINITY));
        assert!(!sphere.misses_cone(eye, &down, f64::INFINITY));
        let ground = DirBox::new(DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 0.0));
        let light = DVec3::new(0.0, 0.0, -10.0);
        let at = DirBox::new(light, light);
        assert!(!sphere.misses_segments(&ground, &at));
        let aside = DVec3::new(20.0, 0.0, -10.0);
        assert!(sphere.misses_segments(&ground, &DirBox::new(aside, aside)));
    }
}
