//! `quantize`: levels D with Floyd-Steinberg dithering.

use crate::output::quantize_dither;
use crate::{Film, Need, Phase, Stage, StageContext, StageError};

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("quantize", Phase::Output, run)
        .about("quantise to D levels with Floyd-Steinberg dithering")
        .needs(Need::AnyResource(&["pixel-colors", "sample-radiance"]))
        .writes(&["quantized"])
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let film = cx
        .resources
        .get::<Film>()
        .ok_or_else(|| StageError::new("no film was rendered"))?;
    let q = quantize_dither(film, cx.settings.levels);
    cx.resources.insert(q);
    Ok(())
}
