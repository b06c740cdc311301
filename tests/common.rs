//! Shared helpers: paths, rendering through the library, image comparison.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use raystage_engine::Engine;

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A scene file under `scenes/`.
pub fn scene(name: &str) -> PathBuf {
    root().join("scenes").join(name)
}

/// A fresh, empty scratch directory for one test.
pub fn scratch(test: &str) -> PathBuf {
    let dir = root().join("target").join("test-scratch").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

/// Runs the `raystage` binary.
pub fn raystage(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_raystage"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run raystage")
}

/// An engine with the default plugins and `scene` loaded.
pub fn engine_with(scene_path: &Path) -> Engine {
    let mut e = raystage_plugins::default_engine();
    raystage::load_scene(&mut e, scene_path).expect("scene loads");
    e
}

/// Renders and quantises like the output stage; returns RGB8 bytes.
pub fn render_rgb8(scene_path: &Path) -> (u32, u32, Vec<u8>) {
    let mut e = engine_with(scene_path);
    e.settings_mut().output = None;
    e.run().expect("render");
    let q = e
        .resources()
        .get::<raystage_engine::output::Quantized>()
        .expect("quantized");
    assert_eq!(q.levels, 256);
    (q.width, q.height, q.data.iter().map(|&v| v as u8).collect())
}

/// Reads an 8-bit RGB image (PNG or PPM).
pub fn read_rgb8(path: &Path) -> (u32, u32, Vec<u8>) {
    let img = image::open(path).unwrap_or_else(|e| panic!("open {}: {e}", path.display()));
    let rgb = img.to_rgb8();
    (rgb.width(), rgb.height(), rgb.into_raw())
}

/// Writes RGB8 bytes as PNG.
pub fn write_png(path: &Path, w: u32, h: u32, data: &[u8]) {
    image::save_buffer(path, data, w, h, image::ExtendedColorType::Rgb8).expect("write png");
}

/// Per-channel comparison figures of two equally sized RGB8 images.
#[derive(Debug)]
#[allow(dead_code)] // printed in failure messages
pub struct Diff {
    /// Fraction of channels within `tol` levels.
    pub within: f64,
    /// Largest channel difference.
    pub max: u8,
    /// Mean absolute channel difference.
    pub mean: f64,
    /// PSNR in dB (infinite for identical images).
    pub psnr: f64,
}

/// Compares `a` and `b` channel by channel with tolerance `tol`.
pub fn diff(a: &[u8], b: &[u8], tol: u8) -> Diff {
    assert_eq!(a.len(), b.len(), "image sizes differ");
    let mut within = 0usize;
    let mut max = 0u8;
    let mut sum = 0f64;
    let mut sq = 0f64;
    for (x, y) in a.iter().zip(b) {
        let d = x.abs_diff(*y);
        within += usize::from(d <= tol);
        max = max.max(d);
        sum += f64::from(d);
        sq += f64::from(d) * f64::from(d);
    }
    let n = a.len() as f64;
    let mse = sq / n;
    Diff {
        within: within as f64 / n,
        max,
        mean: sum / n,
        psnr: if mse == 0.0 {
            f64::INFINITY
        } else {
            10.0 * (255.0 * 255.0 / mse).log10()
        },
    }
}

/// The difference image (|a - b| scaled by 8, clamped) for looking at failures.
pub fn diff_image(a: &[u8], b: &[u8]) -> Vec<u8> {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.abs_diff(*y).saturating_mul(8))
        .collect()
}
