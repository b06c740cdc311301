//! `extract-lights`: lights in file order.

use raystage_core::Light;

use crate::{Need, Phase, SceneTables, Stage, StageContext, StageError};

/// The scene's lights, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lights(pub Vec<Light>);

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("extract-lights", Phase::Extract, run)
        .about("lights in file order")
        .needs(Need::entities::<Light>("Light"))
        .needs(Need::Resource("scene-tables"))
        .writes(&["lights"])
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let tables = cx
        .resources
        .get::<SceneTables>()
        .expect("planned after index-objects");
    let lights = tables
        .entities_with::<Light>(cx.world)
        .into_iter()
        .map(|(_, l)| l)
        .collect();
    cx.resources.insert(Lights(lights));
    Ok(())
}
