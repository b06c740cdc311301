//! What stages produced, written in forms a person can look at: PNG images for per-pixel
//! buffers, text for structures, RON for the world.
//!
//! [`Dump`] is the interface; [`dump_stage`] writes the dumps of one stage after
//! [`crate::Engine::run_until`] (with [`crate::Modes::capture`] for per-pixel buffers).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use raystage_core::TraversalCost;

use crate::{Engine, FrameCapture, Resources, SceneGeometry, SceneTables};

/// Something that can write itself into a directory for a person to inspect.
pub trait Dump {
    /// Writes files into `dir` and returns their paths.
    fn dump(&self, dir: &Path) -> Result<Vec<PathBuf>, String>;
}

/// A stage's dump function (see [`crate::Stage::dump`]).
pub type DumpFn = fn(&Resources, &Path) -> Result<Vec<PathBuf>, String>;

fn save_rgb(dir: &Path, name: &str, w: u32, h: u32, rgb: &[u8]) -> Result<PathBuf, String> {
    let path = dir.join(name);
    image::save_buffer(&path, rgb, w, h, image::ExtendedColorType::Rgb8)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(path)
}

/// Maps `t` in [0, 1] to a perceptually ordered heat colour (black, purple, orange, yellow).
#[must_use]
pub fn heat(t: f64) -> [u8; 3] {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let r = (1.5 * t).min(1.0);
    let g = (2.0 * t - 0.8).clamp(0.0, 1.0);
    let b =
        (0.6 * (std::f64::consts::PI * t * 1.6).sin()).max(0.0) + (3.0 * t - 2.2).clamp(0.0, 1.0);
    [
        (r * 255.0) as u8,
        (g * 255.0) as u8,
        (b.min(1.0) * 255.0) as u8,
    ]
}

/// Heat colours scaled to the 99th percentile, so that a few outliers do not darken the rest;
/// returns the image and that scale.
fn heat_image(values: &[f64]) -> (Vec<u8>, f64) {
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let max = sorted
        .get(sorted.len().saturating_sub(1) * 99 / 100)
        .copied()
        .unwrap_or(0.0);
    let img = values
        .iter()
        .flat_map(|&v| heat(if max > 0.0 { v / max } else { 0.0 }))
        .collect();
    (img, max)
}

impl Dump for FrameCapture {
    fn dump(&self, dir: &Path) -> Result<Vec<PathBuf>, String> {
        let (w, h) = (self.width, self.height);
        let b = &self.buffers;
        let mut out = Vec::new();
        if !b.depth.is_empty() {
            let finite: Vec<f32> = b.depth.iter().copied().filter(|d| d.is_finite()).collect();
            let (lo, hi) = finite
                .iter()
                .fold((f32::INFINITY, 0.0f32), |(l, h), &d| (l.min(d), h.max(d)));
            let img: Vec<u8> = b
                .depth
                .iter()
                .flat_map(|&d| {
                    let v = if d.is_finite() && hi > lo {
                        1.0 - (d - lo) / (hi - lo)
                    } else {
                        0.0
                    };
                    let g = (v * 255.0) as u8;
                    [g, g, g]
                })
                .collect();
            out.push(save_rgb(dir, "depth.png", w, h, &img)?);
            let img: Vec<u8> = b
                .normal
                .iter()
                .flat_map(|n| n.map(|c| ((c * 0.5 + 0.5).clamp(0.0, 1.0) * 255.0) as u8))
                .collect();
            out.push(save_rgb(dir, "normal.png", w, h, &img)?);
            let img: Vec<u8> = b
                .object
                .iter()
                .flat_map(|&o| {
                    if o < 0 {
                        [0, 0, 0]
                    } else {
                        let x = raystage_core::sampling::mix64(o as u64 + 1);
                        [
                            (x >> 8) as u8 | 0x30,
                            (x >> 24) as u8 | 0x30,
                            (x >> 40) as u8 | 0x30,
                        ]
                    }
                })
                .collect();
            out.push(save_rgb(dir, "object-id.png", w, h, &img)?);
        }
        if !b.direct.is_empty() {
            let img: Vec<u8> = b
                .direct
                .iter()
                .flat_map(|c| c.map(|v| (v.clamp(0.0, 1.0) * 255.0) as u8))
                .collect();
            out.push(save_rgb(dir, "direct-light.png", w, h, &img)?);
            let counts: Vec<f64> = b.light_samples.iter().map(|&c| f64::from(c)).collect();
            let (img, _) = heat_image(&counts);
            out.push(save_rgb(dir, "shadow-samples.png", w, h, &img)?);
            let depths: Vec<f64> = b.reflection_depth.iter().map(|&d| f64::from(d)).collect();
            let (img, _) = heat_image(&depths);
            out.push(save_rgb(dir, "reflection-depth.png", w, h, &img)?);
        }
        if !b.albedo.is_empty() {
            let srgb = |v: f32| {
                let e = raystage_core::FilmTransfer::Srgb.encode(f64::from(v));
                (e.clamp(0.0, 1.0) * 255.0) as u8
            };
            let img: Vec<u8> = b.albedo.iter().flat_map(|c| c.map(srgb)).collect();
            out.push(save_rgb(dir, "albedo.png", w, h, &img)?);
            for k in 0..crate::frame::BOUNCE_IMAGES {
                let img: Vec<u8> = b.bounces.iter().flat_map(|c| c[k].map(srgb)).collect();
                let name = if k + 1 == crate::frame::BOUNCE_IMAGES {
                    format!("bounce-{k}-and-more.png")
                } else {
                    format!("bounce-{k}.png")
                };
                out.push(save_rgb(dir, &name, w, h, &img)?);
            }
            let depths: Vec<f64> = b.reflection_depth.iter().map(|&d| f64::from(d)).collect();
            let (img, _) = heat_image(&depths);
            out.push(save_rgb(dir, "path-length.png", w, h, &img)?);
        }
        if !b.variance.is_empty() {
            // sqrt: the standard deviation reads better than the variance.
            let sd: Vec<f64> = b
                .variance
                .iter()
                .map(|&v| f64::from(v).max(0.0).sqrt())
                .collect();
            let (img, _) = heat_image(&sd);
            out.push(save_rgb(dir, "variance.png", w, h, &img)?);
        }
        Ok(out)
    }
}

/// Per-pixel cost of a closest-hit query through the pixel centre: BVH nodes visited plus
/// primitive tests, as a heat map (`traversal-cost.png`). Uses the scene geometry if it is
/// linked, else the shape tables directly (in file order, no BVH).
pub fn traversal_heat_map(
    resources: &Resources,
    dir: &Path,
    w: u32,
    h: u32,
) -> Result<Vec<PathBuf>, String> {
    let Some(crate::stages::camera::CameraView(basis)) =
        resources.get::<crate::stages::camera::CameraView>()
    else {
        return Ok(Vec::new());
    };
    let mut costs = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let ray = basis.ray(f64::from(x) + 0.5, f64::from(y) + 0.5);
            let mut cost = TraversalCost::default();
            if let Some(g) = resources.get::<SceneGeometry>() {
                let _ = g.closest_counted(&ray, f64::INFINITY, &mut cost);
            } else if let Some(t) = resources.get::<SceneTables>() {
                for set in &t.shape_sets {
                    for p in 0..set.len() as u32 {
                        let _ = set.intersect_prim_counted(p, &ray, f64::INFINITY, &mut cost);
                    }
                }
            }
            costs.push((cost.bvh_nodes + cost.primitives) as f64);
        }
    }
    let (img, p99) = heat_image(&costs);
    let mean = costs.iter().sum::<f64>() / costs.len().max(1) as f64;
    let max = costs.iter().copied().fold(0.0, f64::max);
    let p = save_rgb(dir, "traversal-cost.png", w, h, &img)?;
    let note = dir.join("traversal-cost.txt");
    std::fs::write(
        &note,
        format!(
            "traversal cost per pixel (BVH nodes + primitive tests, centre ray)\n\
             mean {mean:.2}\n99th percentile {p99} (white in the image)\nmax {max}\n"
        ),
    )
    .map_err(|e| format!("cannot write {}: {e}", note.display()))?;
    Ok(vec![p, note])
}

/// Writes the dumps of `stage` (its own [`crate::Stage::dump`] function), plus the world as
/// RON and the plan, after a run that stopped at `stage`.
pub fn dump_stage(engine: &Engine, stage: &str, dir: &Path) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let mut out = Vec::new();
    let world = crate::scene_file::write(
        engine.world(),
        engine.settings(),
        engine.registry(),
        &format!("World dumped after stage `{stage}`."),
        &[],
    )
    .map_err(|e| e.to_string())?;
    let p = dir.join("world.ron");
    std::fs::write(&p, world).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    out.push(p);
    let mut plan = String::new();
    let _ = write!(plan, "{}", engine.plan());
    let _ = writeln!(plan, "\nresources after `{stage}`:");
    for r in engine.resources().type_names() {
        let _ = writeln!(plan, "  {r}");
    }
    let p = dir.join("plan.txt");
    std::fs::write(&p, plan).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    out.push(p);
    if let Some(f) = engine
        .stages()
        .iter()
        .find(|s| s.name == stage)
        .and_then(|s| s.extra.dump)
    {
        out.extend(f(engine.resources(), dir)?);
    }
    Ok(out)
}

/// The capture restricted to the buffers one stage writes.
fn dump_part(
    resources: &Resources,
    dir: &Path,
    keep: fn(&mut crate::CaptureBuffers, crate::CaptureBuffers),
) -> Result<Vec<PathBuf>, String> {
    let Some(c) = resources.get::<FrameCapture>() else {
        return Err("no per-pixel capture: run with capture mode on".into());
    };
    let mut part = FrameCapture {
        width: c.width,
        height: c.height,
        ..FrameCapture::default()
    };
    keep(&mut part.buffers, c.buffers.clone());
    part.dump(dir)
}

/// Dump of `cast`: depth, normal and object-id images.
pub fn dump_cast(resources: &Resources, dir: &Path) -> Result<Vec<PathBuf>, String> {
    dump_part(resources, dir, |p, b| {
        p.depth = b.depth;
        p.normal = b.normal;
        p.object = b.object;
    })
}

/// Dump of `shade`: direct-light, shadow-sample-count and reflection-depth images.
pub fn dump_shade(resources: &Resources, dir: &Path) -> Result<Vec<PathBuf>, String> {
    dump_part(resources, dir, |p, b| {
        p.direct = b.direct;
        p.light_samples = b.light_samples;
        p.reflection_depth = b.reflection_depth;
    })
}

/// Dump of a path-tracing stage: albedo, per-bounce radiance (sRGB-encoded), the longest
/// path per pixel, with the cast's depth and normal images beside them.
pub fn dump_path(resources: &Resources, dir: &Path) -> Result<Vec<PathBuf>, String> {
    dump_part(resources, dir, |p, b| {
        p.depth = b.depth;
        p.normal = b.normal;
        p.object = b.object;
        p.albedo = b.albedo;
        p.bounces = b.bounces;
        p.reflection_depth = b.reflection_depth;
    })
}

/// Dump of `reduce-supersamples`: the per-pixel standard deviation of the samples.
pub fn dump_reduce(resources: &Resources, dir: &Path) -> Result<Vec<PathBuf>, String> {
    dump_part(resources, dir, |p, b| p.variance = b.variance)
}

/// Dump of `build-bvh`: the top-level summary and the traversal heat map.
pub fn dump_top_level(resources: &Resources, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut out = Vec::new();
    if let Some(s) = resources.get::<crate::TopLevelSummary>() {
        let p = dir.join("bvh.txt");
        std::fs::write(
            &p,
            format!(
                "top-level BVH\nbounded primitives {}\nunbounded (outside) {}\nbuild {:.3} ms\n\
                 nodes {} leaves {} max depth {}\nSAH cost {:.3}\nbytes {}\n\
                 leaf sizes (primitives:leaves) {}\n",
                s.bounded,
                s.unbounded,
                s.build_seconds * 1e3,
                s.nodes,
                s.leaves,
                s.max_depth,
                s.sah_cost,
                s.bytes,
                s.leaf_sizes
                    .iter()
                    .enumerate()
                    .filter(|(_, n)| **n > 0)
                    .map(|(k, n)| format!("{k}:{n}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            ),
        )
        .map_err(|e| format!("cannot write {}: {e}", p.display()))?;
        out.push(p);
    }
    if let Some(size) = resources.get::<crate::film::ImageSize>() {
        out.extend(traversal_heat_map(resources, dir, size.0, size.1)?);
    }
    Ok(out)
}
