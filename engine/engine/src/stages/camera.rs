//! `extract-camera` and `camera-rays`.

use raystage_core::{Camera, CameraBasis, LANES, Ray, SampleMethod, SampleSet};

use crate::{FrameContext, Need, Phase, SceneTables, Stage, StageContext, StageError, Tile};

/// The `extract-camera` stage.
#[must_use]
pub fn extract_stage() -> Stage {
    Stage::world("extract-camera", Phase::Extract, extract)
        .about("the camera's image-plane frame")
        .needs(Need::entities::<Camera>("Camera"))
        .writes(&["camera"])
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
    cx.resources.insert(basis);
    Ok(())
}

/// The `camera-rays` stage.
#[must_use]
pub fn rays_stage() -> Stage {
    Stage::tile("camera-rays", Phase::Generate, rays)
        .about("one camera ray per sample: uniform N x N grid or random positions")
        .needs(Need::Resource("camera"))
        .writes(&["camera-rays"])
}

/// The samples this run takes: the engine's [`SampleSet`] resource (a progressive pass), else
/// all `spp` samples from index 0 with the scene's sampler.
#[must_use]
pub fn sample_set(frame: &FrameContext<'_>) -> SampleSet {
    frame
        .resources
        .get::<SampleSet>()
        .copied()
        .unwrap_or(SampleSet {
            kind: frame.settings.sampler,
            seed: frame.settings.seed,
            first: 0,
            count: frame.spp,
            randomisation: frame.settings.randomisation,
        })
}

fn rays(frame: &FrameContext<'_>, tile: &mut Tile) {
    let basis = frame
        .resources
        .get::<CameraBasis>()
        .expect("planned after extract-camera");
    let n = frame.settings.supersample.max(1);
    let inv = 1.0 / f64::from(n);
    let set = sample_set(frame);
    for i in 0..tile.pixel_count() {
        let (x, y) = tile.pixel_xy(i);
        let (x, y) = (f64::from(x), f64::from(y));
        match frame.settings.sample_method {
            SampleMethod::Uniform => {
                for m1 in 0..n {
                    for m2 in 0..n {
                        tile.rays
                            .push(basis.ray(x + f64::from(m1) * inv, y + f64::from(m2) * inv));
                    }
                }
            }
            SampleMethod::Random => {
                let pixel = set.pixel(tile.global_pixel(i));
                let (mut u, mut v) = ([0.0; LANES], [0.0; LANES]);
                let mut s = 0;
                while s < frame.spp {
                    let m = ((frame.spp - s) as usize).min(LANES);
                    pixel.camera_2d_lanes(s, m, &mut u, &mut v);
                    // Written straight into the tile's buffer (a copy from a local array
                    // cost a tenth of the stage).
                    let at = tile.rays.len();
                    tile.rays.resize(at + m, Ray::new(basis.eye, basis.eye));
                    random_rays(basis, x, y, &u, &v, &mut tile.rays[at..]);
                    s += m as u32;
                }
            }
        }
    }
    tile.counters.camera_rays += tile.rays.len() as u64;
}

raystage_core::simd_dispatch!(
    /// [`random_rays_lanes`] compiled for the widest SIMD the CPU has.
    fn random_rays(
        basis: &CameraBasis,
        x: f64,
        y: f64,
        u: &[f64; LANES],
        v: &[f64; LANES],
        out: &mut [Ray],
    ) => random_rays_lanes
);

/// The rays through `(x + u[l], y + v[l])` into `out` (at most `LANES`), lane by lane
/// ([`CameraBasis::ray`]).
#[inline(always)]
fn random_rays_lanes(
    basis: &CameraBasis,
    x: f64,
    y: f64,
    u: &[f64; LANES],
    v: &[f64; LANES],
    out: &mut [Ray],
) {
    for (l, ray) in out.iter_mut().take(LANES).enumerate() {
        *ray = basis.ray(x + u[l], y + v[l]);
    }
}
