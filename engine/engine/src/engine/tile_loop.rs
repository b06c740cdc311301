//! The tile loop: tile stages run per 16x8 tile on tile-local buffers (16x2 in the last
//! rows), bands of tiles in parallel (rayon), results gathered in band order so images
//! never depend on scheduling. The threads take the bands top to bottom, so they finish
//! nearly in order; a streamed output stage ([`RowSink`]) gets each band's rows as soon as
//! the bands above are done.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use super::Engine;
use crate::error_estimate::{PixelAccumulator, ReplicateSums};
use crate::frame::{CaptureBuffers, FrameCapture, TILE_HEIGHT, TILE_WIDTH};
use crate::stage::TileFn;
use crate::{Counters, Film, FrameContext, PixelColors, RowSink, SampleRadiance, Tile};
use raystage_core::Rgb;

impl Engine {
    pub(super) fn run_tiles(
        &self,
        tile_stages: &[(usize, TileFn)],
        set: raystage_core::SampleSet,
        film_from: Option<FilmSource>,
        estimate: bool,
        sink: Option<&mut dyn RowSink>,
    ) -> (
        Option<Film>,
        Vec<Duration>,
        Counters,
        Option<FrameCapture>,
        Option<crate::error_estimate::PixelStats>,
        Duration,
    ) {
        let (w, h) = (self.settings.width, self.settings.height);
        let spp = self.settings.samples_per_pixel();
        let modes = self.modes;
        // One context per stage: each sees the resources through its own declarations.
        let frames: Vec<FrameContext<'_>> = tile_stages
            .iter()
            .map(|&(i, _)| FrameContext {
                settings: &self.settings,
                resources: raystage_pipeline::SharedResources::new(
                    &self.resources,
                    &self.accesses[i],
                ),
                spp,
                samples: set,
                modes,
            })
            .collect();
        let mut film = Film::new(w, h);
        let rows = band_rows(h);
        let band_count = rows.len();
        let bands = band_count as u64;
        let done = std::sync::atomic::AtomicU64::new(0);
        let progress = self.progress.clone();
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
                    tile: &mut Tile,
                    out: &mut [Rgb],
                    band_stats: &mut [PixelAccumulator],
                    band_replicates: &mut [ReplicateSums]|
         -> BandResult {
            let mut band_capture = modes.capture.then(CaptureBuffers::default);
            let mut times = vec![Duration::ZERO; n];
            let (y0, th) = rows[band];
            let band_pixels = (w * th) as usize;
            let mut x0 = 0;
            while x0 < w {
                let tw = TILE_WIDTH.min(w - x0);
                tile.reset(x0, y0, tw, th);
                for (k, (_, f)) in tile_stages.iter().enumerate() {
                    let t = Instant::now();
                    f(&frames[k], tile);
                    times[k] += t.elapsed();
                }
                let src: &[Rgb] = match film_from {
                    Some(FilmSource::Pixels) => tile.buffers.get::<PixelColors>().map(|p| &p.0[..]),
                    Some(FilmSource::Samples) => {
                        tile.buffers.get::<SampleRadiance>().map(|s| &s.samples[..])
                    }
                    None => None,
                }
                .unwrap_or_default();
                let at = |i: usize| {
                    let (x, y) = tile.pixel_xy(i);
                    ((y - y0) * w + x) as usize
                };
                if estimate {
                    crate::error_estimate::accumulate_tile(
                        tile,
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
                    scatter(&mut band.albedo, &t.albedo, band_pixels, [0.0; 3], at);
                    let none = [[0.0; 3]; crate::frame::BOUNCE_IMAGES];
                    scatter(&mut band.bounces, &t.bounces, band_pixels, none, at);
                }
                x0 += tw;
            }
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if let Some(p) = &progress {
                p(d, bands);
            }
            (times, std::mem::take(&mut tile.counters), band_capture)
        };
        // Each band's buffers, taken by the thread that renders it.
        let (mut film_rest, mut sums_rest, mut reps_rest) = (
            &mut film.pixels[..],
            &mut pixel_sums[..],
            &mut replicates[..],
        );
        let parts: Vec<Mutex<Option<BandParts<'_>>>> = rows
            .iter()
            .map(|&(_, th)| {
                let len = (w * th) as usize;
                Mutex::new(Some(BandParts {
                    film: split_off(&mut film_rest, len),
                    sums: split_off(&mut sums_rest, len),
                    replicates: split_off(&mut reps_rest, len),
                }))
            })
            .collect();
        let results: Vec<Mutex<Option<BandResult>>> =
            (0..band_count).map(|_| Mutex::new(None)).collect();
        let next = AtomicUsize::new(0);
        let front = sink.map(|sink| RowFront::new(sink, band_count));
        let worker = || {
            // One tile for all the worker's bands: its buffers (grown by the first tiles)
            // are reused, not freed and faulted in again band after band.
            let mut tile = Tile::new(w, spp);
            if modes.capture {
                tile.capture = Some(Box::default());
            }
            loop {
                let b = next.fetch_add(1, Ordering::Relaxed);
                if b >= band_count {
                    break;
                }
                let p = take(&parts[b]);
                let r = band(b, &mut tile, &mut *p.film, p.sums, p.replicates);
                *results[b].lock().expect("no band panicked") = Some(r);
                if let Some(front) = &front {
                    front.done(b, p.film);
                }
            }
        };
        // One worker per thread; each takes the next band top to bottom until none is left.
        rayon::scope(|s| {
            for _ in 1..rayon::current_num_threads() {
                s.spawn(|_| worker());
            }
            worker();
        });
        let streamed = front.map_or(Duration::ZERO, RowFront::finish);
        let results: Vec<BandResult> = results
            .into_iter()
            .map(|r| {
                r.into_inner()
                    .expect("no band panicked")
                    .expect("every band ran")
            })
            .collect();
        drop(parts);
        let shaded = self.tiles_write::<SampleRadiance>(tile_stages);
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
                b.albedo.extend(band.albedo);
                b.bounces.extend(band.bounces);
            }
        }
        (
            film_from.map(|_| film),
            times,
            counters,
            capture,
            stats,
            streamed,
        )
    }
}

/// The last rows of the image go in bands of this many rows: the last work handed out is
/// small, so a thread that runs out of bands waits for at most one of those (with bands of
/// [`TILE_HEIGHT`] rows to the end, two threads waited 1.2-4.7 ms in a slow phase).
const TAIL_BAND: u32 = 2;

/// How many of the last rows go in [`TAIL_BAND`]-row bands.
const TAIL_ROWS: u32 = 2 * TILE_HEIGHT;

/// Each band's first row and height, top to bottom: [`TILE_HEIGHT`] rows, and the last
/// [`TAIL_ROWS`] or more rows in [`TAIL_BAND`]-row bands (the last one may be shorter).
fn band_rows(h: u32) -> Vec<(u32, u32)> {
    let full = h.saturating_sub(TAIL_ROWS) / TILE_HEIGHT;
    let mut rows: Vec<(u32, u32)> = (0..full).map(|b| (b * TILE_HEIGHT, TILE_HEIGHT)).collect();
    let mut y = full * TILE_HEIGHT;
    while y < h {
        let th = TAIL_BAND.min(h - y);
        rows.push((y, th));
        y += th;
    }
    rows
}

/// The first `len` elements of `rest` (all of it when shorter: an empty buffer that is not
/// kept), leaving the others in `rest`.
fn split_off<'a, T>(rest: &mut &'a mut [T], len: usize) -> &'a mut [T] {
    let n = len.min(rest.len());
    let (head, tail) = std::mem::take(rest).split_at_mut(n);
    *rest = tail;
    head
}

/// One band's part of the film and of the per-pixel sums (empty when not kept).
struct BandParts<'a> {
    film: &'a mut [Rgb],
    sums: &'a mut [PixelAccumulator],
    replicates: &'a mut [ReplicateSums],
}

/// A band's parts, taken once.
fn take<'a>(slot: &Mutex<Option<BandParts<'a>>>) -> BandParts<'a> {
    slot.lock()
        .expect("no band panicked")
        .take()
        .expect("each band is taken once")
}

/// Where finished bands wait for the bands above them before their rows go to a
/// [`RowSink`], top to bottom. The thread that finishes a band either feeds the sink
/// itself (every ready band from the top, one at a time, outside the lock) or leaves the
/// band to the thread already feeding it, which looks again before it stops.
struct RowFront<'a, 's> {
    state: Mutex<FrontState<'a>>,
    sink: Mutex<(&'s mut dyn RowSink, Duration)>,
}

struct FrontState<'a> {
    /// The first band not yet fed.
    next: usize,
    /// A thread is feeding the sink.
    busy: bool,
    /// Finished bands not yet fed.
    ready: Vec<Option<&'a [Rgb]>>,
}

impl<'a, 's> RowFront<'a, 's> {
    fn new(sink: &'s mut dyn RowSink, bands: usize) -> Self {
        Self {
            state: Mutex::new(FrontState {
                next: 0,
                busy: false,
                ready: vec![None; bands],
            }),
            sink: Mutex::new((sink, Duration::ZERO)),
        }
    }

    /// Band `b` is finished: its rows, and those of any bands below waiting for it, go to
    /// the sink if the bands above have gone.
    fn done(&self, b: usize, rows: &'a [Rgb]) {
        let mut st = self.state.lock().expect("the sink did not panic");
        st.ready[b] = Some(rows);
        if st.busy {
            return;
        }
        st.busy = true;
        loop {
            let next = st.next;
            let Some(rows) = st.ready.get_mut(next).and_then(Option::take) else {
                st.busy = false;
                return;
            };
            st.next += 1;
            drop(st);
            {
                let mut sink = self.sink.lock().expect("the sink did not panic");
                let t = Instant::now();
                sink.0.rows(rows);
                sink.1 += t.elapsed();
            }
            st = self.state.lock().expect("the sink did not panic");
        }
    }

    /// The time spent in the sink, once every band went to it.
    fn finish(self) -> Duration {
        let st = self.state.into_inner().expect("the sink did not panic");
        debug_assert!(st.next == st.ready.len(), "bands not fed to the sink");
        self.sink.into_inner().expect("the sink did not panic").1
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_cover_every_row_once_with_a_tail_of_short_bands() {
        for h in [1, 2, 7, 8, 15, 16, 17, 23, 24, 31, 61, 480, 481] {
            let rows = band_rows(h);
            let mut y = 0;
            for &(y0, th) in &rows {
                assert_eq!(y0, y, "height {h}: bands in order, no gap");
                assert!((1..=TILE_HEIGHT).contains(&th));
                y += th;
            }
            assert_eq!(y, h, "height {h}: every row");
            // The last TAIL_ROWS rows (or all of a short image) are in short bands.
            let short = rows
                .iter()
                .filter(|r| r.1 <= TAIL_BAND)
                .map(|r| r.1)
                .sum::<u32>();
            assert!(
                short >= TAIL_ROWS.min(h),
                "height {h}: {short} rows in short bands"
            );
        }
    }

    #[test]
    fn split_off_takes_the_head_and_keeps_the_rest() {
        let mut data = [1, 2, 3, 4, 5];
        let mut rest = &mut data[..];
        assert_eq!(split_off(&mut rest, 2), &[1, 2]);
        assert_eq!(split_off(&mut rest, 0), &[] as &[i32]);
        assert_eq!(
            split_off(&mut rest, 9),
            &[3, 4, 5],
            "a short rest gives what there is"
        );
        assert!(split_off(&mut rest, 1).is_empty());
    }
}
