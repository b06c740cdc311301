//! The plugin: registers the `Torus` component and the stage that gathers tori.

use raystage_engine::tables::gather_shapes;
use raystage_engine::{
    BOUNDED_SHAPE, EngineBuilder, Phase, Plugin, Stage, StageContext, StageError,
};
use raystage_engine::{RegisterComponents as _, Render, SceneTables, StageExt as _, With};

use crate::Torus;

/// Registers `Torus` and the `gather-tori` stage.
///
/// ```
/// use raystage_engine::EngineBuilder;
/// let engine = EngineBuilder::new().add_plugin(raystage_torus::TorusPlugin).build();
/// assert!(engine.stages().iter().any(|s| s.name == "gather-tori"));
/// ```
pub struct TorusPlugin;

impl Plugin<Render> for TorusPlugin {
    fn build(&self, b: &mut EngineBuilder) {
        // Tagged: tori have bounds, so they count towards (and go into) the top-level BVH.
        b.register_tagged_component::<Torus>("Torus", &[BOUNDED_SHAPE]);
        b.add_stage(
            Stage::world("gather-tori", Phase::Extract, gather)
                .about("copy Torus components into a flat torus table")
                // Skipped (and said so by `raystage plan`) when the scene has no torus.
                .needs::<With<Torus>>()
                // Object ids come from `index-objects`.
                .needs::<SceneTables>()
                .writes::<SceneTables>(),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    gather_shapes::<Torus>(cx, "torus")
}
