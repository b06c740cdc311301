//! References for `raystage converge`: a given image (PFM or what `image` reads), or a
//! high-sample render cached under a hash of the scene text and the settings.

use std::path::Path;

use anyhow::{Context, Result, ensure};
use raystage_core::SamplerKind;
use raystage_engine::Film;

use super::{Reference, load, render};

/// FNV-1a, 64 bit: a cache key stable across runs and compiler versions.
#[must_use]
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Seed of automatic references: different streams from the measured renders'.
const REFERENCE_SEED: u64 = 0x7e5e_7e5e_0000_0001;

/// The automatic reference: `spp` samples per pixel with `kind`, cached in `cache_dir` under a
/// hash of the scene text and the settings.
pub fn auto_reference(
    scene: &Path,
    size: Option<(u32, u32)>,
    kind: SamplerKind,
    spp: u32,
    cache_dir: &Path,
) -> Result<Reference> {
    let text = std::fs::read(scene).with_context(|| format!("cannot read {}", scene.display()))?;
    let mut e = load(scene, size)?;
    let key = format!("v2|{:?}|{kind}|{spp}|{REFERENCE_SEED}", e.settings());
    let mut bytes = text;
    bytes.extend_from_slice(key.as_bytes());
    let hash = fnv1a(&bytes);
    let stem = scene
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    let path = cache_dir.join(format!("{stem}-{hash:016x}.pfm"));
    let meta = path.with_extension("txt");
    if path.is_file() {
        let film = read_pfm(&path)?;
        let estimated = std::fs::read_to_string(&meta)
            .ok()
            .and_then(|s| s.trim().parse().ok());
        return Ok(Reference {
            film,
            estimated,
            source: format!("{} (cached)", path.display()),
        });
    }
    let seed = e.settings().seed ^ REFERENCE_SEED;
    let (film, seconds, stats) = render(&mut e, kind, spp, seed)?;
    let estimated = stats.and_then(|s| s.estimate()).map(|e| e.rms);
    std::fs::create_dir_all(cache_dir)
        .with_context(|| format!("cannot create {}", cache_dir.display()))?;
    raystage_engine::output::write_atomic(&path, &raystage_engine::output::encode_pfm(&film))
        .map_err(anyhow::Error::msg)?;
    if let Some(est) = estimated {
        std::fs::write(&meta, format!("{est:e}\n"))?;
    }
    Ok(Reference {
        film,
        estimated,
        source: format!("{} (rendered in {seconds:.1} s)", path.display()),
    })
}

/// Reads a reference image: PFM as linear floats, anything else through `image` as value/255.
pub fn read_reference(path: &Path) -> Result<Film> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("pfm"))
    {
        return read_pfm(path);
    }
    let img = image::open(path)
        .with_context(|| format!("cannot read {}", path.display()))?
        .to_rgb32f();
    Ok(Film {
        width: img.width(),
        height: img.height(),
        pixels: img
            .pixels()
            .map(|p| raystage_core::Rgb::new(p[0].into(), p[1].into(), p[2].into()))
            .collect(),
    })
}

/// Reads a colour PFM (`PF`), either byte order, bottom row first.
pub fn read_pfm(path: &Path) -> Result<Film> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut fields = Vec::new();
    let mut at = 0;
    while fields.len() < 4 {
        while at < bytes.len() && bytes[at].is_ascii_whitespace() {
            at += 1;
        }
        let start = at;
        while at < bytes.len() && !bytes[at].is_ascii_whitespace() {
            at += 1;
        }
        ensure!(at > start, "{}: truncated PFM header", path.display());
        fields.push(String::from_utf8_lossy(&bytes[start..at]).into_owned());
    }
    at += 1; // the single whitespace byte after the scale
    ensure!(fields[0] == "PF", "{}: not a colour PFM", path.display());
    let w: u32 = fields[1].parse().context("PFM width")?;
    let h: u32 = fields[2].parse().context("PFM height")?;
    let scale: f64 = fields[3].parse().context("PFM scale")?;
    let little = scale < 0.0;
    let n = w as usize * h as usize;
    ensure!(
        bytes.len() >= at + n * 12,
        "{}: PFM data is truncated",
        path.display()
    );
    let mut pixels = vec![raystage_core::Rgb::ZERO; n];
    for row in 0..h as usize {
        let y = h as usize - 1 - row;
        for x in 0..w as usize {
            let mut c = [0.0; 3];
            for (ch, v) in c.iter_mut().enumerate() {
                let k = at + ((row * w as usize + x) * 3 + ch) * 4;
                let b = [bytes[k], bytes[k + 1], bytes[k + 2], bytes[k + 3]];
                *v = f64::from(if little {
                    f32::from_le_bytes(b)
                } else {
                    f32::from_be_bytes(b)
                });
            }
            pixels[y * w as usize + x] = raystage_core::Rgb::from_array(c);
        }
    }
    Ok(Film {
        width: w,
        height: h,
        pixels: pixels.into(),
    })
}
