//! Quantisation with Floyd-Steinberg dithering, and image files (PPM, PNG, PFM).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::Film;
use raystage_core::Rgb;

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
    pub data: crate::PixelBuf<u16>,
}

/// Legacy quantisation: `v * D`, clamped to `[0, D-1]`, floored; the error after clamping is
/// diffused per channel in raster order (7/16 right, 3/16 down-left, 5/16 down, 1/16
/// down-right). Non-finite values count as 0.
#[must_use]
pub fn quantize_dither(film: &Film, levels: u32) -> Quantized {
    quantize_dither_with(film, levels, raystage_core::FilmTransfer::Display)
}

/// [`quantize_dither`] of the film's values encoded by `transfer` (sRGB for linear films).
#[must_use]
pub fn quantize_dither_with(
    film: &Film,
    levels: u32,
    transfer: raystage_core::FilmTransfer,
) -> Quantized {
    let mut q = RowDither::new(film.width, film.height, levels).with_transfer(transfer);
    q.push(&film.pixels);
    q.finish()
}

/// [`quantize_dither`] fed the film's rows in order, any number at a time: the tile loop
/// hands it each band as soon as the bands above it are done, so the dithering runs while
/// the rest renders ([`crate::RowSink`]). Any grouping of the rows gives the whole film's
/// result, bit for bit (every pixel's error still receives its shares in raster order).
pub struct RowDither {
    width: usize,
    height: usize,
    levels: u32,
    /// Encoding of film values before quantising.
    transfer: raystage_core::FilmTransfer,
    /// Rows pushed so far.
    y: usize,
    /// `rows[j]`: what row `y + j` has received from the row above it.
    rows: Vec<Vec<Slot>>,
    data: crate::PixelBuf<u16>,
}

impl RowDither {
    /// A quantisation of a `width` x `height` film to `levels` levels, no row pushed yet.
    #[must_use]
    pub fn new(width: u32, height: u32, levels: u32) -> Self {
        let (w, h) = (width as usize, height as usize);
        Self {
            width: w,
            height: h,
            levels,
            transfer: raystage_core::FilmTransfer::Display,
            y: 0,
            rows: (0..=ROWS_AT_ONCE).map(|_| vec![[0.0; 4]; w + 2]).collect(),
            // Zeroed and untouched: its pages fault in as the rows are written, a huge page
            // at a time ([`crate::PixelBuf`]), not 4 KiB at a time (450 faults of 640x480).
            data: crate::PixelBuf::zeroed(w * h * 3),
        }
    }

    /// The same quantisation of film values encoded by `transfer`.
    #[must_use]
    pub fn with_transfer(mut self, transfer: raystage_core::FilmTransfer) -> Self {
        self.transfer = transfer;
        self
    }

    /// Dithers the next whole rows of the film (`pixels`: row [`RowDither::rows_done`]
    /// first).
    ///
    /// # Panics
    /// If `pixels` is not whole rows or runs past the film's last row.
    pub fn push(&mut self, pixels: &[Rgb]) {
        if pixels.is_empty() {
            return;
        }
        let n = pixels.len() / self.width.max(1);
        assert!(
            n * self.width == pixels.len() && self.y + n <= self.height,
            "{} pixels are not whole rows of the {}x{} film below row {}",
            pixels.len(),
            self.width,
            self.height,
            self.y
        );
        if self.transfer == raystage_core::FilmTransfer::Display {
            dither(self, pixels);
        } else {
            let t = self.transfer;
            let encoded: Vec<Rgb> = pixels
                .iter()
                .map(|c| Rgb::new(t.encode(c.x), t.encode(c.y), t.encode(c.z)))
                .collect();
            dither(self, &encoded);
        }
    }

    /// Rows pushed so far.
    #[must_use]
    pub fn rows_done(&self) -> usize {
        self.y
    }

    /// The quantised image.
    ///
    /// # Panics
    /// In debug builds, if rows are missing.
    #[must_use]
    pub fn finish(self) -> Quantized {
        debug_assert_eq!(self.y, self.height, "rows missing");
        Quantized {
            width: self.width as u32,
            height: self.height as u32,
            levels: self.levels,
            data: self.data,
        }
    }
}

raystage_core::simd_dispatch!(
    /// [`dither_rows`] compiled for the widest SIMD the CPU has (a pixel's three channels
    /// are one vector).
    fn dither(q: &mut RowDither, pixels: &[Rgb]) => dither_rows
);

/// A pixel's pending error, three channels and a zero, so one vector holds it.
type Slot = [f64; 4];

/// Rows dithered at once (four measured slower than two: the loop is then no longer waiting
/// on the chains).
const ROWS_AT_ONCE: usize = 2;

/// Floyd-Steinberg over whole rows `pixels` (the film's from row `q.y` on),
/// [`ROWS_AT_ONCE`] rows at once, each two pixels behind the one above: pixel `(x, y + 1)`
/// needs the errors of `(x - 1..=x + 1, y)`, and every slot still receives its additions in
/// raster order, so the result is the one-row loop's, bit for bit. The rows' error chains
/// overlap in the CPU (the one-row loop waits on one at a time).
#[inline(always)]
fn dither_rows(q: &mut RowDither, pixels: &[Rgb]) {
    const K: usize = ROWS_AT_ONCE;
    let w = q.width;
    let n = pixels.len() / w;
    let y0 = q.y;
    let d = Dither {
        pixels,
        y0,
        d: f64::from(q.levels),
        w,
    };
    let (rows, data) = (&mut q.rows, &mut q.data[..]);
    let mut y = y0;
    while y < y0 + n {
        let k = if y0 + n - y >= K { K } else { 1 };
        if k == K {
            d.block::<K>(data, y, rows);
        } else {
            d.block::<1>(data, y, rows);
        }
        rows.swap(0, k);
        for r in &mut rows[1..=k] {
            r.fill([0.0; 4]);
        }
        y += k;
    }
    q.y = y;
}

/// One push's constants: its rows `pixels` start at film row `y0`.
struct Dither<'a> {
    pixels: &'a [Rgb],
    y0: usize,
    d: f64,
    w: usize,
}

impl Dither<'_> {
    /// Rows `y..y + K`, row `y + j` from `rows[j]` into `rows[j + 1]`, `2 j` pixels behind.
    #[inline(always)]
    fn block<const K: usize>(&self, data: &mut [u16], y: usize, rows: &mut [Vec<Slot>]) {
        let w = self.w;
        // The 7/16 each row passes to its next pixel, kept out of memory (a store and a
        // reload in the chain).
        let mut right = [[0.0; 4]; K];
        for x in 0..w + 2 * (K - 1) {
            for j in 0..K {
                if x >= 2 * j && x - 2 * j < w {
                    let (upper, lower) = rows.split_at_mut(j + 1);
                    self.pixel(
                        data,
                        y + j,
                        x - 2 * j,
                        &upper[j],
                        &mut lower[0],
                        &mut right[j],
                    );
                }
            }
        }
    }

    /// Quantises pixel `(x, y)` with what it received from above in `above[x + 1]` and from
    /// the left in `right`, and diffuses the rest to `right` and `below` (the row below).
    /// Its error is `above + left` as the one-row loop adds it (the left pixel's share comes
    /// last in raster order; every share is `>= 0`, so no sum is `-0`).
    #[inline(always)]
    fn pixel(
        &self,
        data: &mut [u16],
        y: usize,
        x: usize,
        above: &[Slot],
        below: &mut [Slot],
        right: &mut Slot,
    ) {
        let (d, w) = (self.d, self.w);
        let max = d - 1.0;
        let c = self.pixels[(y - self.y0) * w + x];
        let c = [c.x, c.y, c.z, 0.0];
        let e = above[x + 1];
        let mut err = [0.0; 4];
        let mut q = [0.0; 4];
        for ch in 0..4 {
            let v = if c[ch].is_finite() { c[ch] * d } else { 0.0 };
            let clamped = (v + (e[ch] + right[ch])).clamp(0.0, max);
            q[ch] = clamped.trunc();
            err[ch] = clamped - q[ch];
        }
        let out = &mut data[(y * w + x) * 3..][..3];
        for ch in 0..3 {
            out[ch] = q[ch] as u16;
        }
        let [b0, b1, b2] = &mut below[x..x + 3] else {
            unreachable!("three slots")
        };
        for ch in 0..4 {
            right[ch] = err[ch] * 7.0 / 16.0;
            b0[ch] += err[ch] * 3.0 / 16.0;
            b1[ch] += err[ch] * 5.0 / 16.0;
            b2[ch] += err[ch] * 1.0 / 16.0;
        }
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
    let mut out = Vec::with_capacity(q.data.len() * if q.levels > 256 { 2 } else { 1 } + 32);
    write_ppm(q, &mut out).expect("writing to a vector cannot fail");
    out
}

/// Writes a quantised image as P6 PPM to `w`, a chunk of samples at a time (no copy of the
/// whole image is made: for a file, its pages would be one more megabyte to fault in).
pub fn write_ppm(q: &Quantized, w: &mut impl Write) -> std::io::Result<()> {
    let maxval = q.levels - 1;
    const CHUNK: usize = 1 << 15;
    let mut buf = Vec::with_capacity(2 * CHUNK + 32);
    // The header goes out with the first chunk: formatted straight into a file, it was a
    // write call per piece (seven).
    write!(buf, "P6\n{} {}\n{}\n", q.width, q.height, maxval)?;
    if q.data.is_empty() {
        return w.write_all(&buf);
    }
    for (i, chunk) in q.data.chunks(CHUNK).enumerate() {
        if i > 0 {
            buf.clear();
        }
        if maxval < 256 {
            buf.extend(chunk.iter().map(|&v| v as u8));
        } else {
            buf.extend(chunk.iter().flat_map(|v| v.to_be_bytes()));
        }
        w.write_all(&buf)?;
    }
    Ok(())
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

/// Writes `bytes` to `path` atomically: a temporary file beside it, then moved into place in
/// one step (swapped with the old file, or renamed), so that a failure never leaves a
/// half-written image and no reader ever sees one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    write_atomic_with(path, false, |w| w.write_all(bytes))
}

/// [`write_atomic`], with the file flushed to the disk before the rename (`fsync`): it then
/// also survives a crash of the machine, at the cost of a disk flush.
pub fn write_atomic_durable(path: &Path, bytes: &[u8]) -> Result<(), String> {
    write_atomic_with(path, true, |w| w.write_all(bytes))
}

/// [`write_atomic`] of what `fill` writes ([`write_atomic_durable`] if `durable`).
pub fn write_atomic_with(
    path: &Path,
    durable: bool,
    fill: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
) -> Result<(), String> {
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
        fill(&mut f)?;
        if durable {
            f.sync_all()?;
        }
        drop(f);
        replace(&tmp, path)?;
        if durable {
            // The rename itself is durable only once the directory is.
            std::fs::File::open(dir)?.sync_all()?;
        }
        Ok::<_, std::io::Error>(())
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot write `{}`: {e}", path.display())
    })
}

/// Moves `tmp` to `path` in one step that readers see whole: the old file at `path`, if
/// any, is left at `tmp` and removed. On Linux an existing `path` is swapped with `tmp`
/// (`renameat2` with `RENAME_EXCHANGE`): a plain rename over an existing file makes ext4
/// start writing the new file's blocks out inside the call (its `auto_da_alloc` guard for
/// programs that never `fsync`), about a millisecond here; the swap is not so guarded.
/// Durability is what [`write_atomic_durable`] is for.
fn replace(tmp: &Path, path: &Path) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::ffi::OsStrExt;
        let c = |p: &Path| std::ffi::CString::new(p.as_os_str().as_bytes());
        // Only a file is swapped: a swap would move a directory in the way aside, where a
        // rename fails.
        let is_file = std::fs::symlink_metadata(path).is_ok_and(|m| !m.is_dir());
        if let (true, Ok(from), Ok(to)) = (is_file, c(tmp), c(path)) {
            // SAFETY: both are NUL-terminated strings that outlive the call.
            let swapped = unsafe {
                libc::renameat2(
                    libc::AT_FDCWD,
                    from.as_ptr(),
                    libc::AT_FDCWD,
                    to.as_ptr(),
                    libc::RENAME_EXCHANGE,
                )
            } == 0;
            if swapped {
                // `tmp` now names the old image. If it cannot go, the new image is still
                // in place; a stray hidden file is the lesser failure.
                let _ = std::fs::remove_file(tmp);
                return Ok(());
            }
            // No swap on this file system or kernel (EINVAL, ENOSYS), or the file went
            // meanwhile: the plain rename below.
        }
    }
    std::fs::rename(tmp, path)
}

#[cfg(test)]
mod tests;
