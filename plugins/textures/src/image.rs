//! Image textures: PPM (P3/P6, and grey P2/P5) read here, PNG and JPEG through the `image`
//! crate; legacy nearest-texel lookups for every mapping a shape can report.
//!
//! PPM is read by this module rather than the `image` crate because the crate rescales any
//! maxval other than 255 or 65535 to 8 bits with rounding (so maxval 100 would not give
//! `value / 100`), and it does not reject samples above maxval. Here a texel is exactly
//! `value / maxval`, linear, no gamma: the legacy rule (`legacy-format.md` 4.6).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use raystage_core::validate::check_positive;
use raystage_core::{Rgb, SurfaceHit, Texture, UvKind, Validate};
use raystage_engine::tables::TextureBinding;
use raystage_engine::{
    EngineBuilder, Need, Phase, Plugin, SceneSource, SceneTables, Stage, StageContext, StageError,
    TEXTURE_LOOKUP,
};
use serde::{Deserialize, Serialize};

/// Image texture component: a file (relative to the scene file's directory, then to the
/// working directory) and the repeat length of planar mapping.
///
/// Mapping follows the hit's parameterisation: spheres use the legacy angles (column
/// `ax * W / 2`, row `H - ay * H`), textured triangles their interpolated `uvs` (times
/// `(W, H)`), planes and polygons repeat the image every `scale` units along both plane axes
/// (row 0 at the plane's low second coordinate); shapes without a parameterisation get the
/// image's mean colour. Lookups take the nearest texel and clamp to the edge.
///
/// ```ron
/// { "Sphere": (center: (0, 0, 1), radius: 1), "Image": (path: "textures/earth2.ppm") }
/// { "Plane": (point: (0, 0, 0), normal: (0, 0, 1)), "Image": (path: "tile.png", scale: 2) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Image {
    /// Image file: PPM (P3, P6, any maxval 1..=65535), PNG or JPEG.
    pub path: String,
    /// Planar mapping: world units per repetition of the image (> 0).
    #[serde(default = "one")]
    pub scale: f64,
}

fn one() -> f64 {
    1.0
}

impl Validate for Image {
    fn validate(&self) -> Result<(), String> {
        if self.path.trim().is_empty() {
            return Err("image path must not be empty".into());
        }
        check_positive("image scale", self.scale)
    }
}

/// A decoded image: linear texels in raster order, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageData {
    width: usize,
    height: usize,
    texels: Vec<Rgb>,
    mean: Rgb,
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

/// An image bound to a surface: shared decoded data and the planar repeat length.
#[derive(Clone, Debug)]
pub struct ImageTexture {
    image: Arc<ImageData>,
    scale: f64,
}

impl ImageTexture {
    /// A texture over `image`, repeating every `scale` units on planar surfaces.
    #[must_use]
    pub fn new(image: Arc<ImageData>, scale: f64) -> Self {
        Self { image, scale }
    }

    /// The shared image.
    #[must_use]
    pub fn image(&self) -> &Arc<ImageData> {
        &self.image
    }
}

impl Texture for ImageTexture {
    fn eval(&self, hit: &SurfaceHit) -> Rgb {
        let img = &*self.image;
        let (w, h) = (img.width as f64, img.height as f64);
        let uv = hit.uv;
        match hit.uv_kind {
            // uv = (ax / 2, ay): column ax * W / 2, row H - ay * H (north at the top).
            UvKind::Spherical => img.nearest(uv.x * w, h - uv.y * h),
            // Fractions of the image, v down.
            UvKind::Barycentric => img.nearest(uv.x * w, uv.y * h),
            // Repeats every `scale` units; row 0 (the image's top) at the high-v end of each
            // tile, so that a plane seen from above with +y up shows the image upright.
            UvKind::Planar => {
                let f = |x: f64| (x / self.scale).rem_euclid(1.0);
                img.nearest(f(uv.x) * w, (1.0 - f(uv.y)) * h)
            }
            // Nothing to map by: a uniform colour that still looks like the image.
            UvKind::None => img.mean,
        }
    }
}

/// Resolves and decodes image files, each once: entities naming the same file (by canonical
/// path) share one [`ImageData`].
#[derive(Default)]
pub struct ImageCache {
    images: HashMap<PathBuf, Arc<ImageData>>,
}

impl ImageCache {
    /// The decoded image for scene path `name`; `Err` names every place tried or the file that
    /// failed to decode.
    pub fn load(&mut self, source: &SceneSource, name: &str) -> Result<Arc<ImageData>, String> {
        let path = source.resolve(name).map_err(|tried| {
            let tried: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
            format!("image `{name}` not found; tried {}", tried.join(", then "))
        })?;
        let key = std::fs::canonicalize(&path).unwrap_or(path);
        if let Some(img) = self.images.get(&key) {
            return Ok(Arc::clone(img));
        }
        let img = Arc::new(ImageData::load(&key)?);
        self.images.insert(key, Arc::clone(&img));
        Ok(img)
    }

    /// Number of distinct files decoded.
    #[must_use]
    pub fn len(&self) -> usize {
        self.images.len()
    }

    /// True when nothing was decoded.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.images.is_empty()
    }
}

/// Registers `Image` and the `gather-images` stage.
pub struct ImagePlugin;

impl Plugin for ImagePlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_tagged_component::<Image>("Image", &[TEXTURE_LOOKUP]);
        b.add_stage(
            Stage::world("gather-images", Phase::Extract, gather)
                .about("decode Image files (each once) and bind them to their objects")
                .needs(Need::entities::<Image>("Image"))
                .needs(Need::Resource("scene-tables"))
                .writes(&["texture:image"]),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let source = cx
        .resources
        .get::<SceneSource>()
        .cloned()
        .unwrap_or_default();
    let tables = cx
        .resources
        .get_mut::<SceneTables>()
        .ok_or_else(|| StageError::new("index-objects did not run"))?;
    let mut cache = ImageCache::default();
    for (e, img) in tables.entities_with::<Image>(cx.world) {
        img.validate().map_err(StageError::new)?;
        let data = cache.load(&source, &img.path).map_err(StageError::new)?;
        let slot = tables.add_texture(Box::new(ImageTexture::new(data, img.scale)));
        tables.texture_of.insert(e, TextureBinding::Slot(slot));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use raystage_core::{DVec2, DVec3, Ray, Shape};
    use raystage_shapes::sphere::spherical_uv;

    /// A W x H image whose texel (x, y) is (x / 100, y / 100, 0.5).
    fn coded(w: usize, h: usize) -> Arc<ImageData> {
        let texels = (0..h)
            .flat_map(|y| (0..w).map(move |x| Rgb::new(x as f64 / 100.0, y as f64 / 100.0, 0.5)))
            .collect();
        Arc::new(ImageData::new(w, h, texels).unwrap())
    }

    fn hit(uv: DVec2, uv_kind: UvKind) -> SurfaceHit {
        SurfaceHit {
            p: DVec3::ZERO,
            p_error: DVec3::ZERO,
            n: DVec3::Z,
            shading_n: DVec3::Z,
            uv,
            uv_kind,
        }
    }

    fn close(a: Rgb, b: Rgb) -> bool {
        (a - b).abs().max_element() < 1e-12
    }

    #[test]
    fn ppm_p3_p6_and_maxval_15() {
        let p3 = b"P3\n# a comment\n2 1\n15\n0 7 15  15 0 3\n";
        let img = ImageData::decode(p3).unwrap();
        assert_eq!((img.width(), img.height()), (2, 1));
        assert!(close(img.texel(0, 0), Rgb::new(0.0, 7.0 / 15.0, 1.0)));
        assert!(close(img.texel(1, 0), Rgb::new(1.0, 0.0, 0.2)));
        let mut p6 = b"P6 1 2 255\n".to_vec();
        p6.extend([255, 128, 0, 1, 2, 3]);
        let img = ImageData::decode(&p6).unwrap();
        assert!(close(img.texel(0, 0), Rgb::new(1.0, 128.0 / 255.0, 0.0)));
        assert!(
            close(img.texel(0, 1), Rgb::new(1.0, 2.0, 3.0) / 255.0),
            "row 1 below row 0"
        );
        let mut p6_15 = b"P6\n1 1\n15\n".to_vec();
        p6_15.extend([15, 5, 0]);
        assert!(close(
            ImageData::decode(&p6_15).unwrap().texel(0, 0),
            Rgb::new(1.0, 1.0 / 3.0, 0.0)
        ));
        // Two-byte samples, big-endian, for maxval > 255.
        let mut p6_16 = b"P6 1 1 1000\n".to_vec();
        p6_16.extend([0x03, 0xE8, 0x01, 0xF4, 0x00, 0x00]);
        assert!(close(
            ImageData::decode(&p6_16).unwrap().texel(0, 0),
            Rgb::new(1.0, 0.5, 0.0)
        ));
        // Grey maps replicate the value.
        assert!(close(
            ImageData::decode(b"P2 1 1 4 1").unwrap().texel(0, 0),
            Rgb::splat(0.25)
        ));
    }

    #[test]
    fn bad_ppm_is_an_error_not_a_panic() {
        let cases: &[(&[u8], &str)] = &[
            (b"P3\n0 1\n255\n", "zero size"),
            (b"P3\n2 2\n255\n1 2 3\n", "truncated"),
            (b"P6\n4000 4000\n255\n\x00", "truncated"),
            (b"P6\n99999 99999\n255\n\x00", "at most"),
            (b"P3\n1 1\n0\n0 0 0\n", "maxval"),
            (b"P3\n1 1\n70000\n0 0 0\n", "maxval"),
            (b"P3\n1 1\n15\n16 0 0\n", "> maxval"),
            (b"P3\n1 x\n15\n1 0 0\n", "height expected"),
            (b"P6", "ends before"),
            (b"P3 99999999999999999999999 1 1", "too large"),
        ];
        for (bytes, msg) in cases {
            let e = ImageData::decode(bytes).unwrap_err();
            assert!(e.contains(msg), "{:?}: {e}", String::from_utf8_lossy(bytes));
        }
    }

    #[test]
    fn not_an_image_is_an_error() {
        let e = ImageData::decode(b"hello, I am a text file").unwrap_err();
        assert!(e.contains("not a readable image"), "{e}");
        assert!(ImageData::decode(b"").is_err());
        assert!(ImageData::decode(b"\x89PNG\r\n\x1a\n garbage").is_err());
    }

    #[test]
    fn png_decodes_linearly() {
        let mut buf = Vec::new();
        let img = image::RgbImage::from_raw(2, 1, vec![0, 51, 255, 255, 255, 0]).unwrap();
        img.write_to(&mut std::io::Cursor::new(&mut buf), image::ImageFormat::Png)
            .unwrap();
        let d = ImageData::decode(&buf).unwrap();
        assert!(close(d.texel(0, 0), Rgb::new(0.0, 0.2, 1.0)));
        assert!(close(d.texel(1, 0), Rgb::new(1.0, 1.0, 0.0)));
    }

    #[test]
    fn jpeg_decodes() {
        // A flat mid-grey 16x16 JPEG: lossy, but a flat block decodes to within a level or two.
        let mut buf = Vec::new();
        let img = image::RgbImage::from_pixel(16, 16, image::Rgb([128, 128, 128]));
        img.write_to(
            &mut std::io::Cursor::new(&mut buf),
            image::ImageFormat::Jpeg,
        )
        .unwrap();
        let d = ImageData::decode(&buf).unwrap();
        assert_eq!((d.width(), d.height()), (16, 16));
        let c = d.texel(8, 8);
        assert!(
            (c - Rgb::splat(128.0 / 255.0)).abs().max_element() < 3.0 / 255.0,
            "{c}"
        );
    }

    #[test]
    fn sphere_directions_pick_the_legacy_texel() {
        let (w, h) = (8, 4);
        let t = ImageTexture::new(coded(w, h), 1.0);
        let at = |n: DVec3| t.eval(&hit(spherical_uv(n.normalize()), UvKind::Spherical));
        // +x: ax = 0 -> column 0; equator: ay = 0.5 -> row H - H/2 = 2.
        // Just below +x (y < 0): ax just under 2 -> the last column.
        assert!(close(
            at(DVec3::new(1.0, -1e-9, 0.0)),
            Rgb::new(0.07, 0.02, 0.5)
        ));
        assert!(close(
            at(DVec3::new(1.0, 1e-9, 0.0)),
            Rgb::new(0.0, 0.02, 0.5)
        ));
        // +y: ax = 0.5 -> column 0.5 * W / 2 = 2.
        assert!(close(
            at(DVec3::new(0.0, 1.0, 0.0)),
            Rgb::new(0.02, 0.02, 0.5)
        ));
        // Just past -x (y < 0): ax just over 1 -> column W / 2 = 4.
        assert!(close(
            at(DVec3::new(-1.0, -1e-9, 0.0)),
            Rgb::new(0.04, 0.02, 0.5)
        ));
        // North pole -> row 0 (top), south pole -> row H clamped to H - 1.
        assert!(close(
            at(DVec3::new(0.0, 1.0, 1e3)),
            Rgb::new(0.02, 0.0, 0.5)
        ));
        assert!(close(
            at(DVec3::new(0.0, 1.0, -1e3)),
            Rgb::new(0.02, 0.03, 0.5)
        ));
        // 60 degrees north: ay = 1/3 + 1/2 -> row floor(4 - 10/3) = 0.
        let n = DVec3::new(0.5, 1e-12, 0.75f64.sqrt());
        assert!(close(at(n), Rgb::new(0.0, 0.0, 0.5)));
    }

    #[test]
    fn barycentric_corners_give_the_corner_texels() {
        use raystage_shapes::triangle::{Triangle, TriangleShape};
        let (w, h) = (10, 5);
        let t = ImageTexture::new(coded(w, h), 1.0);
        // Corner uvs at texel centres (3, 1), (8, 4) and (0, 0).
        let uvs = [
            DVec2::new(0.35, 0.3),
            DVec2::new(0.85, 0.9),
            DVec2::new(0.05, 0.1),
        ];
        let vertices = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let tri = TriangleShape::try_new(&Triangle {
            vertices,
            uvs: Some(uvs),
        })
        .unwrap();
        let expect = [(3, 1), (8, 4), (0, 0)];
        for (v, (x, y)) in vertices.iter().zip(expect) {
            let target = *v + (DVec3::new(1.0, 1.0, 0.0) / 3.0 - *v) * 1e-6;
            let ray = Ray::new(target + DVec3::Z, -DVec3::Z);
            let s = tri.surface(&ray, &tri.intersect(&ray, 9.0).unwrap());
            assert!(close(
                t.eval(&s),
                Rgb::new(x as f64 / 100.0, y as f64 / 100.0, 0.5)
            ));
        }
        // uv (1, 1) is past the last texel: clamped to the edge.
        assert!(close(
            t.eval(&hit(DVec2::ONE, UvKind::Barycentric)),
            Rgb::new(0.09, 0.04, 0.5)
        ));
    }

    #[test]
    fn planar_mapping_repeats_every_scale() {
        let (w, h) = (8, 4);
        let t = ImageTexture::new(coded(w, h), 2.5);
        let base = DVec2::new(0.25 * 2.5 + 0.01, 0.75 * 2.5 + 0.01);
        let c0 = t.eval(&hit(base, UvKind::Planar));
        // Column 0.254 * 8 = 2; row (1 - 0.754) * 4 = 0.98 -> 0 (v grows upward on the plane).
        assert!(close(c0, Rgb::new(0.02, 0.0, 0.5)), "{c0}");
        for (i, j) in [
            (1.0, 0.0),
            (0.0, 1.0),
            (-3.0, 2.0),
            (-1.0, -1.0),
            (400.0, -70.0),
        ] {
            let c = t.eval(&hit(base + DVec2::new(i, j) * 2.5, UvKind::Planar));
            assert!(close(c, c0), "shift ({i}, {j}): {c}");
        }
        // Just below a period boundary is the last column and the top row, not past them.
        let c = t.eval(&hit(DVec2::new(-1e-17, -1e-17), UvKind::Planar));
        assert!(close(c, Rgb::new(0.07, 0.0, 0.5)), "{c}");
    }

    #[test]
    fn unparameterised_surfaces_get_the_mean_and_nan_uvs_do_not_panic() {
        let img = ImageData::new(2, 1, vec![Rgb::ZERO, Rgb::new(1.0, 0.5, 0.0)]).unwrap();
        let t = ImageTexture::new(Arc::new(img), 1.0);
        assert!(close(
            t.eval(&hit(DVec2::ZERO, UvKind::None)),
            Rgb::new(0.5, 0.25, 0.0)
        ));
        for kind in [UvKind::Spherical, UvKind::Barycentric, UvKind::Planar] {
            let c = t.eval(&hit(DVec2::NAN, kind));
            assert!(c.is_finite());
            let c = t.eval(&hit(DVec2::splat(f64::INFINITY), kind));
            assert!(c.is_finite());
        }
    }

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("raystage-image-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn cache_decodes_each_file_once_and_names_missing_files() {
        let dir = temp_dir("cache");
        std::fs::write(dir.join("a.ppm"), b"P3 1 1 1 1 0 1").unwrap();
        std::fs::write(dir.join("bad.ppm.txt"), b"not an image").unwrap();
        let source = SceneSource {
            path: Some(dir.join("s.ron")),
            dir: dir.clone(),
        };
        let mut cache = ImageCache::default();
        let a = cache.load(&source, "a.ppm").unwrap();
        let b = cache
            .load(&source, &dir.join("a.ppm").display().to_string())
            .unwrap();
        let c = cache.load(&source, "./a.ppm").unwrap();
        assert!(
            Arc::ptr_eq(&a, &b) && Arc::ptr_eq(&a, &c),
            "one decode per file"
        );
        assert_eq!(cache.len(), 1);
        let e = cache.load(&source, "missing.ppm").unwrap_err();
        assert!(
            e.contains("not found") && e.contains(&dir.join("missing.ppm").display().to_string()),
            "{e}"
        );
        assert!(
            e.contains("then missing.ppm"),
            "the working directory is tried too: {e}"
        );
        let e = cache.load(&source, "bad.ppm.txt").unwrap_err();
        assert!(
            e.contains("bad.ppm.txt") && e.contains("not a readable image"),
            "{e}"
        );
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn gather_stage_resolves_against_the_scene_directory() {
        let dir = temp_dir("stage");
        std::fs::write(dir.join("a.ppm"), b"P3 1 1 1 1 0 1").unwrap();
        let engine = || {
            raystage_engine::EngineBuilder::new()
                .add_plugin(raystage_shapes::SpherePlugin)
                .add_plugin(ImagePlugin)
                .build()
        };
        let scene = |path: &str| {
            format!(
                "Scene(version: 1, settings: (width: 4, height: 4), entities: [\
                 {{ \"Camera\": (origin: (0, -5, 1), direction: (0, 1, 0), zoom: 1) }},\
                 {{ \"Sphere\": (center: (0, 0, 0), radius: 1), \"Image\": (path: \"{path}\") }},\
                 {{ \"Sphere\": (center: (3, 0, 0), radius: 1), \"Image\": (path: \"{path}\") }}])"
            )
        };
        let mut e = engine();
        e.load_scene_str(&scene("a.ppm"), &dir.join("s.ron"))
            .unwrap();
        e.run_until("gather-images").unwrap();
        assert_eq!(
            e.resources().get::<SceneTables>().unwrap().textures.len(),
            2
        );
        let mut e = engine();
        e.load_scene_str(&scene("missing.ppm"), &dir.join("s.ron"))
            .unwrap();
        let err = e.run_until("gather-images").unwrap_err().to_string();
        assert!(
            err.contains("missing.ppm") && err.contains("not found"),
            "{err}"
        );
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn validation() {
        assert!(
            Image {
                path: "a.png".into(),
                scale: 1.0
            }
            .validate()
            .is_ok()
        );
        assert!(
            Image {
                path: " ".into(),
                scale: 1.0
            }
            .validate()
            .is_err()
        );
        assert!(
            Image {
                path: "a.png".into(),
                scale: 0.0
            }
            .validate()
            .is_err()
        );
        assert!(
            Image {
                path: "a.png".into(),
                scale: f64::NAN
            }
            .validate()
            .is_err()
        );
    }
}
