//! `write-image`: the output file, written atomically.

use std::io::Write;
use std::path::Path;

use crate::output::{ImageFormat, Quantized, encode_pfm, encode_png, write_atomic_with, write_ppm};
use crate::{Film, Phase, Stage, StageContext, StageError, StageExt};

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("write-image", Phase::Output, run)
        .about("write PPM (P6), PNG or PFM by the output's extension")
        .needs::<Quantized>()
        .run_if("an output file", |p| match &p.settings.output {
            Some(o) => Ok(format!("to {o}")),
            None => Err("no output file set".into()),
        })
        .reads::<Film>()
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let path = Path::new(
        cx.settings
            .output
            .as_deref()
            .expect("planned with an output"),
    );
    let format = ImageFormat::from_path(path).map_err(StageError::new)?;
    let durable = cx.sync_output;
    match format {
        // D > 256 gives a valid 16-bit PPM (the legacy program wrote invalid files there).
        ImageFormat::Ppm => {
            let q = quantized(cx)?;
            write_atomic_with(path, durable, |f| write_ppm(q, f))
        }
        ImageFormat::Png => {
            let bytes = encode_png(quantized(cx)?).map_err(StageError::new)?;
            write_atomic_with(path, durable, |f| f.write_all(&bytes))
        }
        ImageFormat::Pfm => {
            let film = cx
                .resources
                .get::<Film>()
                .ok_or_else(|| StageError::new("no film"))?;
            let bytes = encode_pfm(film);
            write_atomic_with(path, durable, |f| f.write_all(&bytes))
        }
    }
    .map_err(StageError::new)
}

fn quantized<'a>(cx: &'a StageContext<'_>) -> Result<&'a Quantized, StageError> {
    cx.resources
        .get::<Quantized>()
        .ok_or_else(|| StageError::new("no quantised image"))
}
