//! Golden-image test: a small deterministic scene against a checked-in render.
//!
//! Tolerance: at least 99.5% of channels within 2 levels and PSNR >= 40 dB. Dithering turns a
//! last-bit change of a float into a one-level flip that spreads along the error-diffusion
//! path, so exact equality would test the compiler, not the renderer. On failure the test
//! writes `target/test-scratch/golden/{actual,diff}.png`. Set `RAYSTAGE_BLESS=1` to rewrite
//! the golden file after an intended change (then look at it).

use crate::common::*;

#[test]
fn small_scene_matches_golden_image() {
    let golden = root().join("tests/golden/golden-small.png");
    let (w, h, actual) = render_rgb8(&scene("test/golden-small.ron"));
    if std::env::var_os("RAYSTAGE_BLESS").is_some() {
        write_png(&golden, w, h, &actual);
    }
    let (gw, gh, expected) = read_rgb8(&golden);
    assert_eq!((w, h), (gw, gh), "size");
    let d = diff(&actual, &expected, 2);
    if d.within < 0.995 || d.psnr < 40.0 {
        let dir = scratch("golden");
        write_png(&dir.join("actual.png"), w, h, &actual);
        write_png(&dir.join("diff.png"), w, h, &diff_image(&actual, &expected));
        panic!("golden mismatch {d:?}; wrote {}", dir.display());
    }
}
