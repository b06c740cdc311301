//! `extract-camera` and `camera-rays`.

use raystage_core::sampler::PixelSampler;
use raystage_core::{Camera, CameraBasis, LANES, RayBundle, SampleMethod};

use crate::{
    Buffer, CameraRays, FrameContext, Phase, Resource, SceneTables, Stage, StageContext,
    StageError, StageExt, Tile, With,
};

/// The camera's image-plane frame (`extract-camera`), for making camera rays.
#[derive(Clone, Copy, Debug)]
pub struct CameraView(pub CameraBasis);

impl Resource for CameraView {}

/// The `extract-camera` stage.
#[must_use]
pub fn extract_stage() -> Stage {
    Stage::world("extract-camera", Phase::Extract, extract)
        .about("the camera's image-plane frame")
        .needs::<With<Camera>>()
        .reads::<SceneTables>()
        .writes::<CameraView>()
}

fn extract(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let tables = cx.resources.get::<SceneTables>();
    let cams: Vec<Camera> = match tables {
        Some(t) => t
            .entities_with::<Camera>(cx.world)
            .into_iter()
            .map(|(_, c)| c)
            .collect(),
        None => cx
            .world
            .query::<&Camera>()
            .iter()
            .map(|(_, c)| *c)
            .collect(),
    };
    if cams.len() > 1 {
        return Err(StageError::new(format!(
            "the scene has {} cameras; exactly one entity may have a Camera",
            cams.len()
        )));
    }
    let basis = cams[0]
        .try_basis(cx.settings.width, cx.settings.height)
        .map_err(|e| StageError::new(e.to_string()))?;
    cx.resources.insert(CameraView(basis));
    Ok(())
}

/// The `camera-rays` stage.
#[must_use]
pub fn rays_stage() -> Stage {
    Stage::tile("camera-rays", Phase::Generate, rays)
        .about("one camera ray per sample: uniform N x N grid or random positions")
        .needs::<CameraView>()
        .writes::<Buffer<CameraRays>>()
}

raystage_core::simd_dispatch!(
    /// [`tile_rays`] compiled for the widest SIMD the CPU has: the loops between the SIMD
    /// kernels (masks, lane bookkeeping, copies) get the wide registers too.
    fn rays(frame: &FrameContext<'_>, tile: &mut Tile) => tile_rays
);

#[inline(always)]
fn tile_rays(frame: &FrameContext<'_>, tile: &mut Tile) {
    let basis = &frame.resources.need::<CameraView>().0;
    let n = frame.settings.supersample.max(1);
    let inv = 1.0 / f64::from(n);
    let set = frame.samples;
    let spp = frame.spp as usize;
    let total = tile.sample_count();
    let mut rays = tile.buffers.take::<CameraRays>();
    rays.0
        .set_len(total.div_ceil(LANES), || RayBundle::new(basis.eye, 0));
    let (mut u, mut v) = ([0.0; LANES], [0.0; LANES]);
    let (mut px, mut py) = ([0.0; LANES], [0.0; LANES]);
    let mut local = [0u32; LANES];
    let mut pixels = [set.pixel(0); LANES];
    for b in 0..rays.0.len() {
        let k0 = b * LANES;
        let m = (total - k0).min(LANES);
        let (i0, s0) = (k0 / spp, k0 % spp);
        let one_pixel = s0 + m <= spp;
        if one_pixel {
            // The common case (spp a multiple of the lanes, or more than them): one pixel.
            let (x, y) = tile.pixel_xy(i0);
            px = [f64::from(x); LANES];
            py = [f64::from(y); LANES];
            for (l, local) in local.iter_mut().enumerate() {
                *local = (s0 + l.min(m - 1)) as u32;
            }
            pixels[0] = set.pixel(tile.global_pixel(i0));
        } else {
            let (mut i, mut s) = (i0, s0);
            for l in 0..m {
                let (x, y) = tile.pixel_xy(i);
                (px[l], py[l], local[l]) = (f64::from(x), f64::from(y), s as u32);
                if l == 0 || s == 0 {
                    pixels[l] = set.pixel(tile.global_pixel(i));
                } else {
                    pixels[l] = pixels[l - 1];
                }
                s += 1;
                if s == spp {
                    (i, s) = (i + 1, 0);
                }
            }
        }
        match frame.settings.sample_method {
            // The grid's cell (m1, m2) is sample m1 * n + m2.
            SampleMethod::Uniform => {
                for l in 0..m {
                    u[l] = f64::from(local[l] / n) * inv;
                    v[l] = f64::from(local[l] % n) * inv;
                }
            }
            // One pixel: its key is shared, not gathered lane by lane.
            SampleMethod::Random if one_pixel => {
                pixels[0].camera_2d_lanes(s0 as u32, m, &mut u, &mut v);
            }
            SampleMethod::Random => {
                PixelSampler::camera_2d_each(&pixels, &local, m, &mut u, &mut v)
            }
        }
        // Written straight into the tile's bundle (a copy from a local array cost a tenth
        // of the stage). Lanes from `m` on hold finite filler.
        let bundle = &mut rays.0[b];
        bundle.reset(basis.eye, m);
        bundle_rays(basis, &px, &py, &u, &v, bundle);
    }
    tile.buffers.put(rays);
    tile.counters.camera_rays += total as u64;
}

raystage_core::simd_dispatch!(
    /// [`rays_lanes`] compiled for the widest SIMD the CPU has.
    fn bundle_rays(
        basis: &CameraBasis,
        x: &[f64; LANES],
        y: &[f64; LANES],
        u: &[f64; LANES],
        v: &[f64; LANES],
        out: &mut RayBundle,
    ) => rays_lanes
);

/// The directions of the rays through `(x[l] + u[l], y[l] + v[l])` into the bundle's lanes
/// ([`CameraBasis::ray`]; the bundle's origin is the eye).
#[inline(always)]
fn rays_lanes(
    basis: &CameraBasis,
    x: &[f64; LANES],
    y: &[f64; LANES],
    u: &[f64; LANES],
    v: &[f64; LANES],
    out: &mut RayBundle,
) {
    for l in 0..LANES {
        let d = basis.ray(x[l] + u[l], y[l] + v[l]).dir;
        out.x[l] = d.x;
        out.y[l] = d.y;
        out.z[l] = d.z;
    }
}
