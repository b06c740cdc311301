use super::*;

#[test]
fn camera_lanes_equal_the_camera_sets_of_each_sample() {
    for kind in SamplerKind::ALL {
        for randomisation in [Randomisation::Single, Randomisation::Paired] {
            let set = SampleSet {
                randomisation,
                first: u32::MAX - 5, // wraps inside the lanes
                ..set(kind, 64)
            };
            let pixel = set.pixel(4321);
            for (first, m) in [(0, LANES), (3, 7), (16, 1)] {
                let (mut u, mut v) = ([0.0; LANES], [0.0; LANES]);
                pixel.camera_2d_lanes(first, m, &mut u, &mut v);
                for l in 0..m {
                    let want = pixel.sampler(first + l as u32).next_2d();
                    assert_eq!([u[l], v[l]], want, "{kind:?} sample {}", first + l as u32);
                }
            }
        }
    }
}

#[test]
fn camera_lanes_of_several_pixels_equal_sets_drawn_one_by_one() {
    for kind in SamplerKind::ALL {
        let set = set(kind, 16);
        // Three pixels' samples in one bundle: 5 of one, 8 of the next, 3 of a third.
        let mut pixels = [set.pixel(0); LANES];
        let mut local = [0; LANES];
        for l in 0..LANES {
            let (p, s) = match l {
                0..5 => (70, 11 + l as u32),
                5..13 => (71, l as u32 - 5),
                _ => (90, l as u32 - 13),
            };
            (pixels[l], local[l]) = (set.pixel(p), s);
        }
        for m in [1, 7, LANES] {
            let (mut u, mut v) = ([0.0; LANES], [0.0; LANES]);
            PixelSampler::camera_2d_each(&pixels, &local, m, &mut u, &mut v);
            for l in 0..m {
                let want = pixels[l].sampler(local[l]).next_2d();
                assert_eq!([u[l], v[l]], want, "{kind:?} lane {l} of {m}");
            }
        }
    }
}

#[test]
fn lanes_of_3d_sets_equal_sets_drawn_one_by_one() {
    for kind in SamplerKind::ALL {
        for m in [0, 1, 5, LANES] {
            let s = set(kind, 16).sampler(1234, 3).after_camera();
            let (mut a, mut b) = (s.clone(), s);
            let [mut x, mut y, mut z] = [[0.0; LANES]; 3];
            a.next_2d();
            b.next_2d();
            a.next_3d_lanes(m, &mut x, &mut y, &mut z);
            for j in 0..m {
                assert_eq!([x[j], y[j], z[j]], b.next_3d(), "{kind:?} set {j} of {m}");
            }
            // Both continue with the same numbers.
            assert_eq!(a.next_3d(), b.next_3d(), "{kind:?} after {m}");
        }
    }
}

fn set(kind: SamplerKind, count: u32) -> SampleSet {
    SampleSet {
        kind,
        seed: 11,
        first: 0,
        count,
        randomisation: Randomisation::Single,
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
fn strata_are_factors_of_the_count_when_balanced() {
    assert_eq!(strata::<2>(2), [2, 1]);
    assert_eq!(strata::<2>(8), [4, 2]);
    assert_eq!(strata::<2>(16), [4, 4]);
    assert_eq!(strata::<2>(12), [3, 4]);
    assert_eq!(strata::<3>(32), [4, 4, 2]);
    assert_eq!(strata::<3>(27), [3, 3, 3]);
    // Unbalanced factorings fall back to k^d >= n cells.
    assert_eq!(strata::<2>(7), [3, 3]);
    assert_eq!(strata::<2>(10), [4, 4]);
    assert_eq!(strata::<3>(1), [1, 1, 1]);
}

fn paired(kind: SamplerKind, first: u32, count: u32) -> SampleSet {
    SampleSet {
        kind,
        seed: 3,
        first,
        count,
        randomisation: Randomisation::Paired,
    }
}

#[test]
fn paired_replicates_interleave_and_stratify_separately() {
    // Independent samples have no replicates.
    assert!(!paired(SamplerKind::Independent, 0, 8).paired());
    let s = paired(SamplerKind::Stratified, 0, 8);
    assert_eq!((s.replicate(0), s.replicate(1), s.replicate(6)), (0, 1, 0));
    // Odd first index (a progressive pass of 3): parity of the global index.
    assert_eq!(paired(SamplerKind::Sobol, 3, 3).replicate(0), 1);
    // Each replicate's 8 samples fill the 4 x 2 cells once each.
    let s = paired(SamplerKind::Stratified, 0, 16);
    for r in 0..2 {
        let mut cells = std::collections::HashSet::new();
        for i in (r..16).step_by(2) {
            let [x, y] = s.sampler(5, i).next_2d();
            assert!(
                cells.insert(((x * 4.0) as u32, (y * 2.0) as u32)),
                "{r} {i}"
            );
        }
    }
    // Sobol: global sample g is point g / 2 of replicate g % 2, whatever the pass.
    let whole = paired(SamplerKind::Sobol, 0, 12);
    let pass = paired(SamplerKind::Sobol, 5, 7);
    for i in 0..7 {
        assert_eq!(
            pass.sampler(9, i).next_2d(),
            whole.sampler(9, i + 5).next_2d()
        );
    }
}

/// The replicates are independent: over many pixels `(A - B)^2 / 4` averages to the mean
/// squared error of the pixel mean (a quarter disk's area), for both QMC samplers.
#[test]
fn replicate_estimate_is_unbiased() {
    let exact = std::f64::consts::PI * 0.64 / 4.0;
    for kind in [SamplerKind::Stratified, SamplerKind::Sobol] {
        for n in [4u32, 8, 16] {
            let (mut sq, mut v) = (0.0, 0.0);
            let pixels = 20_000;
            for pixel in 0..pixels {
                let s = paired(kind, 0, n);
                let mut sum = [0.0; 2];
                for i in 0..n {
                    let [x, y] = s.sampler(pixel, i).next_2d();
                    sum[s.replicate(i)] += f64::from(u32::from(x * x + y * y < 0.64));
                }
                let (a, b) = (sum[0] / f64::from(n / 2), sum[1] / f64::from(n / 2));
                sq += ((a + b) / 2.0 - exact).powi(2);
                v += (a - b).powi(2) / 4.0;
            }
            // 20 000 one-degree-of-freedom terms: the ratio's standard error is ~1 %.
            let ratio = v / sq;
            assert!((0.93..1.07).contains(&ratio), "{kind} {n}: {ratio}");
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
