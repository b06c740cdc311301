//! The statistics the BSDF contract needs: a deterministic generator, adaptive Simpson
//! integration, and Pearson's chi-square test with pooling of sparse cells.

/// SplitMix64 (Steele et al. 2014): tiny, fast, and good enough for a test's samples.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform number in `[0, 1)` (53 random bits).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// `integral_a^b f` by adaptive Simpson, to about `tol` absolute, starting from `pieces`
/// equal parts (so that a narrow peak inside one is seen) and halving at most `depth` times.
pub fn integrate(
    f: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
    tol: f64,
    pieces: usize,
    depth: u32,
) -> f64 {
    let h = (b - a) / pieces as f64;
    let mut sum = 0.0;
    for i in 0..pieces {
        let x0 = a + h * i as f64;
        let x1 = if i + 1 == pieces { b } else { x0 + h };
        let (f0, f1, fm) = (f(x0), f(x1), f(0.5 * (x0 + x1)));
        let whole = (x1 - x0) / 6.0 * (f0 + 4.0 * fm + f1);
        sum += simpson(f, x0, x1, f0, fm, f1, whole, tol / pieces as f64, depth);
    }
    sum
}

#[allow(clippy::too_many_arguments)]
fn simpson(
    f: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fm: f64,
    fb: f64,
    whole: f64,
    tol: f64,
    depth: u32,
) -> f64 {
    let m = 0.5 * (a + b);
    let (lm, rm) = (0.5 * (a + m), 0.5 * (m + b));
    let (flm, frm) = (f(lm), f(rm));
    let left = (m - a) / 6.0 * (fa + 4.0 * flm + fm);
    let right = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
    let diff = left + right - whole;
    if depth == 0 || diff.abs() <= 15.0 * tol {
        // Richardson extrapolation of the two estimates.
        return left + right + diff / 15.0;
    }
    simpson(f, a, m, fa, flm, fm, left, 0.5 * tol, depth - 1)
        + simpson(f, m, b, fm, frm, fb, right, 0.5 * tol, depth - 1)
}

/// `ln Gamma(x)` for `x > 0`: Stirling's series after shifting `x` past 15.
pub fn ln_gamma(x: f64) -> f64 {
    let mut shift = 0.0;
    let mut x = x;
    while x < 15.0 {
        shift -= x.ln();
        x += 1.0;
    }
    let inv = 1.0 / x;
    let inv2 = inv * inv;
    let series =
        inv * (1.0 / 12.0 - inv2 * (1.0 / 360.0 - inv2 * (1.0 / 1260.0 - inv2 * (1.0 / 1680.0))));
    shift + (x - 0.5) * x.ln() - x + 0.5 * (std::f64::consts::TAU).ln() + series
}

/// The regularised upper incomplete gamma function `Q(a, x) = Gamma(a, x) / Gamma(a)`: the
/// probability that a chi-square variable of `2a` degrees of freedom exceeds `2x`.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if !(x > 0.0) {
        return 1.0;
    }
    let log_prefix = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        // P(a, x) = x^a e^-x / Gamma(a + 1) * sum_n x^n / ((a + 1) ... (a + n)).
        let (mut term, mut sum, mut n) = (1.0, 1.0, 0.0);
        while term > sum * 1e-16 && n < 1e6 {
            n += 1.0;
            term *= x / (a + n);
            sum += term;
        }
        (1.0 - (log_prefix - a.ln()).exp() * sum).max(0.0)
    } else {
        // Continued fraction of Gamma(a, x), evaluated by the modified Lentz method.
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        let mut i = 1.0;
        while i < 1e6 {
            let an = -i * (i - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
            i += 1.0;
        }
        (log_prefix.exp() * h).clamp(0.0, 1.0)
    }
}

/// The outcome of [`chi_square`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChiSquare {
    /// Pearson's statistic.
    pub statistic: f64,
    /// Degrees of freedom after pooling.
    pub dof: usize,
    /// The probability of a statistic at least this large if the counts follow the
    /// expectation (1 when nothing is left to test).
    pub p_value: f64,
}

/// Pearson's chi-square test of `observed` counts against `expected` ones (same total):
/// cells expected to hold fewer than `min_expected` are pooled, smallest first, until the
/// pool holds that many. `Err` when a cell expected to be empty is not.
pub fn chi_square(
    observed: &[f64],
    expected: &[f64],
    min_expected: f64,
) -> Result<ChiSquare, String> {
    let mut order: Vec<usize> = (0..expected.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pool_o, mut pool_e) = (0.0, 0.0);
    let (mut stat, mut cells) = (0.0, 0usize);
    for &i in &order {
        let (o, e) = (observed[i], expected[i]);
        if e <= 0.0 {
            if o > 0.0 {
                return Err(format!(
                    "{o} samples in cell {i}, where the pdf integrates to 0"
                ));
            }
        } else if e < min_expected || (pool_e > 0.0 && pool_e < min_expected) {
            pool_o += o;
            pool_e += e;
        } else {
            stat += (o - e) * (o - e) / e;
            cells += 1;
        }
    }
    if pool_e > 0.0 {
        stat += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
        cells += 1;
    }
    let dof = cells.saturating_sub(1);
    let p_value = if dof == 0 {
        1.0
    } else {
        gamma_q(0.5 * dof as f64, 0.5 * stat)
    };
    Ok(ChiSquare {
        statistic: stat,
        dof,
        p_value,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_function_and_chi_square_tails() {
        // Gamma(5) = 24, Gamma(1/2) = sqrt(pi).
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
        assert!((ln_gamma(0.5) - 0.5 * std::f64::consts::PI.ln()).abs() < 1e-13);
        // Two degrees of freedom: P(chi2 > x) = exp(-x / 2).
        for x in [0.1, 1.0, 3.0, 20.0] {
            assert!(
                (gamma_q(1.0, 0.5 * x) - (-0.5 * x).exp()).abs() < 1e-13,
                "{x}"
            );
        }
        // Tabulated 1% points: 10 dof at 23.209, 100 dof at 135.807.
        assert!((gamma_q(5.0, 0.5 * 23.209) - 0.01).abs() < 1e-5);
        assert!((gamma_q(50.0, 0.5 * 135.807) - 0.01).abs() < 1e-5);
        assert!(gamma_q(400.0, 400.0) > 0.4 && gamma_q(400.0, 400.0) < 0.6);
    }

    #[test]
    fn simpson_is_accurate_on_a_narrow_peak() {
        let f = |x: f64| 1.0 / (1e-6 + (x - 0.7) * (x - 0.7));
        let want = ((0.3f64 / 1e-3).atan() + (0.7f64 / 1e-3).atan()) / 1e-3;
        let got = integrate(&f, 0.0, 1.0, 1e-6, 8, 40);
        assert!((got / want - 1.0).abs() < 1e-8, "{got} vs {want}");
    }

    #[test]
    fn chi_square_pools_and_rejects() {
        let e = [100.0, 100.0, 2.0, 3.0];
        let ok = chi_square(&[98.0, 103.0, 2.0, 2.0], &e, 5.0).unwrap();
        assert_eq!(ok.dof, 2);
        assert!(ok.p_value > 0.5, "{ok:?}");
        let bad = chi_square(&[150.0, 50.0, 3.0, 2.0], &e, 5.0).unwrap();
        assert!(bad.p_value < 1e-6, "{bad:?}");
        assert!(chi_square(&[1.0, 0.0], &[0.0, 1.0], 5.0).is_err());
        let mut r = Rng::new(1);
        let mean = (0..10_000).map(|_| r.uniform()).sum::<f64>() / 1e4;
        assert!((mean - 0.5).abs() < 0.02);
    }
}
