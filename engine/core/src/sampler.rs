//! Samplers for pixel positions, light samples and occlusion directions.
//!
//! Every value is a pure function of (seed, pixel, sample, dimension), so images never depend
//! on thread count or scheduling. A sample's numbers are drawn in *dimension sets* of 1 to 4
//! numbers (a pixel position is one 2-d set, a cube-light point one 3-d set); each set is
//! stratified across the samples of a pixel, and sets are independent of each other.
//!
//! - [`SamplerKind::Independent`]: today's behaviour, exactly: the counter-based
//!   [`SampleStream`], one dimension per number.
//! - [`SamplerKind::Stratified`]: jittered strata. A set of `d` numbers over `n` samples uses
//!   `k^d >= n` cells (`k = ceil(n^(1/d))`); sample `s` takes cell `pi(s)` of a hashed random
//!   permutation `pi`, jittered inside it. Each sample is uniform on its own (unbiased) and no
//!   two samples share a cell; when `n = k^d` this is plain jittered sampling.
//! - [`SamplerKind::Sobol`]: Owen-scrambled Sobol points (Burley 2020, crate `sobol_burley`),
//!   seeded per (seed, pixel, dimension set): consecutive sample indices continue the same
//!   sequence, so progressive passes keep improving the net. At most 2^16 samples per pixel.
//!
//! Stratification is over a [`SampleSet`]: `count` samples starting at global index `first`.
//! A progressive pass is its own set (stratified) or the next stretch of the sequence (Sobol).

use serde::{Deserialize, Serialize};

use crate::sampling::{SampleStream, mix64};

/// Which sampler draws pixel, light and occlusion samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum SamplerKind {
    /// Independent uniform random numbers (the original behaviour).
    #[default]
    Independent,
    /// Jittered strata, one stratification per dimension set.
    Stratified,
    /// Owen-scrambled Sobol (Burley).
    Sobol,
}

impl SamplerKind {
    /// Every kind, in a fixed order.
    pub const ALL: [Self; 3] = [Self::Independent, Self::Stratified, Self::Sobol];

    /// Lower-case name, as on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Independent => "independent",
            Self::Stratified => "stratified",
            Self::Sobol => "sobol",
        }
    }

    /// Parses a lower-case name.
    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("unknown sampler `{s}`; use independent, stratified or sobol"))
    }
}

impl std::fmt::Display for SamplerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Largest number of samples a Sobol pixel can take (`sobol_burley`'s sequence length).
pub const MAX_SOBOL_SAMPLES: u32 = 1 << 16;

/// The samples of each pixel that one run takes: `count` samples with global indices
/// `first..first + count`. Engines insert it as a resource for the tile stages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleSet {
    /// Sampler.
    pub kind: SamplerKind,
    /// Seed of every stream.
    pub seed: u64,
    /// Global index of the first sample.
    pub first: u32,
    /// Samples per pixel in this set.
    pub count: u32,
}

impl SampleSet {
    /// The sampler for local sample `s` (`0..count`) of `pixel` (row-major index), positioned
    /// at the camera's dimensions (the first 2-d set).
    #[inline]
    #[must_use]
    pub fn sampler(&self, pixel: u64, s: u32) -> Sampler {
        let index = self.first.wrapping_add(s);
        Sampler {
            set: *self,
            pixel,
            local: s,
            stream: SampleStream::new(self.seed, pixel, index),
            next_set: 0,
        }
    }
}

/// The numbers of one (pixel, sample): draw them with [`Sampler::next_2d`] and
/// [`Sampler::next_3d`].
#[derive(Clone, Debug)]
pub struct Sampler {
    set: SampleSet,
    pixel: u64,
    local: u32,
    /// Independent numbers (and jitter for stratified cells).
    stream: SampleStream,
    /// Index of the next dimension set.
    next_set: u32,
}

impl Sampler {
    /// Skips the camera's 2-d set (dimensions 0 and 1): where shading starts.
    #[inline]
    #[must_use]
    pub fn after_camera(mut self) -> Self {
        self.stream = self.stream.at_dimension(2);
        self.next_set = 1;
        self
    }

    /// Two numbers in [0, 1) (one 2-d set).
    #[inline]
    pub fn next_2d(&mut self) -> [f64; 2] {
        let v = self.next_set_of::<2>();
        [v[0], v[1]]
    }

    /// Three numbers in [0, 1) (one 3-d set).
    #[inline]
    pub fn next_3d(&mut self) -> [f64; 3] {
        self.next_set_of::<3>()
    }

    fn next_set_of<const D: usize>(&mut self) -> [f64; D] {
        let set_index = self.next_set;
        self.next_set += 1;
        let mut out = [0.0; D];
        match self.set.kind {
            SamplerKind::Independent => {
                for v in &mut out {
                    *v = self.stream.next_f64();
                }
            }
            SamplerKind::Stratified => {
                let n = self.set.count.max(1);
                let k = cells_per_axis(n, D as u32);
                let cells = k.pow(D as u32);
                let key = mix64(
                    self.set.seed
                        ^ mix64(
                            self.pixel ^ 0x5a17_u64.wrapping_mul(u64::from(self.set.first) + 1),
                        )
                        ^ mix64(u64::from(set_index).wrapping_add(0xc0ff_ee00)),
                );
                let mut cell = permute(self.local, cells, key as u32);
                for v in &mut out {
                    let digit = cell % k;
                    cell /= k;
                    let jitter = self.stream.next_f64();
                    *v = ((f64::from(digit) + jitter) / f64::from(k)).min(ONE_BELOW);
                }
            }
            SamplerKind::Sobol => {
                let seed =
                    mix64(self.set.seed ^ mix64(self.pixel.wrapping_add(0x50b0_1000_0000_0001)))
                        ^ mix64(u64::from(set_index).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0x0b01);
                let index = self.set.first.wrapping_add(self.local) % MAX_SOBOL_SAMPLES;
                let p = sobol_burley::sample_4d(index, 0, (seed ^ (seed >> 32)) as u32);
                // Sobol points are f32 (24 bits); one extra hashed bit-fill keeps them off the
                // f32 lattice without moving them out of their Sobol cell (< 2^-24).
                let fill = self.stream.next_f64() * (1.0 / f64::from(1u32 << 24));
                for (v, x) in out.iter_mut().zip(p) {
                    *v = (f64::from(x) + fill).min(ONE_BELOW);
                }
            }
        }
        out
    }
}

const ONE_BELOW: f64 = 1.0 - f64::EPSILON / 2.0;

/// Smallest `k` with `k^d >= n`.
fn cells_per_axis(n: u32, d: u32) -> u32 {
    let mut k = (f64::from(n).powf(1.0 / f64::from(d))).floor().max(1.0) as u32;
    while u64::from(k).pow(d) < u64::from(n) {
        k += 1;
    }
    k
}

/// Kensler's hashed permutation of `0..len` (Correlated Multi-Jittered Sampling, 2013):
/// element `i` of the permutation keyed by `p`, by cycle-walking.
fn permute(mut i: u32, len: u32, p: u32) -> u32 {
    if len <= 1 {
        return 0;
    }
    let mut w = len - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170_893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | p >> 27);
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < len {
            break;
        }
    }
    (i.wrapping_add(p)) % len
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(kind: SamplerKind, count: u32) -> SampleSet {
        SampleSet {
            kind,
            seed: 11,
            first: 0,
            count,
        }
    }

    #[test]
    fn independent_is_the_sample_stream() {
        let s = set(SamplerKind::Independent, 4);
        let mut a = s.sampler(77, 3);
        let mut b = SampleStream::new(11, 77, 3);
        let p = a.next_2d();
        assert_eq!(p, [b.next_f64(), b.next_f64()]);
        let mut a = s.sampler(77, 3).after_camera();
        let mut b = SampleStream::new(11, 77, 3).at_dimension(2);
        assert_eq!(a.next_3d(), [b.next_f64(), b.next_f64(), b.next_f64()]);
    }

    #[test]
    fn permutation_is_a_bijection() {
        for len in [1u32, 2, 3, 7, 16, 27, 100, 1000] {
            let mut seen = vec![false; len as usize];
            for i in 0..len {
                let j = permute(i, len, 0x1234_5678 ^ len);
                assert!(!seen[j as usize], "len {len}");
                seen[j as usize] = true;
            }
        }
    }

    #[test]
    fn stratified_fills_distinct_cells() {
        for n in [4u32, 9, 16, 10] {
            let s = set(SamplerKind::Stratified, n);
            let k = cells_per_axis(n, 2);
            let mut cells = std::collections::HashSet::new();
            for i in 0..n {
                let [x, y] = s.sampler(5, i).next_2d();
                assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
                let c = ((x * f64::from(k)) as u32, (y * f64::from(k)) as u32);
                assert!(cells.insert(c), "n {n}: cell {c:?} twice");
            }
        }
    }

    #[test]
    fn every_sampler_is_deterministic_and_in_range() {
        for kind in SamplerKind::ALL {
            let s = set(kind, 16);
            for i in 0..16 {
                let mut a = s.sampler(9, i).after_camera();
                let mut b = s.sampler(9, i).after_camera();
                for _ in 0..100 {
                    let (x, y) = (a.next_3d(), b.next_3d());
                    assert_eq!(x, y);
                    assert!(x.iter().all(|v| (0.0..1.0).contains(v)), "{kind}: {x:?}");
                }
            }
        }
    }

    #[test]
    fn sobol_and_stratified_integrate_a_disk_better_than_random() {
        // Fraction of the unit square inside a quarter disk of radius 0.8: pi * 0.64 / 4.
        let exact = std::f64::consts::PI * 0.64 / 4.0;
        let rmse = |kind| {
            let n = 64;
            let mut sq = 0.0;
            let pixels = 400;
            for pixel in 0..pixels {
                let s = set(kind, n);
                let mut hits = 0;
                for i in 0..n {
                    let [x, y] = s.sampler(pixel, i).next_2d();
                    hits += u32::from(x * x + y * y < 0.64);
                }
                let e = f64::from(hits) / f64::from(n) - exact;
                sq += e * e;
            }
            (sq / pixels as f64).sqrt()
        };
        let (ind, st, so) = (
            rmse(SamplerKind::Independent),
            rmse(SamplerKind::Stratified),
            rmse(SamplerKind::Sobol),
        );
        // Random: sqrt(p (1 - p) / 64) = 0.059; jittered: O(n^-3/4).
        assert!(ind > 0.045 && ind < 0.075, "independent {ind}");
        assert!(st < 0.5 * ind, "stratified {st} vs {ind}");
        assert!(so < 0.5 * ind, "sobol {so} vs {ind}");
    }
}
