//! Image files to linear RGB texels, shared by the `bitmap` texture and the `envmap`
//! emitter: OpenEXR (the `exr` crate: the first layer with R, G, B channels, half or float),
//! Radiance HDR and PNG/JPEG/PPM (the `image` crate), and PFM (read here). Integer formats
//! (8 or 16 bits per channel) hold sRGB-encoded values and are decoded to linear unless
//! `raw`; the float formats (EXR, HDR, PFM) are linear already, as in Mitsuba 3.
//!
//! Everything runs under size limits ([`MAX_FILE_BYTES`], [`MAX_SIDE`], [`MAX_TEXELS`]) that
//! are checked before the decoders allocate, so a malformed or hostile file is an error,
//! never a panic or an out-of-memory abort.

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::TextureCache;

/// Largest image side in texels.
pub const MAX_SIDE: u32 = 32768;
/// Most texels in one image (12 bytes each once decoded: 768 MiB at the limit).
pub const MAX_TEXELS: u64 = 1 << 26;
/// Largest image file read.
pub const MAX_FILE_BYTES: u64 = 1 << 30;
/// Most bytes the `image` crate's decoders may allocate.
pub const MAX_DECODE_BYTES: u64 = 1 << 30;

/// Decoded linear RGB texels, row 0 at the top of the image.
#[derive(Clone, Debug, PartialEq)]
pub struct BitmapImage {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major linear RGB, every value finite and >= 0.
    pub texels: Vec<[f32; 3]>,
}

/// sRGB transfer function to linear.
#[must_use]
pub fn srgb_to_linear(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// The file formats told apart by their first bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Exr,
    Pfm,
    RadianceHdr,
    /// Whatever the `image` crate recognises (PNG, JPEG, PPM).
    Other,
}

fn sniff(bytes: &[u8]) -> Format {
    match bytes {
        [0x76, 0x2f, 0x31, 0x01, ..] => Format::Exr,
        [b'P', b'F' | b'f', c, ..] if c.is_ascii_whitespace() => Format::Pfm,
        [b'#', b'?', ..] => Format::RadianceHdr,
        _ => Format::Other,
    }
}

fn check_size(width: u64, height: u64) -> Result<(), String> {
    if width == 0 || height == 0 {
        return Err(format!("image has zero size ({width} x {height})"));
    }
    if width > u64::from(MAX_SIDE) || height > u64::from(MAX_SIDE) {
        return Err(format!(
            "image is {width} x {height}; a side may be at most {MAX_SIDE} texels"
        ));
    }
    if width * height > MAX_TEXELS {
        return Err(format!(
            "image is {width} x {height}; images may have at most {MAX_TEXELS} texels"
        ));
    }
    Ok(())
}

impl BitmapImage {
    /// An image from `width * height` texels in raster order: `Err` for a size beyond the
    /// limits, a texel count that does not match, or a value that is not finite; negative
    /// values (float formats) become 0 (no BSDF or emitter accepts them).
    pub fn new(width: u32, height: u32, mut texels: Vec<[f32; 3]>) -> Result<Self, String> {
        check_size(u64::from(width), u64::from(height))?;
        if texels.len() as u64 != u64::from(width) * u64::from(height) {
            return Err(format!(
                "image of {width} x {height} needs {} texels, got {}",
                u64::from(width) * u64::from(height),
                texels.len()
            ));
        }
        for (i, t) in texels.iter_mut().enumerate() {
            if !t.iter().all(|v| v.is_finite()) {
                let w = width as usize;
                return Err(format!("texel ({}, {}) is not finite: {t:?}", i % w, i / w));
            }
            for v in t.iter_mut() {
                *v = v.max(0.0);
            }
        }
        Ok(Self {
            width,
            height,
            texels,
        })
    }

    /// Decodes a file's bytes (the format from its first bytes, not its name); integer
    /// formats are sRGB-decoded unless `raw`.
    pub fn decode(bytes: &[u8], raw: bool) -> Result<Self, String> {
        match sniff(bytes) {
            Format::Exr => decode_exr(bytes),
            Format::Pfm => {
                let (w, h, texels) = decode_pfm(bytes)?;
                Self::new(w, h, texels)
            }
            Format::RadianceHdr => decode_with_image(bytes, Some(image::ImageFormat::Hdr), raw),
            Format::Other => decode_with_image(bytes, None, raw),
        }
    }

    /// Reads and decodes a file (see [`BitmapImage::decode`]); the error names the file.
    pub fn load(path: &Path, raw: bool) -> Result<Self, String> {
        let size = std::fs::metadata(path)
            .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?
            .len();
        if size > MAX_FILE_BYTES {
            return Err(format!(
                "`{}` is {size} bytes; image files may have at most {MAX_FILE_BYTES}",
                path.display()
            ));
        }
        let bytes =
            std::fs::read(path).map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
        Self::decode(&bytes, raw).map_err(|e| format!("cannot decode `{}`: {e}", path.display()))
    }
}

/// The image of file `name` (resolved against the scene's directory), decoded once per file
/// and `raw` through `cache`.
pub fn cached_image(
    cache: &mut TextureCache,
    name: &str,
    raw: bool,
) -> Result<Arc<BitmapImage>, String> {
    let path = cache.resolve(name)?;
    let key: (PathBuf, bool) = (path.canonicalize().unwrap_or_else(|_| path.clone()), raw);
    if let Some(i) = cache.images.get(&key) {
        return Ok(Arc::clone(i));
    }
    let image = Arc::new(BitmapImage::load(&path, raw)?);
    cache.images.insert(key, Arc::clone(&image));
    Ok(image)
}

/// PNG, JPEG, PPM and Radiance HDR through the `image` crate, under its memory limits.
fn decode_with_image(
    bytes: &[u8],
    format: Option<image::ImageFormat>,
    raw: bool,
) -> Result<BitmapImage, String> {
    let reader = || -> Result<image::ImageReader<Cursor<&[u8]>>, String> {
        let mut r = image::ImageReader::new(Cursor::new(bytes));
        match format {
            Some(f) => r.set_format(f),
            None => {
                r = r
                    .with_guessed_format()
                    .map_err(|e| format!("not a readable image: {e}"))?;
            }
        }
        if r.format().is_none() {
            return Err(
                "not a supported image format (EXR, Radiance HDR, PFM, PNG, JPEG or PPM)".into(),
            );
        }
        // Bound the decoder before it allocates: a 100-byte PNG can claim a gigapixel canvas.
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_SIDE);
        limits.max_image_height = Some(MAX_SIDE);
        limits.max_alloc = Some(MAX_DECODE_BYTES);
        r.limits(limits);
        Ok(r)
    };
    // The header alone first: the texel limit is tighter than the decoder's memory limit.
    let (w, h) = reader()?
        .into_dimensions()
        .map_err(|e| format!("not a readable image: {e}"))?;
    check_size(u64::from(w), u64::from(h))?;
    let img = reader()?
        .decode()
        .map_err(|e| format!("not a readable image: {e}"))?;
    let (w, h) = (img.width(), img.height());
    check_size(u64::from(w), u64::from(h))?;
    let color = img.color();
    let bits = color.bits_per_pixel() / u16::from(color.channel_count());
    let texels: Vec<[f32; 3]> = if bits >= 32 {
        // Float data (Radiance HDR): linear.
        img.into_rgb32f().pixels().map(|p| p.0).collect()
    } else if bits <= 8 {
        let lut: Vec<f32> = (0..=255u8)
            .map(|v| {
                let x = f64::from(v) / 255.0;
                (if raw { x } else { srgb_to_linear(x) }) as f32
            })
            .collect();
        img.into_rgb8()
            .pixels()
            .map(|p| p.0.map(|v| lut[usize::from(v)]))
            .collect()
    } else {
        let decode = |v: u16| {
            let x = f64::from(v) / f64::from(u16::MAX);
            (if raw { x } else { srgb_to_linear(x) }) as f32
        };
        img.into_rgb16().pixels().map(|p| p.0.map(decode)).collect()
    };
    BitmapImage::new(w, h, texels)
}

/// OpenEXR: the first layer with R, G and B channels (alpha and other channels ignored),
/// its largest resolution level, half or float samples.
fn decode_exr(bytes: &[u8]) -> Result<BitmapImage, String> {
    use exr::prelude::{ReadChannels as _, ReadLayers as _};
    let meta = exr::meta::MetaData::read_from_buffered(Cursor::new(bytes), false)
        .map_err(|e| format!("not a readable OpenEXR file: {e}"))?;
    let has =
        |h: &exr::meta::header::Header, name: &str| h.channels.list.iter().any(|c| c.name.eq(name));
    let header = meta
        .headers
        .iter()
        .find(|h| has(h, "R") && has(h, "G") && has(h, "B"))
        .ok_or("the OpenEXR file has no layer with R, G and B channels")?;
    let size = header.layer_size;
    check_size(size.0 as u64, size.1 as u64)?;
    let image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .rgb_channels(
            |size, _| (size.0, vec![[0.0f32; 3]; size.0 * size.1]),
            |(w, texels): &mut (usize, Vec<[f32; 3]>), pos, (r, g, b): (f32, f32, f32)| {
                texels[pos.1 * *w + pos.0] = [r, g, b];
            },
        )
        .first_valid_layer()
        .all_attributes()
        .non_parallel()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| format!("not a readable OpenEXR file: {e}"))?;
    let layer = image.layer_data;
    let (w, h) = (layer.size.0, layer.size.1);
    check_size(w as u64, h as u64)?;
    BitmapImage::new(w as u32, h as u32, layer.channel_data.pixels.1)
}

/// A PFM file's size and texels (row 0 at the top): colour (`PF`) or grey (`Pf`, copied to
/// the three channels), either byte order (the scale's sign), bottom row first in the file.
pub fn decode_pfm(bytes: &[u8]) -> Result<(u32, u32, Vec<[f32; 3]>), String> {
    let mut fields = Vec::with_capacity(4);
    let mut at = 0;
    while fields.len() < 4 {
        while at < bytes.len() && bytes[at].is_ascii_whitespace() {
            at += 1;
        }
        let start = at;
        while at < bytes.len() && !bytes[at].is_ascii_whitespace() && at - start < 64 {
            at += 1;
        }
        if at == start {
            return Err("truncated PFM header".into());
        }
        fields.push(String::from_utf8_lossy(&bytes[start..at]).into_owned());
    }
    // Exactly one whitespace byte separates the scale from the raster.
    at += 1;
    let channels = match fields[0].as_str() {
        "PF" => 3,
        "Pf" => 1,
        other => return Err(format!("not a PFM file (magic `{other}`)")),
    };
    let number = |i: usize, what: &str| -> Result<u64, String> {
        fields[i]
            .parse::<u64>()
            .map_err(|_| format!("PFM {what} `{}` is not a whole number", fields[i]))
    };
    let (w, h) = (number(1, "width")?, number(2, "height")?);
    check_size(w, h)?;
    let scale: f64 = fields[3]
        .parse()
        .map_err(|_| format!("PFM scale `{}` is not a number", fields[3]))?;
    if !(scale.is_finite() && scale != 0.0) {
        return Err(format!(
            "PFM scale must be finite and non-zero, got {scale}"
        ));
    }
    let little = scale < 0.0;
    let (w, h) = (w as usize, h as usize);
    let needed = w * h * channels * 4;
    if bytes.len().saturating_sub(at) < needed {
        return Err(format!(
            "PFM data is truncated: {w} x {h} needs {needed} bytes of samples"
        ));
    }
    let raster = &bytes[at..at + needed];
    let sample = |k: usize| {
        let b = [raster[k], raster[k + 1], raster[k + 2], raster[k + 3]];
        if little {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }
    };
    let mut texels = vec![[0.0f32; 3]; w * h];
    for (row, line) in raster.chunks_exact(w * channels * 4).enumerate() {
        let y = h - 1 - row;
        let base = row * w * channels * 4;
        debug_assert_eq!(line.len(), w * channels * 4);
        for x in 0..w {
            let k = base + x * channels * 4;
            texels[y * w + x] = if channels == 3 {
                [sample(k), sample(k + 4), sample(k + 8)]
            } else {
                [sample(k); 3]
            };
        }
    }
    Ok((w as u32, h as u32, texels))
}

#[cfg(test)]
#[path = "image_file_tests.rs"]
pub(crate) mod tests;
