//! The top level's per-run table calls answer exactly as the flat scan over every table.

use raystage_core::{Aabb, DVec3, Ray, Shape, ShapeHit, ShapeSet, ShapeTable, SurfaceHit};

use super::SceneGeometry;

/// An axis-aligned cube (a shape the engine does not know); `bounded: false` keeps it out of
/// the top level, as an infinite plane would be.
#[derive(Clone, Copy)]
struct Cube {
    centre: DVec3,
    half: f64,
    bounded: bool,
}

impl Shape for Cube {
    fn intersect(&self, ray: &Ray, t_max: f64) -> Option<ShapeHit> {
        let inv = ray.dir.recip();
        let a = (self.centre - self.half - ray.origin) * inv;
        let b = (self.centre + self.half - ray.origin) * inv;
        let near = a.min(b).max_element();
        let far = a.max(b).min_element();
        let t = if near > 0.0 { near } else { far };
        (near <= far && t > 0.0 && t < t_max).then_some(ShapeHit {
            t,
            param: glam::DVec2::ZERO,
            sub: 0,
        })
    }
    fn surface(&self, _ray: &Ray, _hit: &ShapeHit) -> SurfaceHit {
        SurfaceHit::default()
    }
    fn bounds(&self) -> Option<Aabb> {
        self.bounded
            .then(|| Aabb::from_corners(self.centre - self.half, self.centre + self.half))
    }
}

struct Lcg(u64);
impl Lcg {
    fn f(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn v(&mut self, s: f64) -> DVec3 {
        DVec3::new(self.f(), self.f(), self.f()) * 2.0 * s - s
    }
}

/// Three tables: cubes, cubes of which some sit exactly on the first table's (ties between
/// tables at equal `t`, object ids interleaved both ways) and two are unbounded, and a table
/// of unbounded cubes only (queried whole beside a top level).
fn tables() -> Vec<Box<dyn ShapeSet>> {
    let mut g = Lcg(5);
    let mut a = ShapeTable::new("cube-a");
    let mut b = ShapeTable::new("cube-b");
    let mut c = ShapeTable::new("cube-c");
    for i in 0..60u32 {
        let cube = Cube {
            centre: g.v(10.0),
            half: 0.3 + g.f(),
            bounded: true,
        };
        a.push(cube, 3 * i + 1);
        let twin = i % 3 == 0;
        let other = if twin {
            cube
        } else {
            Cube {
                centre: g.v(10.0),
                half: 0.3 + g.f(),
                bounded: i % 29 != 5,
            }
        };
        // Twins: the lower object id alternates between the tables.
        b.push(other, if i % 2 == 0 { 3 * i } else { 3 * i + 2 });
    }
    for i in 0..2u32 {
        let cube = Cube {
            centre: g.v(10.0),
            half: 1.0,
            bounded: false,
        };
        c.push(cube, 1000 + i);
    }
    vec![Box::new(a), Box::new(b), Box::new(c)]
}

#[test]
fn per_run_calls_answer_exactly_as_the_flat_scan() {
    let flat = SceneGeometry::new(tables());
    let mut top = SceneGeometry::new(tables());
    let summary = top.build_top_level();
    assert_eq!((summary.bounded, summary.unbounded), (118, 4));
    let mut g = Lcg(9);
    let (mut hits, mut ties) = (0, [0; 2]);
    for k in 0..4000 {
        let o = g.v(14.0);
        // Half the rays aim at a twin's centre, so ties between tables are common.
        let d = if k % 2 == 0 {
            let i = 3 * (k / 2 % 20);
            flat.sets()[0].bounds(i as u32).expect("bounded").center() - o
        } else {
            g.v(1.0)
        };
        let ray = Ray::new(o, d);
        for t_max in [f64::INFINITY, 8.0] {
            let want = flat.closest(&ray, t_max);
            assert_eq!(top.closest(&ray, t_max), want, "ray {k}, t_max {t_max}");
            assert_eq!(
                top.occluded(&ray, t_max),
                flat.occluded(&ray, t_max),
                "ray {k}"
            );
            let mut cost = raystage_core::TraversalCost::default();
            assert_eq!(top.closest_counted(&ray, t_max, &mut cost), want, "ray {k}");
            assert_eq!(
                flat.closest_counted(&ray, t_max, &mut cost),
                want,
                "ray {k}"
            );
            if let Some(h) = want {
                hits += 1;
                // Prims `3i` of the first two tables are twins.
                if h.set < 2 && h.prim % 3 == 0 {
                    let other = &flat.sets()[1 - h.set as usize];
                    let twin = other.intersect_prim(h.prim, &ray, f64::INFINITY);
                    ties[h.set as usize] += usize::from(twin.is_some_and(|t| t.t == h.hit.t));
                }
            }
        }
    }
    assert!(
        hits > 2000 && ties[0] > 50 && ties[1] > 50,
        "{hits} hits, ties won by each table: {ties:?}"
    );
}
