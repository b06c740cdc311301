//! `cast`: the closest hit of every camera ray.

use crate::{FrameContext, Need, Phase, SceneGeometry, Stage, Tile};

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::tile("cast", Phase::Cast, run)
        .about("closest hit of each camera ray")
        .needs(Need::Resource("camera-rays"))
        .needs(Need::Resource("scene-geometry"))
        .writes(&["primary-hits"])
}

fn run(frame: &FrameContext<'_>, tile: &mut Tile) {
    let geometry = frame
        .resources
        .get::<SceneGeometry>()
        .expect("planned after link");
    tile.hits
        .extend(tile.rays.iter().map(|r| geometry.closest(r, f64::INFINITY)));
}
