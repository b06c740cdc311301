//! `reduce-supersamples`: each pixel is the mean of its finite samples.

use raystage_core::Rgb;

use crate::{Buffer, FrameContext, Phase, PixelColors, SampleRadiance, Stage, StageExt, Tile};

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::tile("reduce-supersamples", Phase::Resolve, run)
        .about("mean of each pixel's samples (NaN/inf samples dropped and counted)")
        .needs::<Buffer<SampleRadiance>>()
        .run_if("more than one sample per pixel", |p| {
            match p.settings.samples_per_pixel() {
                1 if p.force_all => Ok("1 sample per pixel: forced on".into()),
                1 => Err("1 sample per pixel: the samples are the pixels".into()),
                n => Ok(format!("{n} samples per pixel")),
            }
        })
        .dump(crate::dump::dump_reduce)
        .writes::<Buffer<PixelColors>>()
}

raystage_core::simd_dispatch!(
    /// [`run_lanes`] compiled for the widest SIMD the CPU has: the loops between the SIMD
    /// kernels (masks, lane bookkeeping, copies) get the wide registers too.
    fn run(frame: &FrameContext<'_>, tile: &mut Tile) => run_lanes
);

#[inline(always)]
fn run_lanes(frame: &FrameContext<'_>, tile: &mut Tile) {
    let spp = frame.spp as usize;
    let mut out = tile.buffers.take::<PixelColors>();
    let shaded = tile
        .buffers
        .get::<SampleRadiance>()
        .expect("planned after shading");
    if tile.capture.is_none() {
        means(shaded, &mut out.0, tile.pixel_count(), spp);
        tile.buffers.put(out);
        return;
    }
    let (samples, valid) = (&shaded.samples, &shaded.valid);
    for i in 0..tile.pixel_count() {
        let (mut sum, mut n) = (Rgb::ZERO, 0u32);
        for s in i * spp..(i + 1) * spp {
            if valid[s] {
                sum += samples[s];
                n += 1;
            }
        }
        let mean = mean_of(sum, n);
        out.0.push(mean);
        if let Some(c) = &mut tile.capture {
            let mut var = Rgb::ZERO;
            for s in i * spp..(i + 1) * spp {
                if valid[s] {
                    let d = samples[s] - mean;
                    var += d * d;
                }
            }
            let var = if n > 1 {
                var / f64::from(n - 1)
            } else {
                Rgb::ZERO
            };
            c.variance.push(((var.x + var.y + var.z) / 3.0) as f32);
        }
    }
}

/// Each pixel's mean of its finite samples, summed in sample order. A dropped sample's
/// colour is `+0` (shade writes it so) and adding `+0` changes no sum (one that starts at
/// `+0` is never `-0`): every sample is added, without a branch, and only the finite ones
/// counted.
fn means(shaded: &SampleRadiance, pixels: &mut Vec<Rgb>, count: usize, spp: usize) {
    let SampleRadiance { samples, valid } = shaded;
    debug_assert_eq!(samples.len(), count * spp, "every sample shaded");
    for (s, ok) in samples.chunks_exact(spp).zip(valid.chunks_exact(spp)) {
        let mut sum = Rgb::ZERO;
        let mut n = 0u32;
        for (c, &ok) in s.iter().zip(ok) {
            debug_assert!(ok || *c == Rgb::ZERO);
            sum += *c;
            n += u32::from(ok);
        }
        pixels.push(mean_of(sum, n));
    }
}

/// The mean of `n` samples summing to `sum` (black without any).
#[inline]
fn mean_of(sum: Rgb, n: u32) -> Rgb {
    if n > 0 { sum / f64::from(n) } else { Rgb::ZERO }
}
