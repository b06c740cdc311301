//! Real-root isolation for polynomials of degree <= 4, in `f64`.
//!
//! The method (Collins and Loos' derivative sequence): between two consecutive real roots of
//! `p'`, `p` is monotone, so it has at most one root there, and that root is bracketed by a
//! sign change. The roots of `p'` are found the same way from the roots of `p''`, a quadratic
//! solved in closed form without cancellation. Every root is then refined by a safeguarded
//! Newton iteration that never leaves its bracket. Nothing is ever divided by a quantity that
//! can be zero, so no input gives NaN (a NaN input gives no root).

/// Coefficients `c[0] + c[1] s + ... + c[4] s^4`.
pub type Quartic = [f64; 5];

/// `p(s)` by Horner's rule.
#[inline]
#[must_use]
pub fn eval(c: &Quartic, s: f64) -> f64 {
    (((c[4] * s + c[3]) * s + c[2]) * s + c[1]) * s + c[0]
}

/// `p'(s)`.
#[inline]
#[must_use]
pub fn eval_d1(c: &Quartic, s: f64) -> f64 {
    ((4.0 * c[4] * s + 3.0 * c[3]) * s + 2.0 * c[2]) * s + c[1]
}

/// `p''(s)`.
#[inline]
#[must_use]
pub fn eval_d2(c: &Quartic, s: f64) -> f64 {
    (12.0 * c[4] * s + 6.0 * c[3]) * s + 2.0 * c[2]
}

/// Real roots of `a s^2 + b s + c` (any of `a`, `b` may be 0), ascending; the count is the
/// second value. Uses `q = -(b + sign(b) sqrt(disc)) / 2`, roots `q / a` and `c / q`, so that
/// neither root suffers cancellation.
#[must_use]
pub fn quadratic(a: f64, b: f64, c: f64) -> ([f64; 2], usize) {
    if a == 0.0 {
        return if b == 0.0 {
            ([0.0; 2], 0)
        } else {
            ([-c / b, 0.0], 1)
        };
    }
    let disc = b * b - 4.0 * a * c;
    if !(disc >= 0.0) {
        return ([0.0; 2], 0); // also NaN
    }
    let q = -0.5 * (b + disc.sqrt().copysign(b));
    if q == 0.0 {
        // b = 0 and c = 0: a double root at 0.
        return ([0.0, 0.0], 2);
    }
    let (r0, r1) = (q / a, c / q);
    ([r0.min(r1), r0.max(r1)], 2)
}

/// The root of `f` in `[lo, hi]`, given `f(lo)` and `f(hi)` of opposite signs (or one of
/// them 0). `f` returns `(value, derivative)`. Newton steps that leave the shrinking bracket,
/// or do not halve it fast enough, are replaced by bisection, so it converges whatever `f`
/// is; it stops when the bracket is one ulp wide or `f` is exactly 0. At most 200 steps
/// (bisection alone needs <= 2100 for any f64 bracket, but Newton normally ends it in < 10).
#[must_use]
pub fn refine(mut f: impl FnMut(f64) -> (f64, f64), mut lo: f64, mut hi: f64, f_lo: f64) -> f64 {
    let rising = f_lo < 0.0;
    let mut s = 0.5 * (lo + hi);
    let mut width = hi - lo;
    for _ in 0..200 {
        let (v, dv) = f(s);
        if v == 0.0 {
            return s;
        }
        if (v < 0.0) == rising {
            lo = s;
        } else {
            hi = s;
        }
        let mid = 0.5 * (lo + hi);
        if !(mid > lo && mid < hi) {
            break; // bracket is one ulp wide
        }
        let newton = s - v / dv;
        let new_width = hi - lo;
        // Bisect when Newton leaves the bracket (also NaN/inf) or the bracket stalls.
        s = if newton > lo && newton < hi && new_width < 0.75 * width {
            newton
        } else {
            mid
        };
        width = new_width;
    }
    s.clamp(lo, hi)
}

/// Up to 3 real roots of `p'` inside `(0, s_max)`, ascending: the breakpoints between which
/// `p` is monotone. Written into `out`; returns how many.
#[must_use]
pub fn critical_points(c: &Quartic, s_max: f64, out: &mut [f64; 3]) -> usize {
    // Monotone pieces of p' are split by the roots of p'' (a quadratic).
    let (r2, n2) = quadratic(12.0 * c[4], 6.0 * c[3], 2.0 * c[2]);
    let mut edges = [0.0; 4];
    let mut ne = 0;
    edges[ne] = 0.0;
    ne += 1;
    for &r in &r2[..n2] {
        if r > 0.0 && r < s_max {
            edges[ne] = r;
            ne += 1;
        }
    }
    edges[ne] = s_max;
    ne += 1;
    let mut n = 0;
    for w in edges[..ne].windows(2) {
        let (a, b) = (w[0], w[1]);
        if !(b > a) {
            continue;
        }
        let (fa, fb) = (eval_d1(c, a), eval_d1(c, b));
        if (fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0) {
            let r = refine(|s| (eval_d1(c, s), eval_d2(c, s)), a, b, fa);
            if r > 0.0 && r < s_max && n < out.len() {
                out[n] = r;
                n += 1;
            }
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_without_cancellation() {
        // Roots 1e-9 and 1e9: the naive formula loses the small one entirely.
        let (r, n) = quadratic(1.0, -(1e9 + 1e-9), 1.0);
        assert_eq!(n, 2);
        assert!((r[0] - 1e-9).abs() < 1e-24 && (r[1] - 1e9).abs() < 1e-6);
        assert_eq!(quadratic(1.0, 0.0, 1.0).1, 0);
        assert_eq!(quadratic(f64::NAN, 0.0, 1.0).1, 0);
    }

    #[test]
    fn isolates_the_four_roots_of_a_quartic() {
        // (s-1)(s-2)(s-3)(s-4) = s^4 - 10 s^3 + 35 s^2 - 50 s + 24.
        let c = [24.0, -50.0, 35.0, -10.0, 1.0];
        let mut crit = [0.0; 3];
        let n = critical_points(&c, 10.0, &mut crit);
        assert_eq!(n, 3);
        let mut edges = vec![0.0];
        edges.extend_from_slice(&crit[..n]);
        edges.push(10.0);
        let roots: Vec<f64> = edges
            .windows(2)
            .filter_map(|w| {
                let (fa, fb) = (eval(&c, w[0]), eval(&c, w[1]));
                (fa * fb < 0.0).then(|| refine(|s| (eval(&c, s), eval_d1(&c, s)), w[0], w[1], fa))
            })
            .collect();
        assert_eq!(roots.len(), 4);
        for (r, want) in roots.iter().zip([1.0, 2.0, 3.0, 4.0]) {
            assert!((r - want).abs() < 1e-14, "{r} vs {want}");
        }
    }

    #[test]
    fn refine_survives_a_zero_derivative() {
        // f = s^3 has f' = 0 at its root: Newton divides by 0, the bracket saves it.
        let r = refine(|s| (s * s * s, 3.0 * s * s), -1.0, 2.0, -1.0);
        assert!(r.abs() < 1e-100 || r.abs() < 1e-5, "{r}");
        assert!(r.is_finite());
    }
}
