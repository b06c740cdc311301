//! Seeded 3-D gradient noise (Perlin's "improved noise", 2002) and turbulence.

use raystage_core::DVec3;

/// Gradient noise with its own permutation table, shuffled from a seed: two instances with the
/// same seed give the same values everywhere, on every machine (only `+ - * floor` in f64, no
/// global state).
#[derive(Clone)]
pub struct Perlin {
    /// The permutation of 0..256, twice, so `perm[perm[x] + y]` needs no wrap.
    perm: [u8; 512],
}

impl std::fmt::Debug for Perlin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Perlin").finish_non_exhaustive()
    }
}

/// SplitMix64: a tiny, well-mixed generator to shuffle the table from the seed.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Perlin's fade curve `6t^5 - 15t^4 + 10t^3`: C2, so the noise has continuous curvature.
#[inline]
fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

#[inline]
fn lerp(t: f64, a: f64, b: f64) -> f64 {
    a + t * (b - a)
}

/// Dot product of the offset with one of the 12 cube-edge gradients (Perlin 2002).
#[inline]
fn grad(hash: u8, x: f64, y: f64, z: f64) -> f64 {
    let h = hash & 15;
    let u = if h < 8 { x } else { y };
    let v = if h < 4 {
        y
    } else if h == 12 || h == 14 {
        x
    } else {
        z
    };
    (if h & 1 == 0 { u } else { -u }) + (if h & 2 == 0 { v } else { -v })
}

/// Integer lattice cell of `x`, wrapped to the table size. Non-finite or huge coordinates
/// saturate in the cast: no panic, some cell.
#[inline]
fn cell(x: f64) -> (usize, f64) {
    let fl = x.floor();
    let i = (fl as i64 & 255) as usize;
    let f = x - fl;
    // NaN/inf leave f non-finite: use the cell's corner instead.
    (i, if f.is_finite() { f } else { 0.0 })
}

impl Perlin {
    /// The noise for `seed`.
    #[must_use]
    pub fn new(seed: u32) -> Self {
        let mut table: [u8; 256] = std::array::from_fn(|i| i as u8);
        let mut state = u64::from(seed);
        // Fisher-Yates shuffle.
        for i in (1..256).rev() {
            let j = (splitmix(&mut state) % (i as u64 + 1)) as usize;
            table.swap(i, j);
        }
        let perm = std::array::from_fn(|i| table[i & 255]);
        Self { perm }
    }

    /// Noise at `p`, in about [-1, 1] (|value| <= 1.04 measured; 0 at every lattice point).
    #[must_use]
    pub fn noise(&self, p: DVec3) -> f64 {
        let (xi, x) = cell(p.x);
        let (yi, y) = cell(p.y);
        let (zi, z) = cell(p.z);
        let (u, v, w) = (fade(x), fade(y), fade(z));
        let pm = &self.perm;
        let a = pm[xi] as usize + yi;
        let aa = pm[a] as usize + zi;
        let ab = pm[a + 1] as usize + zi;
        let b = pm[xi + 1] as usize + yi;
        let ba = pm[b] as usize + zi;
        let bb = pm[b + 1] as usize + zi;
        lerp(
            w,
            lerp(
                v,
                lerp(u, grad(pm[aa], x, y, z), grad(pm[ba], x - 1.0, y, z)),
                lerp(
                    u,
                    grad(pm[ab], x, y - 1.0, z),
                    grad(pm[bb], x - 1.0, y - 1.0, z),
                ),
            ),
            lerp(
                v,
                lerp(
                    u,
                    grad(pm[aa + 1], x, y, z - 1.0),
                    grad(pm[ba + 1], x - 1.0, y, z - 1.0),
                ),
                lerp(
                    u,
                    grad(pm[ab + 1], x, y - 1.0, z - 1.0),
                    grad(pm[bb + 1], x - 1.0, y - 1.0, z - 1.0),
                ),
            ),
        )
    }

    /// Turbulence: `sum_k |noise(2^k p)| / 2^k` for `k < octaves`, in [0, 2).
    #[must_use]
    pub fn turbulence(&self, p: DVec3, octaves: u32) -> f64 {
        let mut sum = 0.0;
        let mut freq = 1.0;
        let mut amp = 1.0;
        for _ in 0..octaves {
            sum += amp * self.noise(p * freq).abs();
            freq *= 2.0;
            amp *= 0.5;
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_on_the_lattice_and_bounded_between() {
        let n = Perlin::new(7);
        assert_eq!(n.noise(DVec3::new(3.0, -2.0, 5.0)), 0.0);
        let mut max: f64 = 0.0;
        for i in 0..20_000 {
            let f = i as f64;
            let p = DVec3::new(f * 0.0731, f * 0.0177 - 30.0, (f * 0.61).sin() * 9.0);
            max = max.max(n.noise(p).abs());
        }
        assert!(max > 0.5 && max <= 1.1, "max |noise| = {max}");
    }

    #[test]
    fn same_seed_same_values_other_seed_other_values() {
        let p = DVec3::new(0.3, 1.7, -2.2);
        assert_eq!(Perlin::new(1).noise(p), Perlin::new(1).noise(p));
        assert_ne!(Perlin::new(1).noise(p), Perlin::new(2).noise(p));
    }

    #[test]
    fn non_finite_and_huge_inputs_do_not_panic() {
        let n = Perlin::new(0);
        for p in [
            DVec3::NAN,
            DVec3::splat(f64::INFINITY),
            DVec3::splat(-1e300),
            DVec3::splat(1e18),
        ] {
            let v = n.noise(p);
            assert!(v.is_nan() || v.abs() <= 1.1);
        }
    }
}
