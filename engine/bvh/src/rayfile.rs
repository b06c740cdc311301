//! Ray and hit files of `shared/tools/reftools/raybench.py` (little-endian).
//!
//! - Ray file: `b"RAYS"`, u32 version (1), u64 count, then per ray 6 × f32
//!   (origin xyz, unit direction xyz); every ray covers t in (0, inf).
//! - Hit file: `b"HITS"`, u32 version (1), u64 count, then per ray
//!   (i32 triangle index or −1 for a miss, f32 t); `raybench.py` writes t = inf
//!   for a miss. Triangle indices count faces in file order after fan triangulation.

use std::fs::File;
use std::io::{self, BufReader, BufWriter, Read, Write};
use std::path::Path;

use glam::Vec3;

use crate::ray::Ray;

/// The only version written and accepted.
pub const VERSION: u32 = 1;

/// One record of a hit file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HitRecord {
    /// Triangle index, or −1 for a miss.
    pub prim: i32,
    /// Ray parameter of the hit (`f32::INFINITY` for a miss).
    pub t: f32,
}

impl HitRecord {
    /// The record of a miss.
    pub const MISS: HitRecord = HitRecord {
        prim: -1,
        t: f32::INFINITY,
    };
}

fn bad(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, msg)
}

fn read_header(r: &mut impl Read, magic: &[u8; 4]) -> io::Result<usize> {
    let mut h = [0u8; 16];
    r.read_exact(&mut h)?;
    if &h[..4] != magic {
        return Err(bad(format!(
            "not a {} file",
            String::from_utf8_lossy(magic)
        )));
    }
    let version = u32::from_le_bytes(h[4..8].try_into().unwrap());
    if version != VERSION {
        return Err(bad(format!("unsupported version {version}")));
    }
    let n = u64::from_le_bytes(h[8..16].try_into().unwrap());
    usize::try_from(n).map_err(|_| bad(format!("count {n} too large")))
}

fn read_records(r: &mut impl Read, n: usize, size: usize) -> io::Result<Vec<u8>> {
    let bytes = n
        .checked_mul(size)
        .ok_or_else(|| bad("count too large".into()))?;
    let mut buf = Vec::new();
    // take() + read_to_end so a lying header cannot make us allocate up front.
    r.take(bytes as u64).read_to_end(&mut buf)?;
    if buf.len() != bytes {
        return Err(bad(format!(
            "truncated: {} of {bytes} record bytes",
            buf.len()
        )));
    }
    Ok(buf)
}

fn f32_at(b: &[u8], i: usize) -> f32 {
    f32::from_le_bytes(b[4 * i..4 * i + 4].try_into().unwrap())
}

/// Parses a ray file from a reader.
pub fn read_rays_from(mut r: impl Read) -> io::Result<Vec<Ray>> {
    let n = read_header(&mut r, b"RAYS")?;
    let buf = read_records(&mut r, n, 24)?;
    Ok(buf
        .chunks_exact(24)
        .map(|c| {
            let f = |i| f32_at(c, i);
            Ray::new(Vec3::new(f(0), f(1), f(2)), Vec3::new(f(3), f(4), f(5)))
        })
        .collect())
}

/// Reads a ray file.
pub fn read_rays(path: impl AsRef<Path>) -> io::Result<Vec<Ray>> {
    read_rays_from(BufReader::new(File::open(path)?))
}

/// Writes rays to a writer.
pub fn write_rays_to(mut w: impl Write, rays: &[Ray]) -> io::Result<()> {
    w.write_all(b"RAYS")?;
    w.write_all(&VERSION.to_le_bytes())?;
    w.write_all(&(rays.len() as u64).to_le_bytes())?;
    for r in rays {
        for v in r.origin.to_array().into_iter().chain(r.dir.to_array()) {
            w.write_all(&v.to_le_bytes())?;
        }
    }
    w.flush()
}

/// Writes a ray file.
pub fn write_rays(path: impl AsRef<Path>, rays: &[Ray]) -> io::Result<()> {
    write_rays_to(BufWriter::new(File::create(path)?), rays)
}

/// Parses a hit file from a reader.
pub fn read_hits_from(mut r: impl Read) -> io::Result<Vec<HitRecord>> {
    let n = read_header(&mut r, b"HITS")?;
    let buf = read_records(&mut r, n, 8)?;
    Ok(buf
        .chunks_exact(8)
        .map(|c| HitRecord {
            prim: i32::from_le_bytes(c[..4].try_into().unwrap()),
            t: f32_at(c, 1),
        })
        .collect())
}

/// Reads a hit file.
pub fn read_hits(path: impl AsRef<Path>) -> io::Result<Vec<HitRecord>> {
    read_hits_from(BufReader::new(File::open(path)?))
}

/// Writes hits to a writer.
pub fn write_hits_to(mut w: impl Write, hits: &[HitRecord]) -> io::Result<()> {
    w.write_all(b"HITS")?;
    w.write_all(&VERSION.to_le_bytes())?;
    w.write_all(&(hits.len() as u64).to_le_bytes())?;
    for h in hits {
        w.write_all(&h.prim.to_le_bytes())?;
        w.write_all(&h.t.to_le_bytes())?;
    }
    w.flush()
}

/// Writes a hit file.
pub fn write_hits(path: impl AsRef<Path>, hits: &[HitRecord]) -> io::Result<()> {
    write_hits_to(BufWriter::new(File::create(path)?), hits)
}

/// Agreement between two hit lists, as `raybench.py compare` reports it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HitComparison {
    /// Rays compared.
    pub rays: usize,
    /// Fraction of rays where both hit or both miss.
    pub hit_miss_agree: f64,
    /// Among rays both hit: fraction with the same triangle.
    pub same_triangle: f64,
    /// Among rays both hit: max and median of |t_a − t_b| / max(1e-6, |t_b|).
    pub max_rel_t_diff: f64,
    /// Median relative t difference.
    pub median_rel_t_diff: f64,
}

/// Compares two hit lists of equal length.
#[must_use]
pub fn compare_hits(a: &[HitRecord], b: &[HitRecord]) -> HitComparison {
    assert_eq!(a.len(), b.len(), "different ray counts");
    let agree = a
        .iter()
        .zip(b)
        .filter(|(x, y)| (x.prim >= 0) == (y.prim >= 0))
        .count();
    let mut same = 0usize;
    let mut diffs: Vec<f64> = Vec::new();
    for (x, y) in a.iter().zip(b) {
        if x.prim >= 0 && y.prim >= 0 {
            same += usize::from(x.prim == y.prim);
            diffs.push((x.t as f64 - y.t as f64).abs() / (y.t.abs() as f64).max(1e-6));
        }
    }
    diffs.sort_by(f64::total_cmp);
    let both = diffs.len();
    HitComparison {
        rays: a.len(),
        hit_miss_agree: if a.is_empty() {
            1.0
        } else {
            agree as f64 / a.len() as f64
        },
        same_triangle: if both == 0 {
            1.0
        } else {
            same as f64 / both as f64
        },
        max_rel_t_diff: diffs.last().copied().unwrap_or(0.0),
        median_rel_t_diff: if both == 0 { 0.0 } else { diffs[both / 2] },
    }
}
