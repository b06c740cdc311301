//! The `normals` integrator: each sample's colour is its primary hit's shading normal mapped
//! to `0.5 * (n + 1)` (black where the ray misses). No lights, materials or bounces: a
//! quick look at geometry, UV-free, and the smallest example of an integrator plugin.
//!
//! ```ron
//! settings: (integrator: Some("normals"))
//! ```

use raystage_core::Rgb;
use raystage_engine::integrator::RegisterIntegrator;
use raystage_engine::{
    Buffer, CameraRays, EngineBuilder, FrameContext, Phase, Plugin, PrimaryHits, Render,
    SampleRadiance, SceneGeometry, Stage, StageExt, Tile, integrator_is,
};

/// The integrator's registered name.
pub const NAME: &str = "normals";

/// Registers the `normals` integrator and its one stage, `shade-normals`.
pub struct NormalsPlugin;

impl Plugin<Render> for NormalsPlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_integrator(NAME, "shading normals as colours (debugging)");
        b.add_stage(
            Stage::tile("shade-normals", Phase::Shade, shade)
                .about("each sample's shading normal as 0.5 * (n + 1); black for a miss")
                .requires(integrator_is(NAME))
                .needs::<Buffer<CameraRays>>()
                .needs::<Buffer<PrimaryHits>>()
                .needs::<SceneGeometry>()
                .writes::<Buffer<SampleRadiance>>(),
        );
    }
}

/// The colour of a unit normal.
#[must_use]
pub fn normal_color(n: raystage_core::DVec3) -> Rgb {
    (n + 1.0) * 0.5
}

fn shade(frame: &FrameContext<'_>, tile: &mut Tile) {
    let geometry = frame.resources.need::<SceneGeometry>();
    let mut out = tile.buffers.take::<SampleRadiance>();
    for k in 0..tile.sample_count() {
        let c = match tile.hit(k) {
            Some(hit) => normal_color(geometry.surface(&tile.ray(k), &hit).n),
            None => Rgb::ZERO,
        };
        out.samples.push(c);
        out.valid.push(true);
    }
    tile.buffers.put(out);
}
