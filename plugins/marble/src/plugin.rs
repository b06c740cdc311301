//! The plugin: registers the `Marble` component and the stage that binds marble textures.

use raystage_engine::tables::TextureBinding;
use raystage_engine::{
    EngineBuilder, Phase, Plugin, SceneTables, Stage, StageContext, StageError, TEXTURE_LOOKUP,
};
use raystage_engine::{RegisterComponents as _, Render, StageExt as _, With};

use crate::{Marble, MarbleTexture};

/// Registers `Marble` and the `gather-marble` stage.
///
/// ```
/// use raystage_engine::EngineBuilder;
/// let engine = EngineBuilder::new().add_plugin(raystage_marble::MarblePlugin).build();
/// assert!(engine.stages().iter().any(|s| s.name == "gather-marble"));
/// ```
pub struct MarblePlugin;

impl Plugin<Render> for MarblePlugin {
    fn build(&self, b: &mut EngineBuilder) {
        // Tagged: evaluated per hit (not a constant colour), which the plan reports.
        b.register_tagged_component::<Marble>("Marble", &[TEXTURE_LOOKUP]);
        b.add_stage(
            Stage::world("gather-marble", Phase::Extract, gather)
                .about("bind Marble textures to their objects")
                // Skipped (and said so by `raystage plan`) when no entity has a Marble.
                .needs::<With<Marble>>()
                // Texture slots live in the scene tables that `index-objects` creates.
                .needs::<SceneTables>()
                .writes::<SceneTables>(),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let tables = cx.resources.need_mut::<SceneTables>();
    for (e, m) in tables.entities_with::<Marble>(cx.world) {
        // The noise table is built here, once per entity, not per hit.
        let slot = tables.add_texture(Box::new(MarbleTexture::new(m)));
        tables.texture_of.insert(e, TextureBinding::Slot(slot));
    }
    Ok(())
}
