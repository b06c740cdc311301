//! The BSDF contract: what every BSDF's `sample`, `eval` and `pdf` must do together, checked
//! with Mitsuba's chi-square goodness-of-fit test of the sampled directions against `pdf`.
//!
//! This crate does not depend on the BSDFs it tests: a test wraps its BSDF in
//! [`BsdfUnderTest`] (three methods, directions in the local shading frame, `z` along the
//! normal, Mitsuba's conventions: `eval` includes `|cos wo|`, a sample's weight is
//! `eval / pdf`, a delta lobe's pdf is the probability of choosing it).
//!
//! For each case (a BSDF and an incident direction `wi`), from `samples` draws with a
//! deterministic generator:
//!
//! 1. **Samples are sane**: unit `wo`, finite positive `pdf` (at most 1 for a delta lobe),
//!    finite non-negative weight and positive `eta`.
//! 2. **They agree with `pdf` and `eval`** (smooth lobes): `pdf(wi, wo)` is the sample's
//!    `pdf`, and `eval(wi, wo)` its `weight * pdf`, to a relative `1e-6`.
//! 3. **They follow `pdf`** (Pearson's chi-square): cells are the bins of a
//!    (`cos theta`, `phi`) histogram of the sphere for smooth samples, one cell per distinct
//!    delta direction, and one for failed draws. Expected counts come from integrating `pdf`
//!    over each bin by adaptive Simpson, from each delta direction's reported probability,
//!    and from the remaining mass; cells expected to hold fewer than 5 are pooled. A case
//!    fails below the significance level (0.01) after Sidak's correction for the number of
//!    cases, `1 - (1 - 0.01)^(1 / cases)`.
//! 4. **Energy** ([`BsdfContract::conserves_energy`]): the mean of `weight * eta^2` (the
//!    throughput that radiance transport's `1 / eta^2` scaling leaves) is at most 1, up to 4
//!    standard errors.
//!
//! Per BSDF, on random pairs of directions: `eval` and `pdf` are finite and non-negative,
//! `pdf > 0` wherever `eval > 0` (else the sampler misses light), and with
//! [`BsdfContract::reciprocal`], `eval(wi, wo) |wi.z| = eval(wo, wi) |wo.z|`.
//!
//! ```ignore
//! BsdfContract::new()
//!     .case("diffuse", Wrap(diffuse), &[DVec3::Z, grazing])
//!     .reciprocal()
//!     .conserves_energy()
//!     .run();
//! ```

pub mod stats;

use std::f64::consts::PI;
use std::fmt::Write as _;

use rayon::prelude::*;
use raystage_core::{DVec2, DVec3, Rgb};

use stats::{Rng, chi_square, integrate};

/// One sampled direction, as the BSDF under test reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampled {
    /// Direction (local, unit).
    pub wo: DVec3,
    /// Solid-angle density, or for a delta lobe the probability of choosing it.
    pub pdf: f64,
    /// `eval / pdf`, or a delta lobe's throughput over its probability.
    pub weight: Rgb,
    /// Relative index of refraction crossed (1 for a reflection).
    pub eta: f64,
    /// Drawn from a delta lobe.
    pub delta: bool,
}

/// The BSDF interface the contract checks, at one shading point.
pub trait BsdfUnderTest: Sync {
    /// Samples `wo` from `wi` with uniform numbers `u1` (lobe) and `u2` (direction).
    fn sample(&self, wi: DVec3, u1: f64, u2: DVec2) -> Option<Sampled>;
    /// `f(wi, wo) |cos wo|` of the smooth lobes.
    fn eval(&self, wi: DVec3, wo: DVec3) -> Rgb;
    /// Solid-angle density of the smooth lobes' sampling.
    fn pdf(&self, wi: DVec3, wo: DVec3) -> f64;
}

struct Case<'a> {
    name: String,
    bsdf: Box<dyn BsdfUnderTest + 'a>,
    wis: Vec<DVec3>,
    reciprocal: bool,
    energy: bool,
}

/// The outcome of one (case, incident direction) test.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// The case's name and `wi`.
    pub what: String,
    /// The chi-square test's p-value.
    pub p_value: f64,
    /// Its statistic and degrees of freedom.
    pub statistic: f64,
    /// Degrees of freedom after pooling.
    pub dof: usize,
    /// Mean `weight * eta^2` per channel over all draws (failures count 0).
    pub mean_weight: Rgb,
}

/// The contract over a list of cases: build it with [`BsdfContract::new`] and
/// [`BsdfContract::case`], then [`BsdfContract::run`] it from a `#[test]`.
pub struct BsdfContract<'a> {
    cases: Vec<Case<'a>>,
    samples: usize,
    bins: (usize, usize),
    significance: f64,
    seed: u64,
}

impl Default for BsdfContract<'_> {
    fn default() -> Self {
        Self::new()
    }
}

impl<'a> BsdfContract<'a> {
    /// No cases yet; 10^6 samples per case, 20 x 40 bins of (`cos theta`, `phi`),
    /// significance 0.01.
    #[must_use]
    pub fn new() -> Self {
        Self {
            cases: Vec::new(),
            samples: 1_000_000,
            bins: (20, 40),
            significance: 0.01,
            seed: 0x5eed,
        }
    }

    /// Adds `bsdf`, tested from each direction of `wis` (normalised here).
    #[must_use]
    pub fn case(mut self, name: &str, bsdf: impl BsdfUnderTest + 'a, wis: &[DVec3]) -> Self {
        self.cases.push(Case {
            name: name.to_owned(),
            bsdf: Box::new(bsdf),
            wis: wis.iter().map(|w| w.normalize()).collect(),
            reciprocal: false,
            energy: false,
        });
        self
    }

    /// The last case's BSDF is reciprocal: checks `f(wi, wo) = f(wo, wi)`.
    #[must_use]
    pub fn reciprocal(mut self) -> Self {
        if let Some(c) = self.cases.last_mut() {
            c.reciprocal = true;
        }
        self
    }

    /// The last case's BSDF reflects and transmits at most what arrives: checks the mean
    /// weight.
    #[must_use]
    pub fn conserves_energy(mut self) -> Self {
        if let Some(c) = self.cases.last_mut() {
            c.energy = true;
        }
        self
    }

    /// Samples per case and incident direction (default 10^6).
    #[must_use]
    pub fn samples(mut self, n: usize) -> Self {
        self.samples = n;
        self
    }

    /// Histogram resolution in `cos theta` and `phi` (default 20 x 40).
    #[must_use]
    pub fn bins(mut self, cos_theta: usize, phi: usize) -> Self {
        self.bins = (cos_theta.max(1), phi.max(1));
        self
    }

    /// Runs every check; panics listing every failure, else returns the outcomes.
    #[track_caller]
    pub fn run(self) -> Vec<Outcome> {
        match self.try_run() {
            Ok(o) => o,
            Err(e) => panic!("BSDF contract failed:\n{e}"),
        }
    }

    /// Runs every check: the outcomes, or a description of every failure.
    pub fn try_run(self) -> Result<Vec<Outcome>, String> {
        let tests: usize = self.cases.iter().map(|c| c.wis.len()).sum();
        let alpha = 1.0 - (1.0 - self.significance).powf(1.0 / tests.max(1) as f64);
        let jobs: Vec<(usize, usize)> = self
            .cases
            .iter()
            .enumerate()
            .flat_map(|(i, c)| (0..c.wis.len()).map(move |j| (i, j)))
            .collect();
        let results: Vec<Result<Outcome, String>> = jobs
            .par_iter()
            .map(|&(i, j)| self.run_one(i, j, alpha))
            .collect();
        let mut failures = String::new();
        for (i, c) in self.cases.iter().enumerate() {
            if let Err(e) = pairs_check(c, self.seed ^ (i as u64) << 32) {
                let _ = writeln!(failures, "{}: {e}", c.name);
            }
        }
        let mut outcomes = Vec::new();
        for r in results {
            match r {
                Ok(o) => outcomes.push(o),
                Err(e) => {
                    let _ = writeln!(failures, "{e}");
                }
            }
        }
        for o in &outcomes {
            eprintln!(
                "{}: chi2 {:.1} on {} dof, p = {:.4}, mean weight {:.4}",
                o.what, o.statistic, o.dof, o.p_value, o.mean_weight
            );
        }
        if failures.is_empty() {
            Ok(outcomes)
        } else {
            let _ = write!(
                failures,
                "(significance per case {alpha:.3e}, {tests} cases)"
            );
            Err(failures)
        }
    }

    fn run_one(&self, i: usize, j: usize, alpha: f64) -> Result<Outcome, String> {
        let case = &self.cases[i];
        let wi = case.wis[j];
        let what = format!("{} from wi = {wi:.6}", case.name);
        let fail = |m: String| format!("{what}: {m}");
        let (nt, np) = self.bins;
        let n_bins = nt * np;
        let mut observed = vec![0.0; n_bins];
        // Delta directions: (wo, pdf, count).
        let mut deltas: Vec<(DVec3, f64, f64)> = Vec::new();
        let mut failed = 0.0;
        let (mut sum, mut sum2) = (Rgb::ZERO, Rgb::ZERO);
        let mut rng = Rng::new(self.seed ^ ((i as u64) << 32) ^ j as u64);
        for _ in 0..self.samples {
            let u1 = rng.uniform();
            let u2 = DVec2::new(rng.uniform(), rng.uniform());
            let Some(s) = case.bsdf.sample(wi, u1, u2) else {
                failed += 1.0;
                continue;
            };
            check_sample(case.bsdf.as_ref(), wi, u1, u2, &s).map_err(fail)?;
            let w = s.weight * (s.eta * s.eta);
            sum += w;
            sum2 += w * w;
            if s.delta {
                match deltas.iter_mut().find(|d| (d.0 - s.wo).length() < 1e-9) {
                    Some(d) if (d.1 - s.pdf).abs() <= 1e-9 * d.1 => d.2 += 1.0,
                    Some(d) => {
                        return Err(fail(format!(
                            "delta direction {:.6} has pdf {} and {}",
                            s.wo, d.1, s.pdf
                        )));
                    }
                    None => deltas.push((s.wo, s.pdf, 1.0)),
                }
            } else {
                observed[bin_of(s.wo, nt, np)] += 1.0;
            }
        }
        let n = self.samples as f64;
        let mut expected = expected_counts(case.bsdf.as_ref(), wi, nt, np, n);
        let smooth_mass: f64 = expected.iter().sum::<f64>() / n;
        let delta_mass: f64 = deltas.iter().map(|d| d.1).sum();
        if smooth_mass + delta_mass > 1.0 + 1e-4 {
            return Err(fail(format!(
                "the pdf integrates to {smooth_mass} and the delta directions' probabilities sum to {delta_mass}: more than 1"
            )));
        }
        for d in &deltas {
            observed.push(d.2);
            expected.push(d.1 * n);
        }
        observed.push(failed);
        expected.push(((1.0 - smooth_mass - delta_mass) * n).max(0.0));
        let chi = chi_square(&observed, &expected, 5.0).map_err(fail)?;
        let mean = sum / n;
        if chi.p_value < alpha {
            return Err(fail(format!(
                "chi-square {:.1} on {} dof: p = {:.3e} < {alpha:.3e}; worst cells: {}",
                chi.statistic,
                chi.dof,
                chi.p_value,
                worst_cells(&observed, &expected, nt, np)
            )));
        }
        if case.energy {
            let var = (sum2 / n - mean * mean).max(Rgb::ZERO);
            let limit = Rgb::ONE + 1e-9 + 4.0 * (var / n).powf(0.5);
            if mean.cmpgt(limit).any() {
                return Err(fail(format!(
                    "mean weight * eta^2 {mean:.6} exceeds 1 (limit {limit:.6})"
                )));
            }
        }
        Ok(Outcome {
            what,
            p_value: chi.p_value,
            statistic: chi.statistic,
            dof: chi.dof,
            mean_weight: mean,
        })
    }
}

fn check_sample(
    bsdf: &dyn BsdfUnderTest,
    wi: DVec3,
    u1: f64,
    u2: DVec2,
    s: &Sampled,
) -> Result<(), String> {
    let at = || format!("sample(u1 = {u1}, u2 = {u2}) gave {s:?}");
    if !(s.wo.is_finite() && (s.wo.length() - 1.0).abs() < 1e-9) {
        return Err(format!("{}: wo is not a unit vector", at()));
    }
    if !(s.pdf > 0.0 && s.pdf.is_finite()) || (s.delta && s.pdf > 1.0 + 1e-12) {
        return Err(format!("{}: bad pdf", at()));
    }
    if !(s.weight.is_finite() && s.weight.min_element() >= 0.0) {
        return Err(format!("{}: bad weight", at()));
    }
    if !(s.eta > 0.0 && s.eta.is_finite()) {
        return Err(format!("{}: bad eta", at()));
    }
    if s.delta {
        return Ok(());
    }
    let pdf = bsdf.pdf(wi, s.wo);
    if !((pdf - s.pdf).abs() <= 1e-6 * pdf.max(s.pdf)) {
        return Err(format!("{}: pdf(wi, wo) = {pdf}", at()));
    }
    let eval = bsdf.eval(wi, s.wo);
    let want = s.weight * s.pdf;
    let scale = eval.max(want).max_element();
    if !((eval - want).abs().max_element() <= 1e-6 * scale) {
        return Err(format!(
            "{}: eval(wi, wo) = {eval}, weight * pdf = {want}",
            at()
        ));
    }
    Ok(())
}

/// The (`cos theta`, `phi`) bin of a direction: `cos theta` in `[-1, 1]` over `nt` rows,
/// `phi` in `[-pi, pi]` over `np` columns.
fn bin_of(w: DVec3, nt: usize, np: usize) -> usize {
    let t = ((w.z.clamp(-1.0, 1.0) + 1.0) * 0.5 * nt as f64) as usize;
    let p = ((w.y.atan2(w.x) + PI) / (2.0 * PI) * np as f64) as usize;
    t.min(nt - 1) * np + p.min(np - 1)
}

fn direction(c: f64, phi: f64) -> DVec3 {
    let s = (1.0 - c * c).max(0.0).sqrt();
    DVec3::new(s * phi.cos(), s * phi.sin(), c)
}

/// `n` times the integral of `pdf` over each bin (solid angle is `d cos theta d phi`).
fn expected_counts(bsdf: &dyn BsdfUnderTest, wi: DVec3, nt: usize, np: usize, n: f64) -> Vec<f64> {
    let (dc, dp) = (2.0 / nt as f64, 2.0 * PI / np as f64);
    // A hundredth of a count per bin: far below the counts' noise, and below one count
    // summed over the sphere (the failed draws' cell gets what the bins leave).
    let tol = 0.01 / n.max(1.0);
    (0..nt * np)
        .into_par_iter()
        .map(|b| {
            let (t, p) = (b / np, b % np);
            let (c0, p0) = (-1.0 + dc * t as f64, -PI + dp * p as f64);
            let row = |c: f64| {
                integrate(
                    &|phi| bsdf.pdf(wi, direction(c, phi)),
                    p0,
                    p0 + dp,
                    tol / dc,
                    4,
                    18,
                )
            };
            n * integrate(&row, c0, c0 + dc, tol, 4, 18)
        })
        .collect()
}

/// The cells that contribute most to the statistic, for the failure message.
fn worst_cells(observed: &[f64], expected: &[f64], nt: usize, np: usize) -> String {
    let mut terms: Vec<(f64, usize)> = observed
        .iter()
        .zip(expected)
        .enumerate()
        .map(|(i, (o, e))| ((o - e) * (o - e) / e.max(1e-300), i))
        .collect();
    terms.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut out = String::new();
    for &(_, i) in terms.iter().take(4) {
        let place = if i < nt * np {
            format!("bin (cos {}, phi {})", i / np, i % np)
        } else if i + 1 == observed.len() {
            "failed draws".to_owned()
        } else {
            format!("delta direction {}", i - nt * np)
        };
        let _ = write!(
            out,
            "{place}: {} seen, {:.1} expected; ",
            observed[i], expected[i]
        );
    }
    out
}

/// Checks on random pairs of directions (uniform on the sphere).
fn pairs_check(case: &Case<'_>, seed: u64) -> Result<(), String> {
    let mut rng = Rng::new(seed);
    let mut uniform = || {
        let z = 1.0 - 2.0 * rng.uniform();
        direction(z, 2.0 * PI * rng.uniform() - PI)
    };
    for _ in 0..20_000 {
        let (wi, wo) = (uniform(), uniform());
        let (f, pdf) = (case.bsdf.eval(wi, wo), case.bsdf.pdf(wi, wo));
        if !(f.is_finite() && f.min_element() >= 0.0 && pdf.is_finite() && pdf >= 0.0) {
            return Err(format!("eval {f} / pdf {pdf} at wi = {wi}, wo = {wo}"));
        }
        if f.max_element() > 0.0 && !(pdf > 0.0) {
            return Err(format!(
                "eval {f} > 0 but pdf 0 at wi = {wi}, wo = {wo}: sampling never finds it"
            ));
        }
        if case.reciprocal {
            let a = f * wi.z.abs();
            let b = case.bsdf.eval(wo, wi) * wo.z.abs();
            if !((a - b).abs().max_element() <= 1e-9 * a.max(b).max_element()) {
                return Err(format!(
                    "not reciprocal at wi = {wi}, wo = {wo}: f = {} one way, {} the other",
                    a / (wi.z * wo.z).abs(),
                    b / (wi.z * wo.z).abs()
                ));
            }
        }
    }
    Ok(())
}
