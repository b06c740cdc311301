//! Quantisation with Floyd-Steinberg dithering, and image files (PPM, PNG, PFM).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::Film;

/// A quantised image: `levels` levels per channel, values in `0..levels`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Quantized {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Levels D per channel (PPM maxval is D - 1).
    pub levels: u32,
    /// RGB triples in raster order.
    pub data: Vec<u16>,
}

/// Legacy quantisation: `v * D`, clamped to `[0, D-1]`, floored; the error after clamping is
/// diffused per channel in raster order (7/16 right, 3/16 down-left, 5/16 down, 1/16
/// down-right). Non-finite values count as 0.
#[must_use]
pub fn quantize_dither(film: &Film, levels: u32) -> Quantized {
    let (w, h) = (film.width as usize, film.height as usize);
    let d = f64::from(levels);
    let max = d - 1.0;
    let mut data = vec![0u16; w * h * 3];
    // Two rows of pending error per channel are enough for raster-order diffusion.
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
    Quantized {
        width: film.width,
        height: film.height,
        levels,
        data,
    }
}

/// Output file formats, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// Binary PPM (P6), maxval D - 1.
    Ppm,
    /// 8-bit PNG (16-bit when D > 256); levels rescaled to the full range.
    Png,
    /// Linear float PFM (undithered film).
    Pfm,
}

impl ImageFormat {
    /// The format for a file name, or an error naming the supported extensions.
    pub fn from_path(path: &Path) -> Result<Self, String> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("ppm") => Ok(Self::Ppm),
            Some("png") => Ok(Self::Png),
            Some("pfm") => Ok(Self::Pfm),
            _ => Err(format!(
                "cannot tell the image format of `{}`; use a .ppm, .png or .pfm file name",
                path.display()
            )),
        }
    }
}

/// Encodes a quantised image as P6 PPM.
#[must_use]
pub fn encode_ppm(q: &Quantized) -> Vec<u8> {
    let maxval = q.levels - 1;
    let mut out = format!("P6\n{} {}\n{}\n", q.width, q.height, maxval).into_bytes();
    if maxval < 256 {
        out.extend(q.data.iter().map(|&v| v as u8));
    } else {
        for v in &q.data {
            out.extend_from_slice(&v.to_be_bytes());
        }
    }
    out
}

/// Encodes a quantised image as PNG, rescaling `0..D` to the PNG's bit depth.
pub fn encode_png(q: &Quantized) -> Result<Vec<u8>, String> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    let enc = image::codecs::png::PngEncoder::new(&mut out);
    let maxval = f64::from(q.levels - 1);
    let res = if q.levels <= 256 {
        let bytes: Vec<u8> = if q.levels == 256 {
            q.data.iter().map(|&v| v as u8).collect()
        } else {
            q.data
                .iter()
                .map(|&v| (f64::from(v) * 255.0 / maxval).round() as u8)
                .collect()
        };
        enc.write_image(&bytes, q.width, q.height, image::ExtendedColorType::Rgb8)
    } else {
        let mut bytes = Vec::with_capacity(q.data.len() * 2);
        for &v in &q.data {
            let s = (f64::from(v) * 65535.0 / maxval).round() as u16;
            bytes.extend_from_slice(&s.to_be_bytes());
        }
        enc.write_image(&bytes, q.width, q.height, image::ExtendedColorType::Rgb16)
    };
    res.map_err(|e| format!("PNG encoding failed: {e}"))?;
    Ok(out)
}

/// Encodes the linear film as PFM (bottom row first, little-endian).
#[must_use]
pub fn encode_pfm(film: &Film) -> Vec<u8> {
    let mut out = format!("PF\n{} {}\n-1.0\n", film.width, film.height).into_bytes();
    for y in (0..film.height).rev() {
        for x in 0..film.width {
            let c = film.get(x, y);
            for ch in 0..3 {
                let v = if c[ch].is_finite() { c[ch] as f32 } else { 0.0 };
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    out
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, then a rename, so that a
/// failure never leaves a half-written image.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| format!("`{}` is not a file name", path.display()))?;
    let tmp: PathBuf = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot write `{}`: {e}", path.display())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use raystage_core::Rgb;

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
            data: vec![1, 2, 3, 4, 5, 6],
        };
        let b = encode_ppm(&q);
        assert!(b.starts_with(b"P6\n2 1\n255\n"));
        assert_eq!(&b[b.len() - 6..], &[1, 2, 3, 4, 5, 6]);
    }
}
