//! The renderer's two kinds of stage function and what each sees.

use hecs::World;
use raystage_core::RenderSettings;
use raystage_pipeline::{Resources, StageResources, Tag};

use crate::{FrameContext, StageError, Tile};

/// What a world stage sees.
pub struct StageContext<'a> {
    /// The scene.
    pub world: &'a World,
    /// Render settings.
    pub settings: &'a RenderSettings,
    /// What earlier stages wrote, as far as the stage declares it.
    pub resources: StageResources<'a>,
    /// What plugins registered by name (integrators, and kinds such as BSDFs and emitters
    /// that a plugin's stages look up).
    pub registries: &'a raystage_pipeline::Registries,
    /// [`crate::frame::Modes::force_all`]: do the work even where it changes nothing.
    pub force_all: bool,
    /// [`crate::frame::Modes::sync_output`]: flush output files to the disk.
    pub sync_output: bool,
}

/// A world stage: runs once per frame.
pub type WorldFn = fn(&mut StageContext<'_>) -> Result<(), StageError>;

/// The streamed form of an output stage that reads the film ([`crate::StageExt::streams`]):
/// it takes the film's rows top to bottom while the tiles still render, and then writes what
/// the stage's own run would have written. The engine uses it in place of the run when the
/// stage is the first to run after the tiles and the frame is one pass (not progressive);
/// it must give the run's result exactly, for any grouping of the rows.
pub trait RowSink: Send {
    /// The film's next whole rows (the first call starts at row 0).
    fn rows(&mut self, pixels: &[raystage_core::Rgb]);
    /// Writes the result into `resources`, once every row went to [`RowSink::rows`].
    fn finish(self: Box<Self>, resources: &mut Resources) -> Result<(), StageError>;
}

/// Makes a stage's [`RowSink`] for a frame with these settings.
pub type StreamFn = fn(&RenderSettings) -> Box<dyn RowSink>;
/// A tile stage: runs once per image tile, on many tiles in parallel.
pub type TileFn = fn(&FrameContext<'_>, &mut Tile);

/// How a stage runs.
#[derive(Clone, Copy)]
pub enum StageFn {
    /// Once per frame, over the World.
    World(WorldFn),
    /// Once per tile, on tile buffers.
    Tile(TileFn),
}

/// Tag of shape components whose primitives have bounds (they go into the top-level BVH).
pub const BOUNDED_SHAPE: Tag = Tag("bounded-shape");

/// Tag of texture components evaluated per hit (not folded into a constant colour).
pub const TEXTURE_LOOKUP: Tag = Tag("texture-lookup");
