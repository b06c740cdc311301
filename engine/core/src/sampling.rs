//! Counter-based random numbers: every value is a pure function of
//! (seed, pixel, sample, dimension), so images never depend on thread count or scheduling.

/// MurmurHash3's 64-bit finaliser: a bijective mixer with full avalanche.
#[inline(always)]
#[must_use]
pub const fn mix64(mut x: u64) -> u64 {
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
    x ^= x >> 33;
    x = x.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    x ^= x >> 33;
    x
}

/// The random stream of one (seed, pixel, sample): dimension `k` is the `k`-th call to
/// [`SampleStream::next_f64`]. Streams are independent of each other and of evaluation order.
#[derive(Clone, Debug)]
pub struct SampleStream {
    key: u64,
    dim: u64,
}

impl SampleStream {
    /// The stream for `sample` of `pixel` (row-major index) under `seed`.
    #[inline]
    #[must_use]
    pub fn new(seed: u64, pixel: u64, sample: u32) -> Self {
        Self::from_pixel_key(Self::pixel_key(seed, pixel), sample)
    }

    /// The part of the key shared by every sample of `pixel`: hash it once per pixel and make
    /// the streams with [`SampleStream::from_pixel_key`] (the same streams as `new`).
    #[inline]
    #[must_use]
    pub fn pixel_key(seed: u64, pixel: u64) -> u64 {
        mix64(seed ^ mix64(pixel.wrapping_add(0x9e37_79b9_7f4a_7c15)))
    }

    /// `new(seed, pixel, sample)` from `pixel_key(seed, pixel)`.
    #[inline(always)]
    #[must_use]
    pub fn from_pixel_key(pixel_key: u64, sample: u32) -> Self {
        Self::from_keys(pixel_key, Self::sample_mix(sample))
    }

    /// The part of the key that depends on the sample index alone (the same for every
    /// pixel, so it can be tabulated).
    #[inline(always)]
    #[must_use]
    pub const fn sample_mix(sample: u32) -> u64 {
        mix64(
            (sample as u64)
                .wrapping_mul(0xd1b5_4a32_d192_ed03)
                .wrapping_add(1),
        )
    }

    /// `from_pixel_key(pixel_key, sample)` from `sample_mix(sample)`.
    #[inline(always)]
    #[must_use]
    pub fn from_keys(pixel_key: u64, sample_mix: u64) -> Self {
        Self {
            key: mix64(pixel_key ^ sample_mix),
            dim: 0,
        }
    }

    /// The same stream restarted at dimension `dim` (for purposes with fixed dimension slots).
    #[inline]
    #[must_use]
    pub fn at_dimension(&self, dim: u64) -> Self {
        Self { key: self.key, dim }
    }

    /// Next uniform number in [0, 1).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        let v = self.value_at(self.dim);
        self.dim += 1;
        v
    }

    /// The number of dimension `dim` (what `next_f64` gives there), without advancing: a
    /// pure function, so lanes of a SIMD loop can draw several dimensions at once.
    #[inline(always)]
    #[must_use]
    pub fn value_at(&self, dim: u64) -> f64 {
        let bits = mix64(self.key ^ dim.wrapping_mul(0x9e37_79b9_7f4a_7c15));
        (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Dimensions consumed so far.
    #[must_use]
    pub fn dimension(&self) -> u64 {
        self.dim
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixel_keys_make_the_same_streams() {
        for (seed, pixel, sample) in [(0, 0, 0), (7, 1234, 3), (u64::MAX, 99, u32::MAX)] {
            let mut a = SampleStream::new(seed, pixel, sample);
            let mut b = SampleStream::from_pixel_key(SampleStream::pixel_key(seed, pixel), sample);
            for _ in 0..8 {
                assert_eq!(a.next_f64().to_bits(), b.next_f64().to_bits());
            }
        }
    }

    #[test]
    fn values_are_in_unit_interval_and_reproducible() {
        let mut a = SampleStream::new(7, 1234, 3);
        let mut b = SampleStream::new(7, 1234, 3);
        for _ in 0..1000 {
            let x = a.next_f64();
            assert!((0.0..1.0).contains(&x));
            assert_eq!(x.to_bits(), b.next_f64().to_bits());
        }
    }

    #[test]
    fn streams_differ_and_mean_is_half() {
        let mut sum = 0.0;
        let n = 200_000;
        for p in 0..n {
            sum += SampleStream::new(1, p, 0).next_f64();
        }
        let mean = sum / n as f64;
        // Standard error of the mean of U(0,1) over 2e5 draws is 6.5e-4: allow 5 sigma.
        assert!((mean - 0.5).abs() < 3.3e-3, "mean {mean}");
        assert_ne!(
            SampleStream::new(1, 5, 0).next_f64(),
            SampleStream::new(1, 5, 1).next_f64()
        );
    }
}
