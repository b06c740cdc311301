//! Mitsuba's `envmap` emitter: an equirectangular image at infinity (EXR, HDR, PFM, or
//! sRGB-decoded PNG/JPEG), looked up bilinearly and importance sampled by luminance.
//!
//! **Orientation**, checked against Mitsuba 3.9.1 by evaluating `envmap` emitters of
//! generated images (each texel a distinct colour, 2000 random directions, with `scale` and
//! a rotating `to_world`; agreement to 1.5e-6): a direction `d` is taken to the map's frame,
//! `l = to_world^-1 d`, then
//!
//! - `u = atan2(l.x, -l.z) / (2 pi)` wrapped to `[0, 1)`: `-z` is the left (and right) edge
//!   `u = 0`, `+x` is `u = 1/4`, `+z` the centre `u = 1/2`, `-x` is `u = 3/4`;
//! - `v = acos(l.y) / pi`: `+y` (up) is the top row, `-y` the bottom row;
//! - columns are texel-centred and wrap (`x = u w - 0.5`, the seam at `u = 0` blends the
//!   last and the first column), while rows sit *on* the poles (`y = v (h - 1)`: row 0 is
//!   exactly `+y`, row `h - 1` exactly `-y`), clamped;
//! - the value is bilinear in `(x, y)`, times `scale`.
//!
//! (Mitsuba 3.9.1 places the rows of a map only 2 texels high at `v = 0` and `1/2`, black
//! below: an edge case it seems not to intend; raystage keeps the rule above for every
//! height.) A white diffuse sphere under a sky falling linearly in `theta` renders the same
//! in both (see `tests/envmap.rs`).
//!
//! **Sampling** follows the bilinear luminance itself, as Mitsuba's does: the map is cut into
//! the bilinear patches between texel centres, `w` columns (wrapping) by `h - 1` rows. A
//! patch's weight is its mean luminance (the mean of its four corners) times
//! `cos(theta_0) - cos(theta_1)`, its share of the sphere; rows are picked by their marginal
//! sums, columns by the row's conditional sums, and the point inside the patch with a density
//! proportional to the bilinear luminance (v from its linear marginal, then u). So the
//! density has no step at texel edges (a small bright sun is sampled as bright as it looks),
//! it is non-zero wherever the map is, and in solid angle it is
//! `pdf_uv / (2 pi^2 sin(theta))`.

use std::f64::consts::PI;
use std::sync::Arc;

use glam::DMat3;
use raystage_core::validate::{InField, Invalid};
use raystage_core::{DVec2, DVec3, Rgb, Transform, Validate};
use serde::{Deserialize, Serialize};

use super::{
    Emitter, EmitterComponent, EmitterContext, EmitterHit, EmitterKind, EmitterSample, Reference,
};
use crate::texture::BitmapImage;
use crate::texture::image_file::cached_image;

/// Environment map component (an entity of its own): every ray that escapes the scene sees
/// the equirectangular image `path` (relative to the scene file) times `scale`, oriented by
/// `to_world` (a rotation, possibly mirrored; translation is ignored). See the module docs
/// for the orientation, which is Mitsuba 3's.
///
/// ```ron
/// { "EnvMap": (path: "sky.exr", scale: 1.0, to_world: [Rotate(axis: (0, 1, 0), angle: 90)]) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvMap {
    /// The image file: EXR, HDR or PFM (linear), PNG or JPEG (sRGB-decoded).
    pub path: String,
    /// Factor on the image's values.
    #[serde(default = "one")]
    pub scale: f64,
    /// The map's orientation.
    #[serde(default)]
    pub to_world: Transform,
}

fn one() -> f64 {
    1.0
}

/// Rec. 709 luminance weights (Mitsuba's `luminance`).
const LUMINANCE: DVec3 = DVec3::new(0.212671, 0.715160, 0.072169);

/// The rotation part of `t`, or why it has none: shears and non-uniform scales would make
/// sampling densities wrong, so they are refused; a uniform scale is divided out.
fn rotation_of(t: &Transform) -> Result<DMat3, String> {
    let m = t.try_affine()?.matrix3;
    let det = m.determinant();
    if !(det.is_finite() && det != 0.0) {
        return Err("to_world is singular".into());
    }
    let q = m * (1.0 / det.abs().cbrt());
    let off = (q.transpose() * q - DMat3::IDENTITY).to_cols_array();
    if off.iter().any(|e| !(e.abs() < 1e-6)) {
        return Err(
            "an EnvMap's to_world must be a rotation (mirrors and uniform scales allowed): \
             it has a shear or a non-uniform scale"
                .into(),
        );
    }
    Ok(q)
}

impl Validate for EnvMap {
    fn validate(&self) -> Result<(), Invalid> {
        if self.path.is_empty() {
            return Err(Invalid::field("path", "an EnvMap needs a path"));
        }
        if !(self.scale.is_finite() && self.scale >= 0.0) {
            return Err(Invalid::field(
                "scale",
                format!("scale must be finite and >= 0, got {}", self.scale),
            ));
        }
        self.to_world.validate().in_field("to_world")?;
        rotation_of(&self.to_world).in_field("to_world")?;
        Ok(())
    }
}

impl EmitterComponent for EnvMap {
    fn build(&self, cx: &mut EmitterContext<'_, '_>) -> Result<Arc<dyn Emitter>, String> {
        // The tables `envmap-sampling` built (it runs whenever an EnvMap exists); built here
        // only for a world whose stages ran without it (an engine without the stage).
        if let Some(e) = cx
            .resources
            .get::<EnvMapTables>()
            .and_then(|t| t.0.get(&cx.entity))
        {
            return Ok(Arc::clone(e) as Arc<dyn Emitter>);
        }
        Ok(Arc::new(self.tables(cx.textures)?))
    }
}

impl EnvMap {
    /// The emitter with its sampling tables (decoding the image through `textures`).
    pub fn tables(
        &self,
        textures: &mut crate::texture::TextureCache,
    ) -> Result<EnvMapEmitter, String> {
        let image = cached_image(textures, &self.path, false)?;
        Ok(EnvMapEmitter::new(
            image,
            self.scale,
            rotation_of(&self.to_world)?,
        ))
    }
}

/// Every environment map's emitter with its sampling tables, by entity (`envmap-sampling`).
#[derive(Default)]
pub struct EnvMapTables(pub std::collections::HashMap<hecs::Entity, Arc<EnvMapEmitter>>);

impl raystage_engine::Resource for EnvMapTables {}

/// The `envmap-sampling` stage: decodes each environment map and builds its importance
/// sampling tables. It runs only for scenes with an `EnvMap` (the plan says so).
#[must_use]
pub fn stage() -> raystage_engine::Stage {
    use raystage_engine::{Phase, SceneSource, SceneTables, Stage, StageExt, With, integrator_is};
    Stage::world("envmap-sampling", Phase::Accelerate, build_tables)
        .about("decode each environment map, build its luminance sampling tables")
        .requires(integrator_is(crate::NAME))
        .needs::<With<EnvMap>>()
        .needs::<SceneTables>()
        .reads::<SceneSource>()
        .writes::<EnvMapTables>()
}

fn build_tables(
    cx: &mut raystage_engine::StageContext<'_>,
) -> Result<(), raystage_engine::StageError> {
    let source = cx
        .resources
        .get::<raystage_engine::SceneSource>()
        .cloned()
        .unwrap_or_default();
    let mut textures = crate::texture::TextureCache::new(source);
    let tables = cx.resources.need::<raystage_engine::SceneTables>();
    let mut out = EnvMapTables::default();
    for (e, map) in tables.entities_with::<EnvMap>(cx.world) {
        let emitter = map
            .tables(&mut textures)
            .map_err(|m| raystage_engine::StageError::new(format!("EnvMap: {m}")))?;
        out.0.insert(e, Arc::new(emitter));
    }
    cx.resources.insert(out);
    Ok(())
}

/// A built environment map.
#[derive(Debug)]
pub struct EnvMapEmitter {
    image: Arc<BitmapImage>,
    scale: f64,
    /// Map frame to world, and back.
    to_world: DMat3,
    to_local: DMat3,
    /// Sampling rows (`max(h - 1, 1)`).
    rows: usize,
    /// Texel luminances, row-major.
    lum: Vec<f64>,
    /// Per row, the running sums of its cells' weights (`w + 1` entries from 0).
    conditional: Vec<f64>,
    /// The running sums of the rows' totals (`rows + 1` entries from 0).
    marginal: Vec<f64>,
}

/// The luminances at the corners of cell `(i, j)`: texel columns `i` and `i + 1` (wrapping),
/// rows `j` and `j + 1` (clamped): `[(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)]`.
fn corners(lum: &[f64], w: usize, h: usize, i: usize, j: usize) -> [f64; 4] {
    let (i1, j0, j1) = ((i + 1) % w, j.min(h - 1), (j + 1).min(h - 1));
    [
        lum[j0 * w + i],
        lum[j0 * w + i1],
        lum[j1 * w + i],
        lum[j1 * w + i1],
    ]
}

/// The point of [0, 1] with density proportional to `(1 - t) a + t b` (a, b >= 0, not both
/// 0) at uniform number `s`: the inverse of its distribution function, in a form without
/// cancellation.
fn sample_linear(a: f64, b: f64, s: f64) -> f64 {
    let d = a + (s * (b * b - a * a) + a * a).max(0.0).sqrt();
    if d > 0.0 {
        (s * (a + b) / d).clamp(0.0, 1.0)
    } else {
        s
    }
}

/// The index `i` with `cdf[i] <= x < cdf[i + 1]` among cells of non-zero weight.
fn find_interval(cdf: &[f64], x: f64) -> usize {
    let n = cdf.len() - 1;
    // The first entry above x, less one; empty cells (equal neighbours) are never chosen.
    let i = cdf.partition_point(|&c| c <= x);
    i.saturating_sub(1).min(n - 1)
}

impl EnvMapEmitter {
    /// The emitter of an equirectangular `image` times `scale`, oriented by the rotation
    /// `to_world`.
    #[must_use]
    pub fn new(image: Arc<BitmapImage>, scale: f64, to_world: DMat3) -> Self {
        let (w, h) = (image.width as usize, image.height as usize);
        let rows = (h - 1).max(1);
        let lum: Vec<f64> = image
            .texels
            .iter()
            .map(|t| LUMINANCE.dot(DVec3::new(t[0].into(), t[1].into(), t[2].into())))
            .collect();
        let mut conditional = Vec::with_capacity(rows * (w + 1));
        let mut marginal = Vec::with_capacity(rows + 1);
        marginal.push(0.0);
        for j in 0..rows {
            let (t0, t1) = (
                PI * j as f64 / rows as f64,
                PI * (j + 1) as f64 / rows as f64,
            );
            let band = t0.cos() - t1.cos();
            let mut sum = 0.0;
            conditional.push(0.0);
            for i in 0..w {
                // The bilinear patch between texel centres i, i + 1 and rows j, j + 1: its
                // mean is the mean of its four corners.
                let c = corners(&lum, w, h, i, j);
                sum += 0.25 * (c[0] + c[1] + c[2] + c[3]) * band;
                conditional.push(sum);
            }
            marginal.push(marginal[j] + sum);
        }
        Self {
            image,
            scale,
            to_world,
            to_local: to_world.transpose(),
            rows,
            lum,
            conditional,
            marginal,
        }
    }

    fn total(&self) -> f64 {
        self.marginal[self.rows]
    }

    fn row_cdf(&self, j: usize) -> &[f64] {
        let w = self.image.width as usize;
        &self.conditional[j * (w + 1)..(j + 1) * (w + 1)]
    }

    /// The map coordinates `(u, v)` of world direction `d`.
    fn uv_of(&self, d: DVec3) -> DVec2 {
        let l = (self.to_local * d).normalize();
        let mut u = l.x.atan2(-l.z) / (2.0 * PI);
        u -= u.floor();
        if u >= 1.0 {
            u = 0.0;
        }
        DVec2::new(u, l.y.clamp(-1.0, 1.0).acos() / PI)
    }

    /// The value at map coordinates `uv`, bilinear in Mitsuba's texel layout.
    fn lookup(&self, uv: DVec2) -> Rgb {
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        let x = uv.x * w as f64 - 0.5;
        let y = uv.y * (h - 1) as f64;
        let x0 = x.floor();
        let fx = x - x0;
        let x0 = (x0 as i64).rem_euclid(w as i64) as usize;
        let x1 = (x0 + 1) % w;
        let y0 = (y.floor().max(0.0) as usize).min(h.saturating_sub(2));
        let fy = (y - y0 as f64).clamp(0.0, 1.0);
        let y1 = (y0 + 1).min(h - 1);
        let t = |x: usize, y: usize| {
            let p = self.image.texels[y * w + x];
            DVec3::new(p[0].into(), p[1].into(), p[2].into())
        };
        let top = t(x0, y0) * (1.0 - fx) + t(x1, y0) * fx;
        let bottom = t(x0, y1) * (1.0 - fx) + t(x1, y1) * fx;
        (top * (1.0 - fy) + bottom * fy) * self.scale
    }

    /// The cell holding `uv` and the position in it: column `i` (between texel centres `i`
    /// and `i + 1`), row `j` (between texel rows `j` and `j + 1`).
    fn cell_of(&self, uv: DVec2) -> (usize, usize, f64, f64) {
        let w = self.image.width as usize;
        let x = uv.x * w as f64 - 0.5;
        let x0 = x.floor();
        let i = (x0 as i64).rem_euclid(w as i64) as usize;
        let y = uv.y * self.rows as f64;
        let j = (y.floor().max(0.0) as usize).min(self.rows - 1);
        (
            i,
            j,
            (x - x0).clamp(0.0, 1.0),
            (y - j as f64).clamp(0.0, 1.0),
        )
    }

    /// Density over the unit square of `uv`: the cell's share of the total, times the
    /// bilinear luminance at `uv` over the cell's mean.
    fn pdf_uv(&self, uv: DVec2) -> f64 {
        let total = self.total();
        if !(total > 0.0) {
            return 0.0;
        }
        let (w, h) = (self.image.width as usize, self.image.height as usize);
        let (i, j, fx, fy) = self.cell_of(uv);
        let cdf = self.row_cdf(j);
        let c = corners(&self.lum, w, h, i, j);
        let mean = 0.25 * (c[0] + c[1] + c[2] + c[3]);
        if !(mean > 0.0) {
            return 0.0;
        }
        let bilinear =
            (c[0] * (1.0 - fx) + c[1] * fx) * (1.0 - fy) + (c[2] * (1.0 - fx) + c[3] * fx) * fy;
        (cdf[i + 1] - cdf[i]) / total * (w * self.rows) as f64 * bilinear / mean
    }

    /// The world direction of map coordinates `uv`.
    fn direction(&self, uv: DVec2) -> DVec3 {
        let (phi, theta) = (2.0 * PI * uv.x, PI * uv.y);
        let (sin_t, cos_t) = theta.sin_cos();
        let (sin_p, cos_p) = phi.sin_cos();
        let l = DVec3::new(sin_t * sin_p, cos_t, -sin_t * cos_p);
        (self.to_world * l).normalize()
    }
}

impl Emitter for EnvMapEmitter {
    fn kind(&self) -> EmitterKind {
        EmitterKind::Environment
    }

    fn sample(&self, r: &Reference, u: DVec2) -> Option<EmitterSample> {
        let total = self.total();
        if !(total > 0.0) {
            return None;
        }
        let w = self.image.width as usize;
        // The row, then the column; the leftover of each number places the point in its cell.
        let ty = u.y * total;
        let j = find_interval(&self.marginal, ty);
        let row_total = self.marginal[j + 1] - self.marginal[j];
        let cdf = self.row_cdf(j);
        let tx = u.x * cdf[w];
        let i = find_interval(cdf, tx);
        let cell = cdf[i + 1] - cdf[i];
        if !(row_total > 0.0 && cell > 0.0) {
            return None;
        }
        // The leftovers of the two numbers place the point in the cell with a density
        // proportional to the bilinear luminance: v first (its marginal is linear), then u
        // (linear at that v).
        let sy = ((ty - self.marginal[j]) / row_total).clamp(0.0, 1.0);
        let sx = ((tx - cdf[i]) / cell).clamp(0.0, 1.0);
        let c = corners(&self.lum, w, self.image.height as usize, i, j);
        let fy = sample_linear(c[0] + c[1], c[2] + c[3], sy);
        let fx = sample_linear(
            c[0] * (1.0 - fy) + c[2] * fy,
            c[1] * (1.0 - fy) + c[3] * fy,
            sx,
        );
        let mut u = (i as f64 + 0.5 + fx) / w as f64;
        if u >= 1.0 {
            u -= 1.0;
        }
        let uv = DVec2::new(u, (j as f64 + fy) / self.rows as f64);
        let wi = self.direction(uv);
        // Density and radiance from the direction itself, as `pdf` and `eval` compute them,
        // so that the three agree to the last bit.
        let hit = EmitterHit::escaped(wi);
        let pdf = self.pdf(r, &hit);
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        Some(EmitterSample {
            wi,
            dist: f64::INFINITY,
            p: DVec3::ZERO,
            p_error: DVec3::ZERO,
            n: DVec3::ZERO,
            pdf,
            weight: self.eval(&hit) / pdf,
            delta: false,
        })
    }

    fn eval(&self, hit: &EmitterHit) -> Rgb {
        if !hit.wi.is_finite() || hit.wi == DVec3::ZERO {
            return Rgb::ZERO;
        }
        self.lookup(self.uv_of(hit.wi))
    }

    fn pdf(&self, _r: &Reference, hit: &EmitterHit) -> f64 {
        if !hit.wi.is_finite() || hit.wi == DVec3::ZERO {
            return 0.0;
        }
        let uv = self.uv_of(hit.wi);
        let sin_t = (PI * uv.y).sin();
        if !(sin_t > 0.0) {
            return 0.0;
        }
        self.pdf_uv(uv) / (2.0 * PI * PI * sin_t)
    }
}

#[cfg(test)]
#[path = "envmap_tests.rs"]
mod tests;
