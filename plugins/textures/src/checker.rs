//! The legacy checker: 3-D parity on planes and other shapes, angular cells on spheres.

use raystage_core::validate::{InField, Invalid, check_color, check_positive};
use raystage_core::{
    LANES, LaneMask, Lanes3, Rgb, SurfaceHit, SurfaceLanes, Texture, UvKind, Validate,
};
use raystage_engine::tables::TextureBinding;
use raystage_engine::{
    EngineBuilder, Phase, Plugin, SceneTables, Stage, StageContext, StageError, TEXTURE_LOOKUP,
};
use raystage_engine::{RegisterComponents as _, Render, StageExt as _, With};
use serde::{Deserialize, Serialize};

/// Checker texture component: `color` where the legacy parity rule flips, `color2` elsewhere.
///
/// ```ron
/// { "Plane": (point: (0, 0, 0), normal: (0, 0, 1)),
///   "Checker": (color: (0.1, 0.1, 0.1), color2: (1, 1, 1), scale: 2) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checker {
    /// Colour of flipped cells.
    pub color: Rgb,
    /// Colour of the other cells.
    pub color2: Rgb,
    /// Cell size (world units; on spheres, units of pi radians).
    #[serde(default = "one")]
    pub scale: f64,
}

fn one() -> f64 {
    1.0
}

impl Validate for Checker {
    fn validate(&self) -> Result<(), Invalid> {
        check_color("checker color", self.color).in_field("color")?;
        check_color("checker color2", self.color2).in_field("color2")?;
        check_positive("checker scale", self.scale).in_field("scale")
    }
}

/// C's `(int)` truncation then `% 2 != 0`, as the original computed parity.
#[inline]
fn odd(x: f64) -> bool {
    // Saturating cast (Rust) equals C truncation for every value that fits an int.
    (x as i64) % 2 != 0
}

impl Checker {
    /// The legacy 3-D rule: per axis, flip if `(int)((p + 0.001) / scale)` is odd, and flip
    /// again if `p < 0.001`.
    #[must_use]
    pub fn parity_3d(&self, p: raystage_core::DVec3) -> bool {
        let mut flip = false;
        for i in 0..3 {
            if odd((p[i] + 0.001) / self.scale) {
                flip = !flip;
            }
            if p[i] < 0.001 {
                flip = !flip;
            }
        }
        flip
    }

    /// The legacy sphere rule on the angles `ax` in [0, 2) and `ay` in [0, 1].
    #[must_use]
    pub fn parity_angular(&self, ax: f64, ay: f64) -> bool {
        odd((ax + 0.001) / self.scale) ^ odd((ay + 0.001) / self.scale)
    }
}

impl Texture for Checker {
    fn eval(&self, hit: &SurfaceHit) -> Rgb {
        let flip = match hit.uv_kind {
            UvKind::Spherical => self.parity_angular(hit.uv.x * 2.0, hit.uv.y),
            _ => self.parity_3d(hit.p),
        };
        if flip { self.color } else { self.color2 }
    }

    /// [`Checker::eval`]'s rules on every lane in SIMD (both rules, chosen by the lane's
    /// mapping), written where `lanes` is set.
    fn eval_lanes(&self, s: &SurfaceLanes, lanes: &LaneMask, out: &mut Lanes3) {
        checker_simd(self, s, lanes, out);
    }
}

/// [`odd`] without the integer cast (which does not vectorise): the saturating cast is odd
/// for `x >= 2^63` (`i64::MAX`), even for NaN, `x <= -2^63` and every `|x| >= 2^53` (all even
/// integers), and below that the parity of `trunc(x)`, read exactly from `trunc(x) / 2`.
#[inline(always)]
fn odd_lanes(x: f64) -> bool {
    const TWO_53: f64 = 9_007_199_254_740_992.0;
    const TWO_63: f64 = 9_223_372_036_854_775_808.0;
    let half = x.trunc() * 0.5;
    (x >= TWO_63) | ((x.abs() < TWO_53) & (half != half.trunc()))
}

raystage_core::simd_dispatch!(
    /// [`checker_lanes`] compiled for the widest SIMD the CPU has.
    fn checker_simd(c: &Checker, s: &SurfaceLanes, lanes: &LaneMask, out: &mut Lanes3) => checker_lanes
);

/// `trunc(x / scale)`'s parity without a division per lane where a product cannot differ:
/// divisions are the checker's slowest instructions (one SIMD divide takes as long as a
/// dozen products).
#[derive(Clone, Copy)]
struct Quotient {
    scale: f64,
    inv: f64,
    /// `scale` is a power of two: `x * inv` is `x / scale` exactly (both round the same
    /// real number once).
    exact: bool,
}

impl Quotient {
    #[inline(always)]
    fn new(scale: f64) -> Self {
        let inv = 1.0 / scale;
        let mantissa = scale.to_bits() & ((1u64 << 52) - 1);
        Self {
            scale,
            inv,
            exact: scale.is_normal() && inv.is_normal() && mantissa == 0,
        }
    }

    /// `q[l] = x[l] / scale`, or a value with the same truncation. `x * inv` is within
    /// `2.1 u |x / scale|` of the quotient (`u = 2^-53`) and the division within `u`, so the
    /// two truncate alike unless an integer lies within `3.1 u |q|` of `q`; lanes that
    /// close (or huge, or not finite) send the call to the divisions.
    #[inline(always)]
    fn lanes(&self, x: &[f64; LANES], q: &mut [f64; LANES]) {
        const NEAR: f64 = 1.0 / (1u64 << 50) as f64;
        const BIG: f64 = (1u64 << 51) as f64;
        let mut near = [false; LANES];
        for l in 0..LANES {
            q[l] = x[l] * self.inv;
            let a = q[l].abs();
            // `!(a < BIG)` also takes NaN.
            near[l] = !(a < BIG) | ((q[l] - q[l].round()).abs() <= a * NEAR);
        }
        if !self.exact && raystage_core::bundle::any_set(&near) {
            for l in 0..LANES {
                q[l] = x[l] / self.scale;
            }
        }
    }
}

/// The 3-D rule's flips of every lane.
#[inline(always)]
fn flips_3d(c: &Checker, s: &SurfaceLanes, flip: &mut LaneMask) {
    let quot = Quotient::new(c.scale);
    let mut x = [0.0; LANES];
    let mut q = [0.0; LANES];
    *flip = [false; LANES];
    for axis in &s.p {
        for l in 0..LANES {
            x[l] = axis[l] + 0.001;
        }
        quot.lanes(&x, &mut q);
        for l in 0..LANES {
            flip[l] ^= odd_lanes(q[l]) ^ (axis[l] < 0.001);
        }
    }
}

/// The angular rule's flips of every lane.
#[inline(always)]
fn flips_angular(c: &Checker, s: &SurfaceLanes, flip: &mut LaneMask) {
    let quot = Quotient::new(c.scale);
    let (mut x, mut y) = ([0.0; LANES], [0.0; LANES]);
    let (mut qx, mut qy) = ([0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        x[l] = s.uv[0][l] * 2.0 + 0.001;
        y[l] = s.uv[1][l] + 0.001;
    }
    quot.lanes(&x, &mut qx);
    quot.lanes(&y, &mut qy);
    for l in 0..LANES {
        flip[l] = odd_lanes(qx[l]) ^ odd_lanes(qy[l]);
    }
}

/// `color` where `flip`, else `color2`, written where `lanes` is set.
#[inline(always)]
fn write_colours(c: &Checker, flip: &LaneMask, lanes: &LaneMask, out: &mut Lanes3) {
    for l in 0..LANES {
        let col = if flip[l] { c.color } else { c.color2 };
        for (i, out) in out.iter_mut().enumerate() {
            out[l] = if lanes[l] { col[i] } else { out[l] };
        }
    }
}

/// [`Checker::parity_3d`] and [`Checker::parity_angular`] lane by lane, branch-free, each
/// lane taking its mapping's rule.
#[inline(always)]
fn checker_lanes(c: &Checker, s: &SurfaceLanes, lanes: &LaneMask, out: &mut Lanes3) {
    // Most calls are all one mapping: the other rule is then not computed.
    let mut spherical = [false; LANES];
    for l in 0..LANES {
        spherical[l] = lanes[l] & (s.uv_kind[l] == UvKind::Spherical);
    }
    let any_spherical = raystage_core::bundle::any_set(&spherical);
    let mut other = [false; LANES];
    for l in 0..LANES {
        other[l] = lanes[l] & !spherical[l];
    }
    let mut flip = [false; LANES];
    if !raystage_core::bundle::any_set(&other) {
        flips_angular(c, s, &mut flip);
    } else if !any_spherical {
        flips_3d(c, s, &mut flip);
    } else {
        let mut angular = [false; LANES];
        flips_3d(c, s, &mut flip);
        flips_angular(c, s, &mut angular);
        for l in 0..LANES {
            flip[l] = if spherical[l] { angular[l] } else { flip[l] };
        }
    }
    write_colours(c, &flip, lanes, out);
}

/// Registers `Checker` and the `gather-checker` stage.
pub struct CheckerPlugin;

impl Plugin<Render> for CheckerPlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_tagged_component::<Checker>("Checker", &[TEXTURE_LOOKUP]);
        b.add_stage(
            Stage::world("gather-checker", Phase::Extract, gather)
                .about("bind Checker textures to their objects")
                .needs::<With<Checker>>()
                .needs::<SceneTables>()
                .writes::<SceneTables>(),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let tables = cx.resources.need_mut::<SceneTables>();
    for (e, c) in tables.entities_with::<Checker>(cx.world) {
        let slot = tables.add_texture(Box::new(c));
        tables.texture_of.insert(e, TextureBinding::Slot(slot));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odd_without_the_cast_equals_odd() {
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            1.5,
            -1.5,
            2.0,
            -2.0,
            2.999,
            -3.001,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            -f64::MAX,
            9_007_199_254_740_991.0,
            9_007_199_254_740_992.0,
            -9_007_199_254_740_993.0,
            9_223_372_036_854_775_808.0,
            -9_223_372_036_854_775_808.0,
            4.6e18,
            -4.6e18,
        ];
        let mut x = 0.37f64;
        for _ in 0..10_000 {
            x = (x * 1.7 + 0.31) % 1000.0 - 500.0;
            xs.push(x);
            xs.push(x * 1e12);
        }
        for x in xs {
            assert_eq!(odd_lanes(x), odd(x), "{x:e}");
        }
    }
    #[test]
    fn products_truncate_as_the_divisions_do() {
        // Powers of two (exact products) and others (products checked near integers),
        // with values on cell edges (exact multiples), next to them, and spread out.
        for scale in [2.0, 0.5, 1.0, 0.05, 10.0, 0.1, 3.0, 1e-300, 7e300] {
            let quot = Quotient::new(scale);
            let mut xs: Vec<f64> = Vec::new();
            for k in -40..40 {
                let edge = f64::from(k) * scale;
                xs.extend([edge, edge.next_up(), edge.next_down(), edge + 0.001]);
            }
            let mut x = 0.37f64;
            for _ in 0..2000 {
                x = (x * 1.7 + 0.31) % 1000.0 - 500.0;
                xs.extend([x, x * scale, x * 1e14, x * 1e-3]);
            }
            xs.extend([f64::NAN, f64::INFINITY, f64::MAX, -f64::MAX, 0.0, -0.0]);
            for chunk in xs.chunks(LANES) {
                let mut x = [0.0; LANES];
                x[..chunk.len()].copy_from_slice(chunk);
                let mut q = [0.0; LANES];
                quot.lanes(&x, &mut q);
                for l in 0..LANES {
                    assert_eq!(odd(q[l]), odd(x[l] / scale), "{:e} / {scale:e}", x[l]);
                }
            }
        }
    }

    use raystage_core::DVec3;

    #[test]
    fn parity_matches_the_legacy_rule() {
        let c = Checker {
            color: Rgb::ZERO,
            color2: Rgb::ONE,
            scale: 2.0,
        };
        // x in [0.001, 2): even cell; z = 0 < 0.001 flips once; y = 0.5 even.
        assert!(c.parity_3d(DVec3::new(0.5, 0.5, 0.0)));
        assert!(!c.parity_3d(DVec3::new(2.5, 0.5, 0.0)));
        // Negative coordinates flip by the "< 0.001" rule (not a true checker: as the original).
        assert!(!c.parity_3d(DVec3::new(-0.5, 0.5, 0.0)));
    }
}
