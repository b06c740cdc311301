//! A constant colour. Folded into the material at link time: no per-hit lookup.

use raystage_core::validate::{InField, Invalid, check_color};
use raystage_core::{Rgb, Validate};
use raystage_engine::tables::TextureBinding;
use raystage_engine::{EngineBuilder, Phase, Plugin, SceneTables, Stage, StageContext, StageError};
use raystage_engine::{RegisterComponents as _, Render, StageExt as _, With};
use serde::{Deserialize, Serialize};

/// Solid colour texture component.
///
/// ```ron
/// { "Sphere": (center: (0, 0, 1), radius: 1), "Solid": (color: (1, 0.5, 0)) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solid {
    /// Linear colour, >= 0.
    pub color: Rgb,
}

impl Validate for Solid {
    fn validate(&self) -> Result<(), Invalid> {
        check_color("solid color", self.color).in_field("color")
    }
}

/// Registers `Solid` and the `gather-solid` stage.
pub struct SolidPlugin;

impl Plugin<Render> for SolidPlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_component::<Solid>("Solid");
        b.add_stage(
            Stage::world("gather-solid", Phase::Extract, gather)
                .about("bind Solid colours to their objects (folded into materials)")
                .needs::<With<Solid>>()
                .needs::<SceneTables>()
                .writes::<SceneTables>(),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let tables = cx.resources.need_mut::<SceneTables>();
    for (e, s) in tables.entities_with::<Solid>(cx.world) {
        tables
            .texture_of
            .insert(e, TextureBinding::Constant(s.color));
    }
    Ok(())
}
