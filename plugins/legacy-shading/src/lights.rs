//! `extract-lights`: lights in file order.

use crate::Light;

use raystage_engine::{
    Phase, Resource, SceneTables, Stage, StageContext, StageError, StageExt, With, integrator_is,
};

/// The scene's lights, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lights(pub Vec<Light>);

impl Resource for Lights {}

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("extract-lights", Phase::Extract, run)
        .about("lights in file order")
        .requires(integrator_is(crate::NAME))
        .needs::<With<Light>>()
        .needs::<SceneTables>()
        .writes::<Lights>()
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let tables = cx.resources.need::<SceneTables>();
    let lights = tables
        .entities_with::<Light>(cx.world)
        .into_iter()
        .map(|(_, l)| l)
        .collect();
    cx.resources.insert(Lights(lights));
    Ok(())
}
