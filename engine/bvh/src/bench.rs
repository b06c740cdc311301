//! The ray-casting benchmark driver (`raystage bench-rays`, `examples/bench_rays.rs`)
//! and a minimal OBJ reader for the crate's own tools and benches.

use std::io::{self, BufRead, BufReader};
use std::path::Path;
use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;

use crate::node::{BuildError, TriangleBvh};
use crate::ray::Ray;
use crate::rayfile::HitRecord;
use crate::stats::BvhStats;

/// Rays per parallel work item: large enough to amortise scheduling, small
/// enough to balance two threads. The output order never depends on it.
pub const CHUNK: usize = 4096;

/// Reads positions and triangles from an OBJ file: `v` and `f` lines only;
/// polygons become fans (v0, vi, vi+1), matching `raybench.py`'s triangle
/// numbering. Negative (relative) indices are supported.
pub fn load_obj(path: impl AsRef<Path>) -> io::Result<(Vec<Vec3>, Vec<[u32; 3]>)> {
    let r = BufReader::with_capacity(1 << 20, std::fs::File::open(path)?);
    let bad = |line: usize, what: &str| {
        io::Error::new(io::ErrorKind::InvalidData, format!("line {line}: {what}"))
    };
    let mut v = Vec::new();
    let mut f = Vec::new();
    let mut poly = Vec::new();
    for (ln, line) in r.lines().enumerate() {
        let line = line?;
        let mut it = line.split_ascii_whitespace();
        match it.next() {
            Some("v") => {
                let mut p = [0.0f32; 3];
                for c in &mut p {
                    *c = it
                        .next()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| bad(ln + 1, "bad vertex"))?;
                }
                v.push(Vec3::from_array(p));
            }
            Some("f") => {
                poly.clear();
                for tok in it {
                    let i: i64 = tok
                        .split('/')
                        .next()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| bad(ln + 1, "bad face index"))?;
                    let i = if i > 0 { i - 1 } else { v.len() as i64 + i };
                    if i < 0 || i > u32::MAX as i64 {
                        return Err(bad(ln + 1, "face index out of range"));
                    }
                    poly.push(i as u32);
                }
                for k in 1..poly.len().saturating_sub(1) {
                    f.push([poly[0], poly[k], poly[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok((v, f))
}

/// Closest hits of all rays (t in (0, inf)) in input order, on the current rayon pool.
#[must_use]
pub fn cast_rays(bvh: &TriangleBvh, rays: &[Ray]) -> Vec<HitRecord> {
    // An indexed parallel collect writes each result in place: no serial
    // pre-fill of the output (8 MB for 1M rays, 2-5% of a 2-thread run).
    rays.par_iter()
        .with_min_len(CHUNK)
        .map(|r| match bvh.intersect(r, f32::INFINITY) {
            Some(hit) => HitRecord {
                prim: hit.prim as i32,
                t: hit.t,
            },
            None => HitRecord::MISS,
        })
        .collect()
}

/// Result of [`bench_rays`].
#[derive(Clone, Debug)]
pub struct BenchReport {
    /// Median build time over the repeats, seconds.
    pub build_seconds: f64,
    /// All build times, seconds.
    pub build_runs: Vec<f64>,
    /// Structure statistics (bytes, depth, SAH cost, ...).
    pub stats: BvhStats,
    /// Median throughput over the repeats, millions of rays per second.
    pub mrays_per_sec: f64,
    /// Wall time of each casting run, seconds.
    pub cast_runs: Vec<f64>,
    /// Fraction of rays that hit.
    pub hit_fraction: f64,
    /// Hits in ray order (from the last run).
    pub hits: Vec<HitRecord>,
}

/// Why [`bench_rays`] failed.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The BVH build failed.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// The thread pool could not be created.
    #[error("thread pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        f64::NAN
    } else {
        s[s.len() / 2]
    }
}

/// Builds a [`TriangleBvh`] and casts every ray, each `repeats` times (at least
/// once), on a rayon pool of `threads` threads (0 = rayon's default), and
/// reports median build time, bytes per triangle and median Mrays/s.
pub fn bench_rays(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    rays: &[Ray],
    threads: usize,
    repeats: usize,
) -> Result<BenchReport, BenchError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| {
        let repeats = repeats.max(1);
        let mut build_runs = Vec::with_capacity(repeats);
        let mut bvh = None;
        for _ in 0..repeats {
            let t0 = Instant::now();
            let b = TriangleBvh::build(positions, triangles)?;
            build_runs.push(t0.elapsed().as_secs_f64());
            bvh = Some(b);
        }
        let bvh = bvh.expect("repeats >= 1");
        let mut cast_runs = Vec::with_capacity(repeats);
        let mut hits = Vec::new();
        for _ in 0..repeats {
            let t0 = Instant::now();
            hits = cast_rays(&bvh, rays);
            cast_runs.push(t0.elapsed().as_secs_f64());
        }
        let hit_count = hits.iter().filter(|h| h.prim >= 0).count();
        Ok(BenchReport {
            build_seconds: median(&build_runs),
            build_runs,
            stats: bvh.stats(),
            mrays_per_sec: rays.len() as f64 / median(&cast_runs) / 1e6,
            cast_runs,
            hit_fraction: if rays.is_empty() {
                0.0
            } else {
                hit_count as f64 / rays.len() as f64
            },
            hits,
        })
    })
}

/// One level of midpoint subdivision: every triangle into four by its edge
/// midpoints. Midpoints are shared by the two triangles of an edge (keyed by
/// the sorted vertex pair), so a watertight mesh stays watertight. New vertices
/// are appended to `positions`.
#[must_use]
pub fn subdivide_midpoint(positions: &mut Vec<Vec3>, triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    use std::collections::HashMap;
    let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(triangles.len() * 3 / 2);
    let mut midpoint = |a: u32, b: u32, v: &mut Vec<Vec3>| -> u32 {
        *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
            v.push(0.5 * (v[a as usize] + v[b as usize]));
            (v.len() - 1) as u32
        })
    };
    let mut out = Vec::with_capacity(triangles.len() * 4);
    for &[a, b, c] in triangles {
        let ab = midpoint(a, b, positions);
        let bc = midpoint(b, c, positions);
        let ca = midpoint(c, a, positions);
        out.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    out
}
