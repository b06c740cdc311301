//! Robust floating point: error bounds instead of epsilons (pbrt-v4, `robustness.md` B.1/B.2).

use glam::DVec3;

/// Half the machine epsilon of `f64`: the relative error bound of one rounded operation.
pub const MACH_EPS: f64 = f64::EPSILON * 0.5;

/// `gamma(n) = n u / (1 - n u)`: bounds the relative error of `n` chained roundings.
#[inline]
#[must_use]
pub const fn gamma(n: u32) -> f64 {
    let ne = n as f64 * MACH_EPS;
    ne / (1.0 - ne)
}

/// `a*b - c*d` without catastrophic cancellation (Kahan's algorithm with FMA).
#[inline]
#[must_use]
pub fn difference_of_products(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let cd = c * d;
    let err = (-c).mul_add(d, cd);
    a.mul_add(b, -cd) + err
}

/// Moves a hit point `p` with per-axis error bound `p_err` off its surface (geometric normal
/// `n`) to the side that `w` leaves towards, so that a ray spawned there cannot re-hit the
/// surface it starts on. The offset is the error box's extent along `n`, rounded away.
#[inline(always)]
#[must_use]
pub fn offset_ray_origin(p: DVec3, p_err: DVec3, n: DVec3, w: DVec3) -> DVec3 {
    debug_assert!(
        p_err.cmpge(DVec3::ZERO).all(),
        "error bounds are non-negative"
    );
    let d = n.abs().dot(p_err);
    let mut off = n * d;
    if w.dot(n) < 0.0 {
        off = -off;
    }
    let mut po = p + off;
    for i in 0..3 {
        if off[i] > 0.0 {
            po[i] = po[i].next_up();
        } else if off[i] < 0.0 {
            po[i] = po[i].next_down();
        }
    }
    po
}

/// [`offset_ray_origin`] without branches, for SIMD lane loops: the same value for every
/// input, bit for bit (tested).
#[inline(always)]
#[must_use]
pub fn offset_ray_origin_lanes(p: DVec3, p_err: DVec3, n: DVec3, w: DVec3) -> DVec3 {
    let d = n.abs().dot(p_err);
    let off = n * d;
    let off = if w.dot(n) < 0.0 { -off } else { off };
    let po = p + off;
    let step = |po: f64, off: f64| {
        // A NaN offset (neither sign) leaves the point, as the branching version does.
        let up = off > 0.0;
        if up | (off < 0.0) {
            next_toward_lanes(po, up)
        } else {
            po
        }
    };
    DVec3::new(step(po.x, off.x), step(po.y, off.y), step(po.z, off.z))
}

/// `f64::next_up` where `up`, else `f64::next_down`, without branches (selects only): one
/// step where computing both and choosing cost twice the lanes' work.
#[inline(always)]
fn next_toward_lanes(x: f64, up: bool) -> f64 {
    const SIGN: u64 = 1 << 63;
    let bits = x.to_bits();
    let abs = bits & !SIGN;
    // Up from a positive or down from a negative value leaves zero: one more in the bits.
    let away = up != (bits != abs);
    let next = if abs == 0 {
        if up { 1 } else { SIGN | 1 }
    } else if away {
        bits.wrapping_add(1)
    } else {
        bits.wrapping_sub(1)
    };
    let end = if up { f64::INFINITY } else { f64::NEG_INFINITY };
    let keep = x.is_nan() | (bits == end.to_bits());
    if keep { x } else { f64::from_bits(next) }
}

/// Total order "less than" that treats NaN as larger than everything: NaN-safe closest-hit
/// comparisons (a NaN distance never wins).
#[inline]
#[must_use]
pub fn lt_nan_last(a: f64, b: f64) -> bool {
    a < b || (!a.is_nan() && b.is_nan())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_grows_with_n() {
        assert!(gamma(1) > 0.0 && gamma(2) > gamma(1));
        assert!((gamma(1) - MACH_EPS).abs() < 1e-30);
    }

    #[test]
    fn difference_of_products_is_exact_where_naive_cancels() {
        // (1 + 2^-30)(1 - 2^-30) - 1 = -2^-60 exactly; the naive product rounds to 1.
        let (a, b) = (1.0 + 2f64.powi(-30), 1.0 - 2f64.powi(-30));
        let naive = a * b - 1.0;
        let dop = difference_of_products(a, b, 1.0, 1.0);
        assert_eq!(dop, -(2f64.powi(-60)));
        assert_eq!(naive, 0.0);
    }

    #[test]
    fn branch_free_steps_equal_next_up_and_next_down() {
        let special = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::from_bits(1),
            -f64::from_bits(1),
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1.0,
            -1.0,
            1e300,
            -3.5e-310,
        ];
        for x in special {
            assert_eq!(
                next_toward_lanes(x, true).to_bits(),
                x.next_up().to_bits(),
                "up {x:e}"
            );
            assert_eq!(
                next_toward_lanes(x, false).to_bits(),
                x.next_down().to_bits(),
                "down {x:e}"
            );
        }
    }

    proptest::proptest! {
        #[test]
        fn branch_free_offset_equals_offset_ray_origin(
            p in proptest::array::uniform3(-1e6f64..1e6),
            e in proptest::array::uniform3(0.0f64..1e-3),
            n in proptest::array::uniform3(-1.0f64..1.0),
            w in proptest::array::uniform3(-1.0f64..1.0),
            zero in 0usize..8,
        ) {
            let (mut p, mut e, mut n) = (DVec3::from(p), DVec3::from(e), DVec3::from(n));
            // Zero components: offsets of exactly 0 on some axes, and at the origin.
            if zero & 1 != 0 { n.x = 0.0; }
            if zero & 2 != 0 { e = DVec3::ZERO; }
            if zero & 4 != 0 { p = DVec3::ZERO; }
            let w = DVec3::from(w);
            let (a, b) = (offset_ray_origin_lanes(p, e, n, w), offset_ray_origin(p, e, n, w));
            proptest::prop_assert_eq!(a.to_array().map(f64::to_bits), b.to_array().map(f64::to_bits));
        }
    }

    #[test]
    fn branch_free_offset_equals_offset_ray_origin_on_non_finite_input() {
        let v = [
            0.0,
            -0.0,
            1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
        ];
        for &a in &v {
            for &b in &v {
                // Error bounds stay finite and non-negative (the precondition); NaN and
                // infinite normals make NaN offsets.
                let (p, e) = (DVec3::new(a, 1.0, b), DVec3::new(1e-9, 0.0, 1e-3));
                let (n, w) = (DVec3::new(b, a, 1.0), DVec3::new(a, -1.0, b));
                let (x, y) = (
                    offset_ray_origin_lanes(p, e, n, w),
                    offset_ray_origin(p, e, n, w),
                );
                assert_eq!(
                    x.to_array().map(f64::to_bits),
                    y.to_array().map(f64::to_bits)
                );
            }
        }
    }

    #[test]
    fn offset_leaves_to_the_side_of_w() {
        let p = DVec3::new(1.0, 2.0, 3.0);
        let err = DVec3::splat(1e-12);
        let n = DVec3::Z;
        assert!(offset_ray_origin(p, err, n, DVec3::Z).z > 3.0);
        assert!(offset_ray_origin(p, err, n, -DVec3::Z).z < 3.0);
    }
}
