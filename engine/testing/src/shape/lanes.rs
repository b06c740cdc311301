//! The checks of ray groups: bundles (one origin) and packets (own origins) against the
//! per-ray answers, group culls, and surfaces computed in lanes.

use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use raystage_core::float::offset_ray_origin;
use raystage_core::{
    BundleHits, DVec2, DVec3, DirBox, LANES, LaneHits, LaneMask, Ray, RayBundle, RayPacket, Shape,
    SurfaceHit, SurfaceLanes,
};

use super::probe::Probe;
use super::rays::{Cx, Front, same2};

impl<C, S: Shape> Cx<'_, C, S> {
    /// Bundles and packets answer as ray by ray; culled groups have no hits.
    pub(super) fn lanes(&self, probe: &Probe, front: &Front) -> Result<(), TestCaseError> {
        let q = self.sp.p;
        let origin = match probe.origin {
            0 => q + probe.view * (self.size * probe.view_dist),
            1 | 2 => {
                let n = front.s.n * if probe.origin == 1 { 1.0 } else { -1.0 };
                offset_ray_origin(front.s.p, front.s.p_error, front.s.n, n)
            }
            _ => q + probe.jitter2[0] * (self.size * probe.spread),
        };
        let len = probe.len_lanes;
        let target = |l: usize| q + probe.jitter[l] * (self.size * probe.spread);
        let dirs: Vec<DVec3> = (0..len)
            .map(|l| {
                if probe.scattered {
                    probe.jitter[l] * probe.len
                } else {
                    target(l) - origin
                }
            })
            .collect();
        let t_max = match probe.t_max {
            (0, _) => f64::INFINITY,
            (1, _) => 1.0 - 1.0 / f64::from(1u32 << 30),
            (_, f) => f * self.size / dirs[0].length().max(f64::MIN_POSITIVE),
        };
        let b = RayBundle::from_dirs(origin, &dirs);
        let rays: Vec<Ray> = (0..len).map(|l| b.ray(l)).collect();
        self.group(
            "bundle",
            &rays,
            t_max,
            probe,
            |done| {
                self.shape.occluded_bundle(&b, t_max, done);
            },
            |hits| self.shape.intersect_bundle(&b, t_max, hits),
        )?;
        if self.shape.misses_cone(origin, &b.dir_box(), t_max) {
            for r in &rays {
                prop_assert!(
                    self.shape.intersect(r, t_max).is_none(),
                    "misses_cone culled a cone with a hit: {r:?}"
                );
            }
        }
        // Packets: own origins around the bundle's, to the same targets.
        let rays: Vec<Ray> = (0..len)
            .map(|l| {
                let o = origin + probe.jitter2[l] * (self.size * probe.spread * 0.1);
                Ray::new(o, origin + dirs[l] - o)
            })
            .collect();
        let p = RayPacket::from_rays(&rays);
        self.group(
            "packet",
            &rays,
            t_max,
            probe,
            |done| {
                self.shape.occluded_packet(&p, t_max, done);
            },
            |hits| self.shape.intersect_packet(&p, t_max, hits),
        )?;
        let boxes = |f: &dyn Fn(&Ray) -> DVec3| {
            let pts: Vec<DVec3> = rays.iter().map(f).collect();
            let lo = pts.iter().fold(DVec3::INFINITY, |a, p| a.min(*p));
            let hi = pts.iter().fold(DVec3::NEG_INFINITY, |a, p| a.max(*p));
            DirBox::new(lo, hi)
        };
        let (from, to) = (boxes(&|r| r.origin), boxes(&|r| r.origin + r.dir));
        if self.shape.misses_segments(&from, &to) {
            for r in &rays {
                prop_assert!(
                    !self.shape.occluded(r, 1.0),
                    "misses_segments culled a segment the shape blocks: {r:?}"
                );
            }
        }
        self.surface_lanes(&p, &rays, t_max, probe)?;
        // The along-normal ray, alone in a packet, gives its surface in the lanes too.
        let one = RayPacket::from_rays(&[front.ray]);
        self.surface_lanes(&one, &[front.ray], f64::INFINITY, probe)
    }

    /// One group's shadow and closest-hit answers against the per-ray ones.
    fn group(
        &self,
        what: &str,
        rays: &[Ray],
        t_max: f64,
        probe: &Probe,
        occluded: impl Fn(&mut LaneMask),
        intersect: impl Fn(&mut LaneHits),
    ) -> Result<(), TestCaseError> {
        let len = rays.len();
        let mut done = [false; LANES];
        done[..len].copy_from_slice(&probe.pre[..len]);
        occluded(&mut done);
        let mut hits = LaneHits {
            hit: [true; LANES],
            ..LaneHits::default()
        };
        intersect(&mut hits);
        for l in 0..LANES {
            if l >= len {
                prop_assert!(!done[l], "{} lane {} past the length was set", what, l);
                prop_assert!(!hits.hit[l], "{} lane {} past the length hit", what, l);
                continue;
            }
            let r = &rays[l];
            let want = probe.pre[l] || self.shape.occluded(r, t_max);
            prop_assert_eq!(done[l], want, "{} lane {} occluded, {:?}", what, l, r);
            let want = self.shape.intersect(r, t_max);
            prop_assert_eq!(
                hits.hit[l],
                want.is_some(),
                "{} lane {} hit, {:?}",
                what,
                l,
                r
            );
            if let Some(h) = want {
                prop_assert!(
                    hits.t[l].to_bits() == h.t.to_bits()
                        && same2(hits.param[l], h.param)
                        && hits.sub[l] == h.sub,
                    "{what} lane {l}: t {} param {} sub {}, per ray {h:?}",
                    hits.t[l],
                    hits.param[l],
                    hits.sub[l]
                );
            }
        }
        Ok(())
    }

    /// `surface_lanes` on the hit lanes of `packet` equals `surface` (lanes with `uv`) or
    /// `surface_geometry` lane by lane, and leaves the other lanes alone.
    fn surface_lanes(
        &self,
        packet: &RayPacket,
        rays: &[Ray],
        t_max: f64,
        probe: &Probe,
    ) -> Result<(), TestCaseError> {
        let mut best = BundleHits::default();
        let mut lanes = [false; LANES];
        let mut uv = [false; LANES];
        for (l, r) in rays.iter().enumerate() {
            if let Some(h) = self.shape.intersect(r, t_max) {
                best.offer(l, f64::INFINITY, 0, 0, 0, &h);
                lanes[l] = probe.mask[l] || rays.len() == 1;
                uv[l] = probe.uv[l];
            }
        }
        let mut sentinel = SurfaceLanes::default();
        for l in 0..LANES {
            let v = -1.0 - l as f64;
            sentinel.set(
                l,
                &SurfaceHit {
                    p: DVec3::splat(v),
                    p_error: DVec3::splat(v),
                    n: DVec3::splat(v),
                    shading_n: DVec3::splat(v),
                    uv: DVec2::splat(v),
                    ..SurfaceHit::default()
                },
            );
        }
        let mut out = sentinel.clone();
        self.shape
            .surface_lanes(packet, &best, &lanes, &uv, &mut out);
        for l in 0..LANES {
            let got = out.get(l);
            if !lanes[l] {
                prop_assert!(
                    got == sentinel.get(l),
                    "surface_lanes wrote lane {} not asked for",
                    l
                );
                continue;
            }
            let (ray, h) = (rays[l], best.hit(l));
            let want = if uv[l] {
                self.shape.surface(&ray, &h)
            } else {
                self.shape.surface_geometry(&ray, &h)
            };
            prop_assert!(
                got == want,
                "surface_lanes lane {l} (uv {}): {got:?}, per ray {want:?}",
                uv[l]
            );
        }
        Ok(())
    }
}
