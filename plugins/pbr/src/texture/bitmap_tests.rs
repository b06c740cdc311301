use raystage_core::TransformStep;

use super::*;
use crate::texture::image_file::tests::{pfm_bytes, scratch};

/// A 4 x 2 image whose texel `(x, y)` is `(x, y, 1)`, as a texture.
fn grid(filter: Filter, to_uv: Transform) -> BitmapTexture {
    let texels = (0..2)
        .flat_map(|y| (0..4).map(move |x| [x as f32, y as f32, 1.0]))
        .collect();
    let image = Arc::new(BitmapImage::new(4, 2, texels).unwrap());
    BitmapTexture::new(image, filter, to_uv.try_affine().unwrap())
}

fn close(a: Rgb, b: Rgb) -> bool {
    (a - b).abs().max_element() < 1e-9
}

#[test]
fn bilinear_matches_mitsuba() {
    // What Mitsuba 3.9.1's `bitmap` returned for the same image (an EXR there).
    let t = grid(Filter::Bilinear, Transform::default());
    let probes = [
        ((0.125, 0.25), (0.0, 0.0)),
        ((0.375, 0.25), (1.0, 0.0)),
        ((0.125, 0.75), (0.0, 1.0)),
        // Wrapping: u = 0 blends the last and the first column, v = 0 and 1 the two rows.
        ((0.0, 0.25), (1.5, 0.0)),
        ((0.125, 0.0), (0.0, 0.5)),
        ((0.125, 1.0), (0.0, 0.5)),
        ((0.25, 0.5), (0.5, 0.5)),
        ((1.125, 0.25), (0.0, 0.0)),
        ((-0.875, 0.25), (0.0, 0.0)),
        ((0.125, 1.25), (0.0, 0.0)),
        ((0.125, -0.25), (0.0, 1.0)),
        ((0.125, 0.5), (0.0, 0.5)),
    ];
    for ((u, v), (r, g)) in probes {
        let got = t.eval(DVec2::new(u, v));
        assert!(close(got, Rgb::new(r, g, 1.0)), "({u}, {v}): {got}");
    }
}

#[test]
fn nearest_matches_mitsuba() {
    let t = grid(Filter::Nearest, Transform::default());
    let probes = [
        ((0.24, 0.24), (0.0, 0.0)),
        ((0.26, 0.26), (1.0, 0.0)),
        ((0.0, 0.0), (0.0, 0.0)),
        ((0.999, 0.999), (3.0, 1.0)),
        ((-0.001, 0.6), (3.0, 1.0)),
    ];
    for ((u, v), (r, g)) in probes {
        let got = t.eval(DVec2::new(u, v));
        assert!(close(got, Rgb::new(r, g, 1.0)), "({u}, {v}): {got}");
    }
}

#[test]
fn to_uv_and_odd_coordinates() {
    // Scale by 2 in u: u = 0.0625 now reads texel column 0's centre.
    let t = grid(
        Filter::Bilinear,
        Transform(vec![
            TransformStep::Scale(DVec3::new(2.0, 1.0, 1.0)),
            TransformStep::Translate(DVec3::new(0.0, 0.5, 0.0)),
        ]),
    );
    assert!(close(
        t.eval(DVec2::new(0.0625, 0.75)),
        Rgb::new(0.0, 0.0, 1.0)
    ));
    assert!(close(
        t.eval(DVec2::new(0.1875, 0.25)),
        Rgb::new(1.0, 1.0, 1.0)
    ));
    // Huge and non-finite coordinates neither panic nor leave the image's values.
    let t = grid(Filter::Bilinear, Transform::default());
    for u in [1e300, -1e300, 1e17 + 0.3, f64::MAX] {
        let c = t.eval(DVec2::new(u, u));
        assert!(c.is_finite() && c.max_element() <= 3.0, "{u}: {c}");
    }
    assert_eq!(t.eval(DVec2::new(f64::NAN, 0.5)), Rgb::ZERO);
    assert_eq!(t.eval(DVec2::new(0.5, f64::INFINITY)), Rgb::ZERO);
}

#[test]
fn builds_through_the_cache() {
    let dir = scratch("bitmap");
    std::fs::write(
        dir.join("g.pfm"),
        pfm_bytes(4, 2, false, |x, y| [x as f32, y as f32, 1.0]),
    )
    .unwrap();
    let mut cache = TextureCache::new(raystage_engine::SceneSource {
        path: None,
        dir: dir.clone(),
    });
    let b = Bitmap {
        path: "g.pfm".into(),
        raw: false,
        filter: Filter::Bilinear,
        to_uv: Transform::default(),
    };
    assert!(b.validate().is_ok());
    let t = b.build(&mut cache).unwrap();
    assert!(close(
        t.eval(DVec2::new(0.375, 0.75)),
        Rgb::new(1.0, 1.0, 1.0)
    ));
    let missing = Bitmap {
        path: "missing.png".into(),
        ..b.clone()
    };
    assert!(
        missing
            .build(&mut cache)
            .unwrap_err()
            .contains("missing.png")
    );
    let empty = Bitmap {
        path: String::new(),
        ..b
    };
    assert!(empty.validate().is_err());
}
