//! `index-objects`: dense object ids in file order.

use crate::{Phase, SceneTables, Stage, StageContext, StageError, StageExt};

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("index-objects", Phase::Extract, run)
        .about("give every entity a dense object id in file order")
        .writes::<SceneTables>()
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    cx.resources.insert(SceneTables::index(cx.world));
    Ok(())
}
