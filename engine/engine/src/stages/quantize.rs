//! `quantize`: levels D with Floyd-Steinberg dithering.

use raystage_core::{RenderSettings, Rgb};

use crate::output::Quantized;
use crate::output::{RowDither, quantize_dither_with};
use crate::{
    Buffer, Film, Phase, PixelColors, Resources, RowSink, SampleRadiance, Slot, Stage,
    StageContext, StageError, StageExt,
};

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("quantize", Phase::Output, run)
        .about("quantise to D levels with Floyd-Steinberg dithering")
        .needs_any(&[
            Slot::of::<Buffer<PixelColors>>(),
            Slot::of::<Buffer<SampleRadiance>>(),
        ])
        .reads::<Film>()
        .writes::<Quantized>()
        .streams(sink)
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let film = cx
        .resources
        .get::<Film>()
        .ok_or_else(|| StageError::new("no film was rendered"))?;
    let q = quantize_dither_with(film, cx.settings.levels, cx.settings.transfer);
    cx.resources.insert(q);
    Ok(())
}

/// The streamed form: each band is dithered once the bands above it are, while the rest of
/// the frame renders (what is left after the tiles is the last band's rows).
fn sink(settings: &RenderSettings) -> Box<dyn RowSink> {
    Box::new(
        RowDither::new(settings.width, settings.height, settings.levels)
            .with_transfer(settings.transfer),
    )
}

impl RowSink for RowDither {
    fn rows(&mut self, pixels: &[Rgb]) {
        self.push(pixels);
    }

    fn finish(self: Box<Self>, resources: &mut Resources) -> Result<(), StageError> {
        resources.insert(RowDither::finish(*self));
        Ok(())
    }
}
