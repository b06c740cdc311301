use super::*;

/// The one-row Floyd-Steinberg loop: the reference of the several-row one.
fn quantize_dither_one_row(film: &Film, levels: u32) -> Vec<u16> {
    let (w, h) = (film.width as usize, film.height as usize);
    let d = f64::from(levels);
    let max = d - 1.0;
    let mut data = vec![0u16; w * h * 3];
    let mut cur = vec![0.0f64; (w + 2) * 3];
    let mut next = vec![0.0f64; (w + 2) * 3];
    for y in 0..h {
        for x in 0..w {
            let c = film.pixels[y * w + x];
            for ch in 0..3 {
                let v = c[ch];
                let v = if v.is_finite() { v * d } else { 0.0 };
                let e = cur[(x + 1) * 3 + ch];
                let clamped = (v + e).clamp(0.0, max);
                let q = clamped.floor();
                data[(y * w + x) * 3 + ch] = q as u16;
                let err = clamped - q;
                cur[(x + 2) * 3 + ch] += err * 7.0 / 16.0;
                next[x * 3 + ch] += err * 3.0 / 16.0;
                next[(x + 1) * 3 + ch] += err * 5.0 / 16.0;
                next[(x + 2) * 3 + ch] += err * 1.0 / 16.0;
            }
        }
        std::mem::swap(&mut cur, &mut next);
        next.iter_mut().for_each(|v| *v = 0.0);
    }
    data
}

#[test]
fn dithering_rows_at_once_equals_one_row() {
    let mut state = 0x1234_5678_u64;
    let mut next = || {
        state = crate::output::tests::lcg(state);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for (w, h) in [
        (1, 1),
        (1, 5),
        (2, 3),
        (3, 2),
        (17, 9),
        (5, 7),
        (64, 33),
        (3, 10),
    ] {
        let mut film = Film::new(w, h);
        for (i, p) in film.pixels.iter_mut().enumerate() {
            *p = match i % 11 {
                0 => Rgb::new(f64::NAN, 2.0, -1.0),
                1 => Rgb::new(f64::INFINITY, 0.5, 1e-300),
                _ => Rgb::new(next(), next() * 1.2 - 0.1, next()),
            };
        }
        for levels in [2, 7, 256, 4096] {
            let want = quantize_dither_one_row(&film, levels);
            assert_eq!(
                &quantize_dither(&film, levels).data[..],
                &want[..],
                "{w}x{h}, {levels} levels"
            );
            // Pushed in uneven groups of rows (one, three, none, two, the rest), as the
            // tile loop's bands arrive: the same result.
            let mut q = RowDither::new(w, h, levels);
            let mut y = 0;
            for n in [1usize, 3, 0, 2, usize::MAX] {
                let n = n.min(h as usize - y);
                let at = y * w as usize;
                q.push(&film.pixels[at..at + n * w as usize]);
                y += n;
                assert_eq!(q.rows_done(), y);
            }
            assert_eq!(&q.finish().data[..], &want[..], "{w}x{h} in groups");
        }
    }
}

#[test]
#[should_panic(expected = "not whole rows")]
fn pushing_part_of_a_row_is_refused() {
    let mut q = RowDither::new(3, 2, 256);
    q.push(&[Rgb::ZERO; 4]);
}

pub(super) fn lcg(s: u64) -> u64 {
    s.wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1_442_695_040_888_963_407)
}

#[test]
fn dithering_preserves_mean_of_flat_grey() {
    let mut film = Film::new(64, 64);
    film.pixels.iter_mut().for_each(|p| *p = Rgb::splat(0.3));
    let q = quantize_dither(&film, 4);
    let mean: f64 = q.data.iter().map(|&v| f64::from(v)).sum::<f64>() / q.data.len() as f64;
    // 0.3 * 4 = 1.2 levels; dithering keeps the mean within a row's worth of boundary loss.
    assert!((mean - 1.2).abs() < 0.02, "mean {mean}");
    assert!(q.data.iter().all(|&v| v < 4));
}

#[test]
fn out_of_range_and_nan_are_clamped() {
    let mut film = Film::new(2, 1);
    film.pixels[0] = Rgb::new(-1.0, 5.0, f64::NAN);
    let q = quantize_dither(&film, 256);
    assert_eq!(&q.data[..3], &[0, 255, 0]);
}

#[test]
fn ppm_header() {
    let q = Quantized {
        width: 2,
        height: 1,
        levels: 256,
        data: vec![1, 2, 3, 4, 5, 6].into(),
    };
    let b = encode_ppm(&q);
    assert!(b.starts_with(b"P6\n2 1\n255\n"));
    assert_eq!(&b[b.len() - 6..], &[1, 2, 3, 4, 5, 6]);
    // The header leaves with the first samples, in one write.
    struct Calls(Vec<usize>);
    impl Write for Calls {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.push(b.len());
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut calls = Calls(Vec::new());
    write_ppm(&q, &mut calls).unwrap();
    assert_eq!(calls.0, [b.len()]);
    // An image without pixels is its header alone.
    let empty = Quantized {
        width: 0,
        height: 0,
        levels: 256,
        data: Vec::new().into(),
    };
    assert_eq!(encode_ppm(&empty), b"P6\n0 0\n255\n");
}

/// Files in `dir` other than the expected ones (a temporary left behind).
fn strays(dir: &Path, expected: &[&str]) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !expected.contains(&n.as_str()))
        .collect()
}

#[test]
fn atomic_writes_create_and_replace_and_leave_no_temporary() {
    let dir = std::env::temp_dir().join(format!("raystage-write-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("img.ppm");
    // A new file, then a longer and a shorter replacement (the swap must not keep any
    // of the old bytes), plain and durable.
    let contents: [&[u8]; 4] = [b"first", b"second, longer", b"3", b"fourth"];
    for (i, bytes) in contents.iter().enumerate() {
        if i % 2 == 0 {
            write_atomic(&path, bytes).unwrap();
        } else {
            write_atomic_durable(&path, bytes).unwrap();
        }
        assert_eq!(&std::fs::read(&path).unwrap(), bytes);
        assert_eq!(strays(&dir, &["img.ppm"]), Vec::<String>::new());
    }
    // A path whose directory is missing fails, and leaves nothing behind.
    let err = write_atomic(&dir.join("no-such-dir").join("x.ppm"), b"x").unwrap_err();
    assert!(err.contains("cannot write"), "{err}");
    assert_eq!(strays(&dir, &["img.ppm"]), Vec::<String>::new());
    // A directory in the way of the target: the error names it, the directory stays.
    std::fs::create_dir_all(dir.join("taken")).unwrap();
    let err = write_atomic(&dir.join("taken"), b"x").unwrap_err();
    assert!(err.contains("taken"), "{err}");
    assert!(dir.join("taken").is_dir());
    assert_eq!(strays(&dir, &["img.ppm", "taken"]), Vec::<String>::new());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn ppm_samples_cross_the_write_chunks_whole_in_8_and_16_bits() {
    // More samples than one chunk, an odd count, both sample widths.
    for levels in [256u32, 4096] {
        let (w, h) = (211u32, 97u32);
        let data: Vec<u16> = (0..w * h * 3).map(|i| (i * 7919 % levels) as u16).collect();
        let q = Quantized {
            width: w,
            height: h,
            levels,
            data: data.into(),
        };
        let mut want = format!("P6\n{w} {h}\n{}\n", levels - 1).into_bytes();
        for &v in &q.data {
            if levels <= 256 {
                want.push(v as u8);
            } else {
                want.extend_from_slice(&v.to_be_bytes());
            }
        }
        assert_eq!(encode_ppm(&q), want, "{levels} levels");
    }
}
