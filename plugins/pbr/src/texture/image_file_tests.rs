use std::path::PathBuf;

use exr::prelude::{WritableImage as _, f16};

use super::*;

/// A fresh directory for one test's files.
pub(crate) fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("raystage-pbr-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A PFM file: `rows` top first (the file stores them bottom first).
pub(crate) fn pfm_bytes(
    w: usize,
    h: usize,
    little: bool,
    texel: impl Fn(usize, usize) -> [f32; 3],
) -> Vec<u8> {
    let mut b = format!("PF\n{w} {h}\n{}\n", if little { -1.0 } else { 1.0 }).into_bytes();
    for row in 0..h {
        let y = h - 1 - row;
        for x in 0..w {
            for v in texel(x, y) {
                b.extend(if little {
                    v.to_le_bytes()
                } else {
                    v.to_be_bytes()
                });
            }
        }
    }
    b
}

fn texel_of(x: usize, y: usize) -> [f32; 3] {
    [x as f32, y as f32, 0.25 + x as f32 * 0.5]
}

#[test]
fn exr_float_half_and_alpha() {
    let dir = scratch("exr");
    let (w, h) = (5, 3);
    let f32_path = dir.join("f32.exr");
    exr::prelude::write_rgb_file(&f32_path, w, h, |x, y| {
        let t = texel_of(x, y);
        (t[0], t[1], t[2])
    })
    .unwrap();
    let half_path = dir.join("half.exr");
    exr::prelude::write_rgba_file(&half_path, w, h, |x, y| {
        let t = texel_of(x, y);
        (
            f16::from_f32(t[0]),
            f16::from_f32(t[1]),
            f16::from_f32(t[2]),
            f16::from_f32(0.5),
        )
    })
    .unwrap();
    for p in [&f32_path, &half_path] {
        // `raw` makes no difference to linear data.
        for raw in [false, true] {
            let img = BitmapImage::load(p, raw).unwrap();
            assert_eq!((img.width, img.height), (5, 3));
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(
                        img.texels[y * w + x],
                        texel_of(x, y),
                        "{} ({x}, {y})",
                        p.display()
                    );
                }
            }
        }
    }
}

#[test]
fn exr_without_rgb_is_an_error() {
    let dir = scratch("exr-y");
    let path = dir.join("y.exr");
    let pixels = exr::prelude::SpecificChannels::build()
        .with_channel("Y")
        .with_pixel_fn(|_| (0.5f32,));
    exr::prelude::Image::from_channels((4, 4), pixels)
        .write()
        .to_file(&path)
        .unwrap();
    let e = BitmapImage::load(&path, false).unwrap_err();
    assert!(e.contains("R, G and B") && e.contains("y.exr"), "{e}");
    // Truncated: the header survives, the pixels do not.
    let bytes = std::fs::read(&path).unwrap();
    let cut = &bytes[..bytes.len() / 2];
    assert!(BitmapImage::decode(cut, false).is_err());
    assert!(BitmapImage::decode(&bytes[..10], false).is_err());
}

#[test]
fn pfm_both_byte_orders_and_grey() {
    let (w, h) = (3, 2);
    for little in [false, true] {
        let img = BitmapImage::decode(&pfm_bytes(w, h, little, texel_of), false).unwrap();
        assert_eq!((img.width, img.height), (3, 2));
        for y in 0..h {
            for x in 0..w {
                assert_eq!(img.texels[y * w + x], texel_of(x, y));
            }
        }
    }
    // Grey: bottom row 1.0, top row 2.0.
    let mut grey = b"Pf 2 2 -1.0\n".to_vec();
    for v in [1.0f32, 1.0, 2.0, 2.0] {
        grey.extend(v.to_le_bytes());
    }
    let img = BitmapImage::decode(&grey, false).unwrap();
    assert_eq!(img.texels, vec![[2.0; 3], [2.0; 3], [1.0; 3], [1.0; 3]]);
}

#[test]
fn pfm_errors() {
    let good = pfm_bytes(2, 2, true, texel_of);
    let err = |b: &[u8]| BitmapImage::decode(b, false).unwrap_err();
    assert!(err(&good[..good.len() - 1]).contains("truncated"));
    assert!(err(b"PF 2").contains("header"));
    assert!(err(b"PF x 2 -1\n").contains("width"));
    assert!(err(b"PF 2 2 0\n").contains("scale"));
    // A header claiming a huge image: refused before allocating.
    assert!(err(b"PF 100000 100000 -1\n").contains("at most"));
    assert!(err(b"PF 30000 30000 -1\n").contains("at most"));
    assert!(err(b"PF 0 5 -1\n").contains("zero size"));
    // Non-finite samples are errors; negative ones become 0.
    let nan = pfm_bytes(2, 1, true, |x, _| {
        [if x == 1 { f32::NAN } else { 1.0 }, 0.0, 0.0]
    });
    assert!(err(&nan).contains("(1, 0) is not finite"), "{}", err(&nan));
    let neg = pfm_bytes(1, 1, true, |_, _| [-1.0, 2.0, -0.0]);
    assert_eq!(
        BitmapImage::decode(&neg, false).unwrap().texels,
        vec![[0.0, 2.0, 0.0]]
    );
}

#[test]
fn radiance_hdr_is_linear() {
    let (w, h) = (4u32, 2u32);
    let values: Vec<image::Rgb<f32>> = (0..w * h)
        .map(|i| image::Rgb([0.25 * (i % 4 + 1) as f32, 2.0, 0.5]))
        .collect();
    let mut bytes = Vec::new();
    image::codecs::hdr::HdrEncoder::new(&mut bytes)
        .encode(&values, w as usize, h as usize)
        .unwrap();
    for raw in [false, true] {
        let img = BitmapImage::decode(&bytes, raw).unwrap();
        assert_eq!((img.width, img.height), (4, 2));
        assert_eq!(img.texels[1], [0.5, 2.0, 0.5]);
        assert_eq!(img.texels[7], [1.0, 2.0, 0.5]);
    }
}

#[test]
fn png_and_jpeg_are_srgb_decoded_unless_raw() {
    let dir = scratch("png");
    // The texel values Mitsuba 3.9.1's `bitmap` returned for the same files.
    let mut rgb8 = vec![128u8; 2 * 2 * 3];
    rgb8[..3].copy_from_slice(&[10, 200, 255]);
    let p8 = dir.join("a8.png");
    image::save_buffer(&p8, &rgb8, 2, 2, image::ColorType::Rgb8).unwrap();
    let srgb = BitmapImage::load(&p8, false).unwrap();
    let close =
        |a: [f32; 3], b: [f32; 3], tol: f32| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol);
    assert!(
        close(srgb.texels[0], [0.003_035_27, 0.577_581, 1.0], 1e-6),
        "{:?}",
        srgb.texels[0]
    );
    assert!(close(srgb.texels[3], [0.215_86; 3], 1e-5));
    let raw = BitmapImage::load(&p8, true).unwrap();
    assert!(close(raw.texels[0], [0.039_215_7, 0.784_314, 1.0], 1e-6));

    let rgb16: Vec<u8> = [32768u16; 12]
        .iter()
        .flat_map(|v| v.to_ne_bytes())
        .collect();
    let p16 = dir.join("a16.png");
    image::save_buffer(&p16, &rgb16, 2, 2, image::ColorType::Rgb16).unwrap();
    // Mitsuba: 0.213989 (an approximation of the curve); exact: 0.214048.
    let t = BitmapImage::load(&p16, false).unwrap().texels[0];
    assert!(close(t, [0.213_989; 3], 1e-4), "{t:?}");
    assert!(close(
        BitmapImage::load(&p16, true).unwrap().texels[0],
        [0.5; 3],
        1e-4
    ));

    // Grey with alpha, and JPEG (a flat 128 survives the compression).
    let pla = dir.join("la.png");
    image::save_buffer(&pla, &[128u8, 7, 128, 7], 2, 1, image::ColorType::La8).unwrap();
    assert!(close(
        BitmapImage::load(&pla, false).unwrap().texels[1],
        [0.215_86; 3],
        1e-5
    ));
    let pj = dir.join("a.jpg");
    image::save_buffer(&pj, &[128u8; 8 * 8 * 3], 8, 8, image::ColorType::Rgb8).unwrap();
    assert!(close(
        BitmapImage::load(&pj, false).unwrap().texels[9],
        [0.215_86; 3],
        5e-3
    ));
}

/// CRC-32 (PNG's), for forging headers.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 == 1 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[test]
fn malformed_and_huge_files_are_errors() {
    let dir = scratch("bad");
    let missing = BitmapImage::load(&dir.join("nope.exr"), false).unwrap_err();
    assert!(missing.contains("nope.exr"), "{missing}");
    assert!(BitmapImage::decode(b"", false).is_err());
    assert!(
        BitmapImage::decode(b"hello, not an image", false)
            .unwrap_err()
            .contains("not")
    );
    assert!(BitmapImage::decode(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4", false).is_err());
    assert!(BitmapImage::decode(&[0x76, 0x2f, 0x31, 0x01, 2, 0, 0], false).is_err());

    // A valid 1 x 1 PNG whose header then claims 30000 x 30000.
    let mut png = Vec::new();
    image::write_buffer_with_format(
        &mut std::io::Cursor::new(&mut png),
        &[1u8, 2, 3],
        1,
        1,
        image::ColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .unwrap();
    // Signature (8), length (4), "IHDR" (4), width and height at 16..24, CRC at 29..33.
    png[16..20].copy_from_slice(&30000u32.to_be_bytes());
    png[20..24].copy_from_slice(&30000u32.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    let e = BitmapImage::decode(&png, false).unwrap_err();
    assert!(e.contains("at most"), "{e}");
    // The same beyond the side limit, where the decoder's own limit answers.
    png[16..20].copy_from_slice(&100_000u32.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    assert!(BitmapImage::decode(&png, false).is_err());
}

#[test]
fn cache_decodes_each_file_once() {
    let dir = scratch("cache");
    std::fs::write(dir.join("m.pfm"), pfm_bytes(2, 1, true, texel_of)).unwrap();
    let mut cache = TextureCache::new(raystage_engine::SceneSource {
        path: None,
        dir: dir.clone(),
    });
    let a = cached_image(&mut cache, "m.pfm", false).unwrap();
    let b = cached_image(&mut cache, "m.pfm", false).unwrap();
    assert!(Arc::ptr_eq(&a, &b));
    let c = cached_image(&mut cache, "m.pfm", true).unwrap();
    assert!(!Arc::ptr_eq(&a, &c));
    let e = cached_image(&mut cache, "other.pfm", false).unwrap_err();
    assert!(e.contains("not found"), "{e}");
}
