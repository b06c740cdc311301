//! The lane part of soft-shadow light sampling: for up to [`LANES`] samples of one light
//! seen from one shading point, the light points, the Lambert factors and the shadow-ray
//! bundles (one per side of the surface), computed in SIMD lanes with exactly the scalar
//! path's operations ([`super::Shader::light_sample`]).

use raystage_core::{DVec3, LANES, LaneMask, RayBundle};

/// What every sample of one (shading point, light) shares.
pub(super) struct LightSetup {
    /// The hit point.
    pub p: DVec3,
    /// Geometric normal.
    pub n: DVec3,
    /// Shading normal (Lambert).
    pub shading_n: DVec3,
    /// `n . d` of the incoming ray (the viewer's side).
    pub c: f64,
    /// Shadow-ray origins on the normal's side and the other side.
    pub origins: [DVec3; 2],
    /// Light centre.
    pub position: DVec3,
    /// Half-size of the light's cube.
    pub radius: f64,
    /// Light points drawn from the cube (else its centre).
    pub random: bool,
}

/// The samples' shadow rays and values.
pub(super) struct LightLanes {
    /// Rays to each sample's light point from `origins[0]` and from `origins[1]`.
    pub bundles: [RayBundle; 2],
    /// Which lanes cast from each origin (the side of the surface the light point is on).
    pub active: [LaneMask; 2],
    /// The Lambert factor of each lane if unoccluded; 0 for lanes that cast nothing.
    pub value: [f64; LANES],
    /// Lanes that cast a ray.
    pub cast: usize,
}

impl LightLanes {
    /// Lanes for the samples of `setup` (every field is rewritten by [`light_lanes`]).
    #[inline(always)]
    pub(super) fn new(s: &LightSetup) -> Self {
        let bundle = |origin: DVec3| {
            let mut b = RayBundle::new(origin, 0);
            // Every light point is `position + x` with |x| <= radius componentwise (rounding
            // is monotone, and (2u - 1) r rounds into [-r, r]), so it lies in the box of
            // `position -+ radius`, and its direction `target - origin` in that box minus
            // the origin, each bound rounded as the directions are.
            let r = DVec3::splat(if s.random { s.radius.abs() } else { 0.0 });
            b.declare_bounds((s.position - r) - origin, (s.position + r) - origin);
            b
        };
        Self {
            bundles: [bundle(s.origins[0]), bundle(s.origins[1])],
            active: [[false; LANES]; 2],
            value: [0.0; LANES],
            cast: 0,
        }
    }
}

raystage_core::simd_dispatch!(
    /// [`lanes`] compiled for the widest SIMD the CPU has.
    pub(super) fn light_lanes(
        s: &LightSetup,
        m: usize,
        u: &[[f64; LANES]; 3],
        out: &mut LightLanes,
    ) => lanes
);

/// Samples `j < m` with cube points `u[..][j]` in [0, 1)^3.
#[inline(always)]
fn lanes(s: &LightSetup, m: usize, u: &[[f64; LANES]; 3], out: &mut LightLanes) {
    out.bundles[0].reset(s.origins[0], m);
    out.bundles[1].reset(s.origins[1], m);
    let mut cast = 0;
    for j in 0..LANES {
        let target = if s.random {
            super::light_point(s.position, s.radius, DVec3::new(u[0][j], u[1][j], u[2][j]))
        } else {
            s.position
        };
        let to_light = target - s.p;
        let dot = s.shading_n.dot(to_light);
        // The light must be on the viewer's side.
        let lit = ((dot < 0.0) != (s.c < 0.0)) & (j < m);
        let back = to_light.dot(s.n) < 0.0;
        out.bundles[0].set_dir(j, target - s.origins[0]);
        out.bundles[1].set_dir(j, target - s.origins[1]);
        out.active[0][j] = lit & !back;
        out.active[1][j] = lit & back;
        out.value[j] = if lit {
            super::lambert(dot, to_light)
        } else {
            0.0
        };
        cast += usize::from(lit);
    }
    out.cast = cast;
}

#[cfg(test)]
mod tests {
    use super::*;
    use raystage_core::SampleStream;

    /// The lane copies agree with each other and with the scalar light-sample formulas, and
    /// the declared bundle bounds hold every direction (also for cube points at 0 and just
    /// below 1, the extremes of the draws).
    #[test]
    fn lanes_match_the_scalar_formulas_and_stay_in_the_declared_box() {
        let mut rng = SampleStream::new(5, 6, 7);
        let mut r = |lo: f64, hi: f64| lo + (hi - lo) * rng.next_f64();
        for case in 0..2000 {
            let n = DVec3::new(r(-1.0, 1.0), r(-1.0, 1.0), r(-1.0, 1.0)).normalize();
            let p = DVec3::new(r(-50.0, 50.0), r(-50.0, 50.0), r(-5.0, 5.0));
            let setup = LightSetup {
                p,
                n,
                shading_n: n,
                c: r(-1.0, 1.0),
                origins: [p + n * 1e-9, p - n * 1e-9],
                position: DVec3::new(r(-40.0, 40.0), r(-40.0, 40.0), r(-40.0, 40.0)),
                radius: if case % 7 == 0 { 0.0 } else { r(0.0, 3.0) },
                random: case % 5 != 0,
            };
            let m = 1 + case % LANES;
            let mut u = [[0.0; LANES]; 3];
            for (k, axis) in u.iter_mut().enumerate() {
                for (j, v) in axis.iter_mut().enumerate() {
                    *v = match (j + k) % 6 {
                        0 => 0.0,
                        1 => 1.0 - f64::EPSILON / 2.0,
                        _ => r(0.0, 1.0),
                    };
                }
            }
            let mut wide = LightLanes::new(&setup);
            light_lanes(&setup, m, &u, &mut wide);
            let mut base = LightLanes::new(&setup);
            lanes(&setup, m, &u, &mut base);
            let mut cast = 0;
            for j in 0..m {
                let target = if setup.random {
                    let uj = DVec3::new(u[0][j], u[1][j], u[2][j]);
                    setup.position + (uj * 2.0 - 1.0) * setup.radius
                } else {
                    setup.position
                };
                let tl = target - p;
                let dot = n.dot(tl);
                let lit = (dot < 0.0) != (setup.c < 0.0);
                let side = usize::from(tl.dot(n) < 0.0);
                cast += usize::from(lit);
                for l in [&wide, &base] {
                    assert_eq!(l.active[side][j], lit, "case {case} lane {j}");
                    assert!(!l.active[1 - side][j]);
                    let want = if lit {
                        super::super::lambert(dot, tl)
                    } else {
                        0.0
                    };
                    assert_eq!(l.value[j].to_bits(), want.to_bits());
                    for s in 0..2 {
                        let d = l.bundles[s].dir(j);
                        assert_eq!(d, target - setup.origins[s]);
                        let bx = l.bundles[s].dir_box();
                        let (lo, hi) = (bx.lo, bx.hi);
                        assert!(
                            d.cmpge(lo).all() && d.cmple(hi).all(),
                            "case {case} lane {j}: {d} outside {lo}..{hi}"
                        );
                    }
                }
            }
            for j in m..LANES {
                assert!(!wide.active[0][j] && !wide.active[1][j]);
            }
            assert_eq!((wide.cast, base.cast), (cast, cast));
        }
    }
}
