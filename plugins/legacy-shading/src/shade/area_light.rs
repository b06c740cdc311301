//! Soft shadows: the legacy adaptive estimate of an area light (15 samples, then more where
//! they differ), its samples computed in SIMD lanes ([`super::light_lanes`]).

use crate::Light;
use raystage_core::float::offset_ray_origin;
use raystage_core::{DVec3, LANES, SurfaceHit};

use super::light_lanes::{LightLanes, LightSetup, light_lanes};
use super::{SHADOW_T_MAX, SampleState, Shader};

/// A light's running estimate: the sum of its samples and their range.
#[derive(Clone, Copy)]
struct LightSum {
    sum: f64,
    lo: f64,
    hi: f64,
}

impl Shader<'_> {
    /// The legacy adaptive estimate of one light (section 4.5): 15 samples, then
    /// `floor(1000 diff^3)` more where they differ by `diff` (soft shadows only), averaged.
    /// Each sample has the value [`Shader::light_sample`] would give it; they are computed
    /// [`LANES`] at a time in SIMD lanes ([`light_lanes`]) with the shadow rays tested in
    /// bundles that share their origin (one per side of the surface), so the shapes compute
    /// origin terms once.
    // Not inlined: its bundles (about 1.5 KB) must not sit in the frames of the reflection
    // recursion (recursion 1000 has to fit a 2 MiB thread stack).
    #[inline(never)]
    pub(super) fn area_light(
        &self,
        s: &SurfaceHit,
        d: DVec3,
        light: &Light,
        soft: bool,
        st: &mut SampleState<'_>,
    ) -> f64 {
        // offset_ray_origin depends on the direction only through the sign of w . n.
        let setup = LightSetup {
            p: s.p,
            n: s.n,
            shading_n: s.shading_n,
            c: s.n.dot(d),
            origins: [
                offset_ray_origin(s.p, s.p_error, s.n, s.n),
                offset_ray_origin(s.p, s.p_error, s.n, -s.n),
            ],
            position: light.position,
            radius: light.half_size,
            random: soft,
        };
        let mut lanes = LightLanes::new(&setup);
        let n0 = 15;
        let mut acc = LightSum {
            sum: 0.0,
            lo: f64::INFINITY,
            hi: 0.0,
        };
        self.light_samples(&setup, &mut lanes, n0, st, &mut acc);
        let mut extra = 0u32;
        if soft && acc.hi > acc.lo {
            // The original's (int)(1000 * diff^4 / diff).
            let diff = acc.hi - acc.lo;
            extra = (1000.0 * diff * diff * diff) as u32;
        }
        self.light_samples(&setup, &mut lanes, extra, st, &mut acc);
        acc.sum / f64::from(n0 + extra)
    }

    /// `n` more samples of `setup`'s light, added to `acc` one by one in order.
    #[inline(always)]
    fn light_samples(
        &self,
        setup: &LightSetup,
        lanes: &mut LightLanes,
        n: u32,
        st: &mut SampleState<'_>,
        acc: &mut LightSum,
    ) {
        let LightSum {
            mut sum,
            mut lo,
            mut hi,
        } = *acc;
        let mut u = [[0.0; LANES]; 3];
        let mut left = n as usize;
        while left > 0 {
            let m = left.min(LANES);
            left -= m;
            if setup.random {
                let [x, y, z] = &mut u;
                st.rng.get().next_3d_lanes(m, x, y, z);
            }
            light_lanes(setup, m, &u, lanes);
            st.counters.light_samples += m as u64;
            st.counters.shadow_rays += lanes.cast as u64;
            let mut blocked = [[false; LANES]; 2];
            for ((blocked, bundle), active) in
                blocked.iter_mut().zip(&lanes.bundles).zip(&lanes.active)
            {
                if active.iter().any(|&a| a) {
                    *blocked = self.geometry.occluded_bundle(bundle, SHADOW_T_MAX, active);
                }
            }
            let mut v = [0.0; LANES];
            for j in 0..LANES {
                v[j] = if blocked[0][j] | blocked[1][j] {
                    0.0
                } else {
                    lanes.value[j]
                };
            }
            // In order: the sum is the original's running sum.
            for &v in &v[..m] {
                sum += v;
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        *acc = LightSum { sum, lo, hi };
    }
}
