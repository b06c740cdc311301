//! The tile loop: tile stages run per 16x8 tile on tile-local buffers, bands of tiles in
//! parallel (rayon), results gathered in band order so images never depend on scheduling.

use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::Engine;
use crate::error_estimate::{PixelAccumulator, ReplicateSums};
use crate::frame::{CaptureBuffers, FrameCapture, TILE_HEIGHT, TILE_WIDTH};
use crate::stage::TileFn;
use crate::{Counters, Film, FrameContext, Tile};

impl Engine {
    pub(super) fn run_tiles(
        &self,
        tile_stages: &[(usize, TileFn)],
        film_from: Option<FilmSource>,
        estimate: bool,
    ) -> (
        Option<Film>,
        Vec<Duration>,
        Counters,
        Option<FrameCapture>,
        Option<crate::error_estimate::PixelStats>,
    ) {
        let (w, h) = (self.settings.width, self.settings.height);
        let spp = self.settings.samples_per_pixel();
        let modes = self.modes;
        let frame = FrameContext {
            settings: &self.settings,
            resources: &self.resources,
            spp,
            modes,
        };
        let set = crate::stages::camera::sample_set(&frame);
        let mut film = Film::new(w, h);
        let bands = h.div_ceil(TILE_HEIGHT) as u64;
        let done = std::sync::atomic::AtomicU64::new(0);
        let progress = self.progress.clone();
        let band_len = (w * TILE_HEIGHT) as usize;
        let n = tile_stages.len();
        type BandResult = (Vec<Duration>, Counters, Option<CaptureBuffers>);
        // The per-pixel sums, whole-image like the film (and like it allocated untouched):
        // each band fills its own rows in place.
        let pixels = w as usize * h as usize;
        let mut pixel_sums =
            crate::PixelBuf::<PixelAccumulator>::zeroed(if estimate { pixels } else { 0 });
        let paired = estimate && set.paired();
        let mut replicates =
            crate::PixelBuf::<ReplicateSums>::zeroed(if paired { pixels } else { 0 });
        let band = |band: usize,
                    out: &mut [raystage_core::Rgb],
                    band_stats: &mut [PixelAccumulator],
                    band_replicates: &mut [ReplicateSums]|
         -> BandResult {
            let mut tile = Tile::new(w, spp);
            if modes.capture {
                tile.capture = Some(Box::default());
            }
            let mut band_capture = modes.capture.then(CaptureBuffers::default);
            let mut times = vec![Duration::ZERO; n];
            let y0 = band as u32 * TILE_HEIGHT;
            let th = TILE_HEIGHT.min(h - y0);
            let band_pixels = (w * th) as usize;
            let mut x0 = 0;
            while x0 < w {
                let tw = TILE_WIDTH.min(w - x0);
                tile.reset(x0, y0, tw, th);
                for (k, (_, f)) in tile_stages.iter().enumerate() {
                    let t = Instant::now();
                    f(&frame, &mut tile);
                    times[k] += t.elapsed();
                }
                let src = match film_from {
                    Some(FilmSource::Pixels) => &tile.pixels,
                    Some(FilmSource::Samples) => &tile.samples,
                    None => &tile.pixels,
                };
                let at = |i: usize| {
                    let (x, y) = tile.pixel_xy(i);
                    ((y - y0) * w + x) as usize
                };
                if estimate {
                    crate::error_estimate::accumulate_tile(
                        &tile,
                        &set,
                        band_stats,
                        band_replicates,
                        w as usize,
                    );
                }
                if film_from.is_some() {
                    debug_assert_eq!(src.len(), tile.pixel_count());
                    // Row by row (`at` divides by the tile width for every pixel).
                    let (tw, x0) = (tw as usize, x0 as usize);
                    for (r, row) in src.chunks_exact(tw).enumerate() {
                        out[r * w as usize + x0..][..tw].copy_from_slice(row);
                    }
                }
                if let (Some(band), Some(t)) = (&mut band_capture, &tile.capture) {
                    scatter(&mut band.depth, &t.depth, band_pixels, f32::INFINITY, at);
                    scatter(&mut band.normal, &t.normal, band_pixels, [0.0; 3], at);
                    scatter(&mut band.object, &t.object, band_pixels, -1, at);
                    scatter(&mut band.direct, &t.direct, band_pixels, [0.0; 3], at);
                    scatter(
                        &mut band.light_samples,
                        &t.light_samples,
                        band_pixels,
                        0,
                        at,
                    );
                    scatter(
                        &mut band.reflection_depth,
                        &t.reflection_depth,
                        band_pixels,
                        0,
                        at,
                    );
                    scatter(&mut band.variance, &t.variance, band_pixels, 0.0, at);
                }
                x0 += tw;
            }
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if let Some(p) = &progress {
                p(d, bands);
            }
            (times, tile.counters, band_capture)
        };
        let chunk = band_len.max(1);
        let films = film.pixels.par_chunks_mut(chunk);
        let results: Vec<BandResult> = if paired {
            films
                .zip(pixel_sums.par_chunks_mut(chunk))
                .zip(replicates.par_chunks_mut(chunk))
                .enumerate()
                .map(|(i, ((out, sums), reps))| band(i, out, sums, reps))
                .collect()
        } else if estimate {
            films
                .zip(pixel_sums.par_chunks_mut(chunk))
                .enumerate()
                .map(|(i, (out, sums))| band(i, out, sums, &mut []))
                .collect()
        } else {
            films
                .enumerate()
                .map(|(i, out)| band(i, out, &mut [], &mut []))
                .collect()
        };
        let shaded = tile_stages
            .iter()
            .any(|(i, _)| self.stages[*i].writes.contains(&"sample-radiance"));
        let stats = (shaded && estimate).then(|| crate::error_estimate::PixelStats {
            width: w,
            height: h,
            paired: set.paired(),
            pixels: pixel_sums,
            replicates,
        });
        let mut times = vec![Duration::ZERO; n];
        let mut counters = Counters::default();
        let mut capture = modes.capture.then(|| FrameCapture {
            width: w,
            height: h,
            ..FrameCapture::default()
        });
        for (tb, cb, band) in results {
            for (a, b) in times.iter_mut().zip(tb) {
                *a += b;
            }
            counters.add(&cb);
            if let (Some(frame), Some(band)) = (&mut capture, band) {
                let b = &mut frame.buffers;
                b.depth.extend(band.depth);
                b.normal.extend(band.normal);
                b.object.extend(band.object);
                b.direct.extend(band.direct);
                b.light_samples.extend(band.light_samples);
                b.reflection_depth.extend(band.reflection_depth);
                b.variance.extend(band.variance);
            }
        }
        (film_from.map(|_| film), times, counters, capture, stats)
    }
}

/// Copies a tile's per-pixel buffer into its band's, allocating the band's on first use.
fn scatter<T: Copy>(
    band: &mut Vec<T>,
    tile: &[T],
    len: usize,
    empty: T,
    at: impl Fn(usize) -> usize,
) {
    if tile.is_empty() {
        return;
    }
    if band.is_empty() {
        band.resize(len, empty);
    }
    for (i, v) in tile.iter().enumerate() {
        band[at(i)] = *v;
    }
}

/// Which tile buffer becomes the film.
#[derive(Clone, Copy)]
pub(super) enum FilmSource {
    Pixels,
    Samples,
}
