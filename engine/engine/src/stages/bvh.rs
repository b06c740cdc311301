//! `build-bvh`: the top-level BVH over bounded objects (spheres, polygons, mesh instances...).

use crate::stage::BOUNDED_SHAPE;
use crate::{Phase, SceneGeometry, Stage, StageContext, StageError, StageExt, TopLevelSummary};

/// Below this many bounded primitives a linear scan beats BVH traversal (measured in
/// BENCHMARKS.md), so the stage is skipped.
pub const MIN_PRIMITIVES: usize = 6;

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("build-bvh", Phase::Accelerate, run)
        .about("top-level SAH BVH over bounded primitives; planes stay outside")
        .needs::<SceneGeometry>()
        .needs_tagged(
            BOUNDED_SHAPE,
            MIN_PRIMITIVES,
            "a linear scan is faster than a BVH",
        )
        .dump(crate::dump::dump_top_level)
        .writes::<SceneGeometry>()
        .writes::<TopLevelSummary>()
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let geometry = cx.resources.need_mut::<SceneGeometry>();
    let summary = geometry.build_top_level();
    cx.resources.insert(summary);
    Ok(())
}
