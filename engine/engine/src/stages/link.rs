//! `link`: the scene geometry from the shape tables.

use crate::{Phase, SceneGeometry, SceneTables, Stage, StageContext, StageError, StageExt};

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("link", Phase::Accelerate, run)
        .about("scene geometry from the shape tables")
        .needs::<SceneTables>()
        .writes::<SceneTables>()
        .writes::<SceneGeometry>()
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let tables = cx.resources.need_mut::<SceneTables>();
    let sets = std::mem::take(&mut tables.shape_sets);
    cx.resources.insert(SceneGeometry::new(sets));
    Ok(())
}
