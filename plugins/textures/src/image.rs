//! Image textures: PPM (P3/P6, and grey P2/P5) read here, PNG and JPEG through the `image`
//! crate; legacy nearest-texel lookups for every mapping a shape can report.
//!
//! PPM is read by this module rather than the `image` crate because the crate rescales any
//! maxval other than 255 or 65535 to 8 bits with rounding (so maxval 100 would not give
//! `value / 100`), and it does not reject samples above maxval. Here a texel is exactly
//! `value / maxval`, linear, no gamma: the legacy rule (`legacy-format.md` 4.6).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use raystage_core::validate::{InField, Invalid, check_positive};
use raystage_core::{Rgb, SurfaceHit, Texture, UvKind, Validate};
use raystage_engine::tables::TextureBinding;
use raystage_engine::{
    EngineBuilder, Phase, Plugin, SceneSource, SceneTables, Stage, StageContext, StageError,
    TEXTURE_LOOKUP,
};
use raystage_engine::{RegisterComponents as _, Render, StageExt as _, With};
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
    fn validate(&self) -> Result<(), Invalid> {
        if self.path.trim().is_empty() {
            return Err(Invalid::field("path", "image path must not be empty"));
        }
        check_positive("image scale", self.scale).in_field("scale")
    }
}

pub use crate::image_data::{ImageData, MAX_DECODE_BYTES, MAX_SIDE, MAX_TEXELS};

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

impl Plugin<Render> for ImagePlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_tagged_component::<Image>("Image", &[TEXTURE_LOOKUP]);
        b.add_stage(
            Stage::world("gather-images", Phase::Extract, gather)
                .about("decode Image files (each once) and bind them to their objects")
                .needs::<With<Image>>()
                .needs::<SceneTables>()
                .reads::<SceneSource>()
                .writes::<SceneTables>(),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let source = cx
        .resources
        .get::<SceneSource>()
        .cloned()
        .unwrap_or_default();
    let tables = cx.resources.need_mut::<SceneTables>();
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
                .add_plugin(raystage_engine::stages::CorePlugin)
                .add_plugin(raystage_shapes::SpherePlugin)
                .add_plugin(ImagePlugin)
                .build()
        };
        let scene = |path: &str| {
            format!(
                "Scene(version: 2, settings: (width: 4, height: 4), entities: [\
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
