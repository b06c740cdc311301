//! Decoded images: PPM (P2/P3/P5/P6, any maxval) read here, PNG and JPEG through the
//! `image` crate, all under memory limits; texels are linear (value / maxval, no gamma).

use std::path::Path;

use raystage_core::Rgb;

/// A decoded image: linear texels in raster order, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageData {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pub(crate) texels: Vec<Rgb>,
    pub(crate) mean: Rgb,
}

impl ImageData {
    /// An image from `width * height` texels in raster order; `Err` for a zero size or a
    /// texel count that does not match.
    pub fn new(width: usize, height: usize, texels: Vec<Rgb>) -> Result<Self, String> {
        if width == 0 || height == 0 {
            return Err(format!("image has zero size ({width} x {height})"));
        }
        if width.checked_mul(height) != Some(texels.len()) {
            return Err(format!(
                "image of {width} x {height} needs {} texels, got {}",
                width.saturating_mul(height),
                texels.len()
            ));
        }
        let mean = texels.iter().sum::<Rgb>() / texels.len() as f64;
        Ok(Self {
            width,
            height,
            texels,
            mean,
        })
    }

    /// Decodes a file's bytes: PPM/PGM by their magic number, anything else by the `image`
    /// crate (PNG, JPEG). Alpha is ignored.
    pub fn decode(bytes: &[u8]) -> Result<Self, String> {
        if let [b'P', b'2' | b'3' | b'5' | b'6', ..] = bytes {
            return decode_pnm(bytes);
        }
        // Bound the decoder's memory before it allocates: a 100-byte PNG can claim a
        // gigapixel canvas (found by fuzzing).
        let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| format!("not a readable image (PPM, PNG or JPEG): {e}"))?;
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(MAX_SIDE);
        limits.max_image_height = Some(MAX_SIDE);
        limits.max_alloc = Some(MAX_DECODE_BYTES);
        reader.limits(limits);
        let img = reader
            .decode()
            .map_err(|e| format!("not a readable image (PPM, PNG or JPEG): {e}"))?;
        if u64::from(img.width()) * u64::from(img.height()) > MAX_TEXELS {
            return Err(format!(
                "image is {}x{}; textures may have at most {MAX_TEXELS} texels",
                img.width(),
                img.height()
            ));
        }
        let (w, h) = (img.width() as usize, img.height() as usize);
        let color = img.color();
        let texels = if color.bytes_per_pixel() / color.channel_count() > 1 {
            let max = f64::from(u16::MAX);
            img.to_rgb16()
                .pixels()
                .map(|p| Rgb::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])) / max)
                .collect()
        } else {
            img.to_rgb8()
                .pixels()
                .map(|p| Rgb::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])) / 255.0)
                .collect()
        };
        Self::new(w, h, texels)
    }

    /// Reads and decodes a file; the error names the file.
    pub fn load(path: &Path) -> Result<Self, String> {
        let bytes = std::fs::read(path)
            .map_err(|e| format!("cannot read image {}: {e}", path.display()))?;
        Self::decode(&bytes).map_err(|e| format!("image {}: {e}", path.display()))
    }

    /// Width in texels.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in texels.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Mean colour of all texels.
    #[must_use]
    pub fn mean(&self) -> Rgb {
        self.mean
    }

    /// The texel at column `x`, row `y` (row 0 at the top), clamped to the edge.
    #[must_use]
    pub fn texel(&self, x: i64, y: i64) -> Rgb {
        let clamp = |v: i64, n: usize| v.clamp(0, n as i64 - 1) as usize;
        self.texels[clamp(y, self.height) * self.width + clamp(x, self.width)]
    }

    /// Nearest texel to image position `(x, y)` in texel units (legacy truncation; NaN and
    /// out-of-range positions clamp to the edge).
    #[must_use]
    pub fn nearest(&self, x: f64, y: f64) -> Rgb {
        // Float-to-int casts saturate and send NaN to 0, so this never panics.
        self.texel(x.floor() as i64, y.floor() as i64)
    }
}

/// PPM (P3 plain, P6 raw) and PGM (P2, P5), any maxval 1..=65535; raw samples above 255 are
/// two bytes, big-endian (netpbm).
/// Largest texture side in pixels.
pub const MAX_SIDE: u32 = 16384;
/// Most texels in one texture (24 bytes each once decoded: 1.5 GiB at the limit).
pub const MAX_TEXELS: u64 = 1 << 26;
/// Most bytes the image decoder may allocate.
pub const MAX_DECODE_BYTES: u64 = 512 << 20;

fn decode_pnm(bytes: &[u8]) -> Result<ImageData, String> {
    let mut r = PnmReader { bytes, pos: 2 };
    let (plain, channels) = match bytes[1] {
        b'2' => (true, 1),
        b'3' => (true, 3),
        b'5' => (false, 1),
        _ => (false, 3),
    };
    let width = r.number("width")?;
    let height = r.number("height")?;
    let maxval = r.number("maxval")?;
    if !(1..=65535).contains(&maxval) {
        return Err(format!("PPM maxval must be in 1..=65535, got {maxval}"));
    }
    if width == 0 || height == 0 {
        return Err(format!("image has zero size ({width} x {height})"));
    }
    let samples = width
        .checked_mul(height)
        .and_then(|n| n.checked_mul(channels))
        .ok_or_else(|| format!("PPM size {width} x {height} is too large"))?;
    if (width as u64) * (height as u64) > MAX_TEXELS {
        return Err(format!(
            "image is {width}x{height}; textures may have at most {MAX_TEXELS} texels"
        ));
    }
    let sample_bytes = if maxval > 255 { 2 } else { 1 };
    // Check the data is there before allocating for it: a header may claim any size.
    let rest = bytes.len().saturating_sub(r.pos);
    let needed = if plain {
        samples.saturating_mul(2) - 1
    } else {
        samples * sample_bytes + 1
    };
    if rest < needed {
        return Err(format!(
            "PPM data is truncated: {width} x {height} needs {samples} samples, the file is too short"
        ));
    }
    let mut values = Vec::with_capacity(samples);
    if plain {
        for i in 0..samples {
            values.push(
                r.number("sample")
                    .map_err(|e| format!("{e} (sample {i})"))?,
            );
        }
    } else {
        // Exactly one whitespace byte separates maxval from the raster.
        r.pos += 1;
        let raster = &bytes[r.pos..r.pos + samples * sample_bytes];
        if sample_bytes == 1 {
            values.extend(raster.iter().map(|&b| usize::from(b)));
        } else {
            values.extend(
                raster
                    .chunks_exact(2)
                    .map(|c| usize::from(u16::from_be_bytes([c[0], c[1]]))),
            );
        }
    }
    if let Some(i) = values.iter().position(|&v| v > maxval) {
        return Err(format!("PPM sample {i} is {} > maxval {maxval}", values[i]));
    }
    let m = maxval as f64;
    let texels = values
        .chunks_exact(channels)
        .map(|c| {
            if channels == 1 {
                Rgb::splat(c[0] as f64 / m)
            } else {
                Rgb::new(c[0] as f64 / m, c[1] as f64 / m, c[2] as f64 / m)
            }
        })
        .collect();
    ImageData::new(width, height, texels)
}

/// Whitespace- and `#`-comment-separated decimal numbers (the PNM header and plain raster).
struct PnmReader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl PnmReader<'_> {
    fn number(&mut self, what: &str) -> Result<usize, String> {
        loop {
            match self.bytes.get(self.pos) {
                Some(b) if b.is_ascii_whitespace() => self.pos += 1,
                Some(b'#') => {
                    while self.bytes.get(self.pos).is_some_and(|&b| b != b'\n') {
                        self.pos += 1;
                    }
                }
                _ => break,
            }
        }
        let start = self.pos;
        let mut v: usize = 0;
        while let Some(&b) = self.bytes.get(self.pos).filter(|b| b.is_ascii_digit()) {
            v = v
                .checked_mul(10)
                .and_then(|v| v.checked_add(usize::from(b - b'0')))
                .ok_or_else(|| format!("PPM {what} is too large"))?;
            self.pos += 1;
        }
        if self.pos == start {
            return Err(match self.bytes.get(self.pos) {
                None => format!("PPM ends before the {what}"),
                Some(&b) => format!("PPM {what} expected, found byte {:?}", char::from(b)),
            });
        }
        Ok(v)
    }
}
