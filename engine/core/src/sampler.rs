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
//!   `n = k_1 ... k_d` cells when `n` factors with no axis over twice another's count (every
//!   power of two; see `strata`), else `k^d >= n` cells (`k = ceil(n^(1/d))`); sample `s` takes
//!   cell `pi(s)` of a hashed random permutation `pi`, jittered inside it. Each sample is
//!   uniform on its own (unbiased) and no two samples share a cell; when every cell has a
//!   sample this is plain jittered sampling.
//! - [`SamplerKind::Sobol`]: Owen-scrambled Sobol points (Burley 2020, crate `sobol_burley`),
//!   seeded per (seed, pixel, dimension set): consecutive sample indices continue the same
//!   sequence, so progressive passes keep improving the net. At most 2^16 samples per pixel.
//!
//! Stratification is over a [`SampleSet`]: `count` samples starting at global index `first`.
//! A progressive pass is its own set (stratified) or the next stretch of the sequence (Sobol).
//!
//! ## Two randomisations ([`Randomisation::Paired`], the default)
//!
//! Stratified and Sobol samples are not independent, so their sample variance overestimates
//! the error of the pixel mean. With `Paired`, the samples of a pixel are two interleaved,
//! independently randomised patterns: global sample `g` belongs to *replicate* `g % 2` and is
//! point `g / 2` of that replicate's Sobol sequence (seeded per replicate), or one of its
//! stratified samples (each replicate stratifies its own samples of the set). The pixel mean is
//! the mean of all samples; the two replicate means are independent and identically
//! distributed (for an even count), so `(A - B)^2 / 4` is an unbiased estimate of the squared
//! error of the mean ([`SampleSet::replicate`] says which replicate a sample is in). Splitting `n`
//! samples into two patterns of `n / 2` costs a factor `2^(a - 1/2)` in error for an error
//! rate `n^-a` (about 1.2 for `a = 0.75`). `Single` is one randomised pattern (the best
//! samples; the error estimate is then only an upper bound). Independent samples ignore it.

use serde::{Deserialize, Serialize};

use crate::bundle::LANES;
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

/// How stratified and Sobol samples are randomised, and so how their error can be estimated
/// (independent samples are the same either way; see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum Randomisation {
    /// Two interleaved, independently randomised patterns (replicates): the spread of their
    /// means calibrates the error estimate.
    #[default]
    Paired,
    /// One randomised pattern: a little less error at equal samples, and the sample-variance
    /// error estimate is an upper bound.
    Single,
}

impl Randomisation {
    /// Both, in a fixed order.
    pub const ALL: [Self; 2] = [Self::Paired, Self::Single];

    /// Lower-case name, as on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Paired => "paired",
            Self::Single => "single",
        }
    }

    /// Parses a lower-case name.
    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("unknown randomisation `{s}`; use paired or single"))
    }
}

impl std::fmt::Display for Randomisation {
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
    /// One or two randomised patterns (stratified and Sobol only).
    pub randomisation: Randomisation,
}

impl SampleSet {
    /// Whether samples fall into two replicates (stratified or Sobol, [`Randomisation::Paired`]).
    #[inline]
    #[must_use]
    pub fn paired(&self) -> bool {
        self.kind != SamplerKind::Independent && self.randomisation == Randomisation::Paired
    }

    /// The replicate (0 or 1) of local sample `s`; always 0 unless [`Self::paired`].
    #[inline]
    #[must_use]
    pub fn replicate(&self, s: u32) -> usize {
        if self.paired() {
            (self.first.wrapping_add(s) % 2) as usize
        } else {
            0
        }
    }

    /// The sampler for local sample `s` (`0..count`) of `pixel` (row-major index), positioned
    /// at the camera's dimensions (the first 2-d set).
    #[inline]
    #[must_use]
    pub fn sampler(&self, pixel: u64, s: u32) -> Sampler {
        self.pixel(pixel).sampler(s)
    }

    /// The samplers of one pixel, with the pixel's share of the hashing done once.
    #[inline]
    #[must_use]
    pub fn pixel(&self, pixel: u64) -> PixelSampler {
        PixelSampler {
            set: *self,
            pixel,
            key: SampleStream::pixel_key(self.seed, pixel),
        }
    }
}

/// The samplers of one pixel ([`SampleSet::pixel`]): `sampler(s)` equals
/// `set.sampler(pixel, s)`.
#[derive(Clone, Copy, Debug)]
pub struct PixelSampler {
    set: SampleSet,
    pixel: u64,
    key: u64,
}

impl PixelSampler {
    /// The sampler for local sample `s`, positioned at the camera's dimensions.
    #[inline]
    #[must_use]
    pub fn sampler(&self, s: u32) -> Sampler {
        let index = self.set.first.wrapping_add(s);
        Sampler {
            set: self.set,
            pixel: self.pixel,
            local: s,
            stream: SampleStream::from_pixel_key(self.key, index),
            next_set: 0,
        }
    }

    /// The camera's 2-d set (`sampler(s).next_2d()`) of local samples `first + l` in lanes
    /// `l < m` of `u` and `v`; lanes from `m` on get unused numbers (or keep theirs). For
    /// independent numbers the hashes run in SIMD lanes.
    pub fn camera_2d_lanes(
        &self,
        first: u32,
        m: usize,
        u: &mut [f64; LANES],
        v: &mut [f64; LANES],
    ) {
        debug_assert!(m <= LANES);
        if self.set.kind == SamplerKind::Independent {
            independent_camera(self.key, self.set.first.wrapping_add(first), u, v);
            return;
        }
        for l in 0..m.min(LANES) {
            [u[l], v[l]] = self.sampler(first + l as u32).next_2d();
        }
    }
}

impl PixelSampler {
    /// [`PixelSampler::camera_2d_lanes`] with each lane `l < m` its own pixel and local
    /// sample: `pixels[l].sampler(local[l]).next_2d()` into `u[l]`, `v[l]` (the samples of
    /// several pixels in one bundle). All pixels must come from one [`SampleSet`].
    pub fn camera_2d_each(
        pixels: &[PixelSampler; LANES],
        local: &[u32; LANES],
        m: usize,
        u: &mut [f64; LANES],
        v: &mut [f64; LANES],
    ) {
        debug_assert!(m <= LANES);
        let set = pixels[0].set;
        debug_assert!(pixels[..m].iter().all(|p| p.set == set), "one sample set");
        if set.kind == SamplerKind::Independent {
            let mut keys = [0; LANES];
            let mut index = [0; LANES];
            for l in 0..LANES {
                keys[l] = pixels[l].key;
                index[l] = set.first.wrapping_add(local[l]);
            }
            independent_camera_each(&keys, &index, u, v);
            return;
        }
        for l in 0..m.min(LANES) {
            [u[l], v[l]] = pixels[l].sampler(local[l]).next_2d();
        }
    }
}

crate::simd_dispatch!(
    /// [`independent_camera_each_lanes`] compiled for the widest SIMD the CPU has.
    fn independent_camera_each(
        keys: &[u64; LANES],
        index: &[u32; LANES],
        u: &mut [f64; LANES],
        v: &mut [f64; LANES],
    ) => independent_camera_each_lanes
);

/// Dimensions 0 and 1 of the stream of sample index `index[l]` of the pixel with key
/// `keys[l]`, lane by lane.
#[inline(always)]
fn independent_camera_each_lanes(
    keys: &[u64; LANES],
    index: &[u32; LANES],
    u: &mut [f64; LANES],
    v: &mut [f64; LANES],
) {
    for l in 0..LANES {
        let stream = SampleStream::from_pixel_key(keys[l], index[l]);
        u[l] = stream.value_at(0);
        v[l] = stream.value_at(1);
    }
}

crate::simd_dispatch!(
    /// [`independent_camera_lanes`] compiled for the widest SIMD the CPU has.
    fn independent_camera(key: u64, index: u32, u: &mut [f64; LANES], v: &mut [f64; LANES])
        => independent_camera_lanes
);

/// Dimensions 0 and 1 of the streams of sample indices `index + l` (wrapping, as
/// [`PixelSampler::sampler`] counts them).
#[inline(always)]
fn independent_camera_lanes(key: u64, index: u32, u: &mut [f64; LANES], v: &mut [f64; LANES]) {
    // The sample's share of the key depends on the index alone: from a table for the first
    // indices (every pixel of a render uses the same ones).
    if let Some(mixes) = SAMPLE_MIXES.get(index as usize..index as usize + LANES) {
        for l in 0..LANES {
            let stream = SampleStream::from_keys(key, mixes[l]);
            u[l] = stream.value_at(0);
            v[l] = stream.value_at(1);
        }
        return;
    }
    for l in 0..LANES {
        let stream = SampleStream::from_pixel_key(key, index.wrapping_add(l as u32));
        u[l] = stream.value_at(0);
        v[l] = stream.value_at(1);
    }
}

/// [`SampleStream::sample_mix`] of sample indices `0..256`, computed at compile time.
static SAMPLE_MIXES: [u64; 256] = {
    let mut t = [0; 256];
    let mut i = 0;
    while i < 256 {
        t[i] = SampleStream::sample_mix(i as u32);
        i += 1;
    }
    t
};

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

    /// `m` (at most [`LANES`]) calls of [`Sampler::next_3d`] at once, the components of set
    /// `j` in `x[j]`, `y[j]`, `z[j]` (lanes from `m` on are left as they were, or filled with
    /// unused numbers). Independent numbers are hashed in SIMD lanes.
    pub fn next_3d_lanes(
        &mut self,
        m: usize,
        x: &mut [f64; LANES],
        y: &mut [f64; LANES],
        z: &mut [f64; LANES],
    ) {
        debug_assert!(m <= LANES);
        if self.set.kind == SamplerKind::Independent {
            let first = self.stream.dimension();
            independent_3d(&self.stream, first, x, y, z);
            self.stream = self.stream.at_dimension(first + 3 * m as u64);
            self.next_set += m as u32;
            return;
        }
        for j in 0..m.min(LANES) {
            [x[j], y[j], z[j]] = self.next_3d();
        }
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
                // The samples of this set in this sample's replicate, and its place among them.
                let (local, count, replicate) = if self.set.paired() {
                    let first = u64::from(self.set.first);
                    let g = first + u64::from(self.local);
                    let r = g % 2;
                    // First index of the set with parity r, and how many the set has.
                    let g0 = first + (r + 2 - first % 2) % 2;
                    let end = first + u64::from(self.set.count);
                    let count = if g0 < end { (end - 1 - g0) / 2 + 1 } else { 0 };
                    (((g - g0) / 2) as u32, count as u32, r + 1)
                } else {
                    (self.local, self.set.count, 0)
                };
                let axes = strata::<D>(count.max(1));
                let cells: u32 = axes.iter().product();
                let key = with_replicate(
                    mix64(
                        self.set.seed
                            ^ mix64(
                                self.pixel ^ 0x5a17_u64.wrapping_mul(u64::from(self.set.first) + 1),
                            )
                            ^ mix64(u64::from(set_index).wrapping_add(0xc0ff_ee00)),
                    ),
                    replicate,
                );
                let mut cell = permute(local, cells, key as u32);
                for (v, &k) in out.iter_mut().zip(&axes) {
                    let digit = cell % k;
                    cell /= k;
                    let jitter = self.stream.next_f64();
                    *v = ((f64::from(digit) + jitter) / f64::from(k)).min(ONE_BELOW);
                }
            }
            SamplerKind::Sobol => {
                let g = self.set.first.wrapping_add(self.local);
                let (index, replicate) = if self.set.paired() {
                    (g / 2, u64::from(g % 2) + 1)
                } else {
                    (g, 0)
                };
                let seed = with_replicate(
                    mix64(self.set.seed ^ mix64(self.pixel.wrapping_add(0x50b0_1000_0000_0001)))
                        ^ mix64(u64::from(set_index).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ 0x0b01),
                    replicate,
                );
                let index = index % MAX_SOBOL_SAMPLES;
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

crate::simd_dispatch!(
    /// [`independent_3d_lanes`] compiled for the widest SIMD the CPU has.
    fn independent_3d(
        stream: &SampleStream,
        first: u64,
        x: &mut [f64; LANES],
        y: &mut [f64; LANES],
        z: &mut [f64; LANES],
    ) => independent_3d_lanes
);

/// Set `j` of independent 3-d sets starting at dimension `first`: dimensions
/// `first + 3 j + (0, 1, 2)`, as `next_3d` draws them one after another.
#[inline(always)]
fn independent_3d_lanes(
    stream: &SampleStream,
    first: u64,
    x: &mut [f64; LANES],
    y: &mut [f64; LANES],
    z: &mut [f64; LANES],
) {
    for j in 0..LANES {
        let d = first.wrapping_add(3 * j as u64);
        x[j] = stream.value_at(d);
        y[j] = stream.value_at(d.wrapping_add(1));
        z[j] = stream.value_at(d.wrapping_add(2));
    }
}

/// The key of `replicate` (1 or 2) derived from `key` by a full rehash, so the two
/// replicates' permutations and scrambles are unrelated (XOR-ing a fixed constant into the key
/// is not enough: a 2-of-4-cell permutation keyed by `p` and `p ^ c` can be complementary,
/// which correlates the replicates); replicate 0 (one randomisation) keeps `key` itself.
#[inline]
fn with_replicate(key: u64, replicate: u64) -> u64 {
    if replicate == 0 {
        key
    } else {
        mix64(key ^ mix64(replicate.wrapping_mul(0x2545_f491_4f6c_dd1d)))
    }
}

const ONE_BELOW: f64 = 1.0 - f64::EPSILON / 2.0;

/// Cells per axis for `n` stratified samples of a `D`-dimensional set: `n` itself as a product
/// `k_1 ... k_D` (prime factors, largest first, each to the axis with the fewest cells so far)
/// when no axis has more than twice the cells of another (every power of two, `k^D`, 6, 12,
/// ...): then every cell holds exactly one sample. Otherwise `k^D >= n` cells,
/// `k = ceil(n^(1/D))`, of which the samples take `n` distinct ones.
fn strata<const D: usize>(n: u32) -> [u32; D] {
    let mut axes = [1u32; D];
    // Prime factors in ascending order (at most 32 of them for a u32).
    let (mut factors, mut len) = ([0u32; 32], 0);
    let (mut rest, mut p) = (n, 2u32);
    while rest > 1 {
        if u64::from(p) * u64::from(p) > u64::from(rest) {
            factors[len] = rest;
            len += 1;
            break;
        }
        if rest % p == 0 {
            factors[len] = p;
            len += 1;
            rest /= p;
        } else {
            p += 1;
        }
    }
    for &f in factors[..len].iter().rev() {
        let j = (0..D).min_by_key(|&j| axes[j]).unwrap_or(0);
        axes[j] *= f;
    }
    let (lo, hi) = (
        axes.iter().copied().min().unwrap_or(1),
        axes.iter().copied().max().unwrap_or(1),
    );
    if hi <= 2 * lo {
        axes
    } else {
        [cells_per_axis(n, D as u32); D]
    }
}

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
mod tests;
