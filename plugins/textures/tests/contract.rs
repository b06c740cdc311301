//! The texture contract (`raystage-testing`) for the built-in textures with per-hit lookups:
//! checkers (power-of-two scales, whose cells the SIMD copy divides exactly, and others) and
//! images (any size, every mapping). `Solid` is folded into materials: it has no lookup.

use std::sync::Arc;

use proptest::prelude::*;
use raystage_core::Rgb;
use raystage_testing::TextureContract;
use raystage_textures::Checker;
use raystage_textures::image::{ImageData, ImageTexture};

fn colour() -> impl Strategy<Value = Rgb> {
    (0.0f64..=1.0, 0.0f64..=1.0, 0.0f64..=1.0).prop_map(|(r, g, b)| Rgb::new(r, g, b))
}

fn scale() -> impl Strategy<Value = f64> {
    prop_oneof![
        (-4i32..4).prop_map(|e| 2f64.powi(e)),
        (-2.0f64..2.0).prop_map(|e| 10f64.powf(e)),
    ]
}

#[test]
fn checker() {
    let checkers = (colour(), colour(), scale()).prop_map(|(color, color2, scale)| Checker {
        color,
        color2,
        scale,
    });
    TextureContract::new(checkers)
        .range(|c| (c.color.min(c.color2), c.color.max(c.color2)))
        .run();
}

#[test]
fn image() {
    let images = (1usize..9, 1usize..9)
        .prop_flat_map(|(w, h)| (Just((w, h)), proptest::collection::vec(colour(), w * h)))
        .prop_map(|((w, h), texels)| Arc::new(ImageData::new(w, h, texels).unwrap()));
    let textures = (images, scale()).prop_map(|(img, scale)| ImageTexture::new(img, scale));
    TextureContract::new(textures)
        .range(|t| {
            let img = t.image();
            let (mut lo, mut hi) = (Rgb::INFINITY, Rgb::NEG_INFINITY);
            for y in 0..img.height() as i64 {
                for x in 0..img.width() as i64 {
                    lo = lo.min(img.texel(x, y));
                    hi = hi.max(img.texel(x, y));
                }
            }
            (lo, hi)
        })
        .run();
}
