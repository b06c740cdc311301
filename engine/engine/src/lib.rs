//! The raystage engine: the renderer built on the [`raystage_pipeline`] framework.
//!
//! - [`Plugin`]s register components (by name, for scene files), integrators and
//!   [`Stage`]s on an [`EngineBuilder`].
//! - Stages run in fixed [`Phase`]s; each declares by type what it needs and writes.
//!   [`Engine::plan`] decides what runs and why the rest is skipped; [`Engine::run`] and
//!   [`Engine::run_until`] execute it.
//! - World stages (Extract, Accelerate, Output) are plain functions over the hecs `World` and
//!   typed [`Resources`]; tile stages (Generate, Cast, Shade, Resolve) run per image tile, in
//!   parallel, on the tile's typed buffers ([`Tile::buffers`]).
//! - Scenes load from RON ([`scene_file`]) into a `World` plus [`RenderSettings`].

mod app;
pub mod dump;
pub mod engine;
pub mod error;
pub mod error_estimate;
pub mod film;
pub mod frame;
pub mod geometry;
pub mod integrator;
pub mod output;
mod pages;
pub mod phase;
pub mod scene_file;
pub mod stage;
pub mod stages;
pub mod stats;
pub mod tables;

pub use app::{
    EngineBuilder, Need, PlanInput, RegisterComponents, Render, Stage, StageExt, StageExtra,
};
pub use engine::{Engine, RunReport, SceneSource};
pub use error::{EngineError, SceneError, StageError};
pub use error_estimate::{ErrorEstimate, PixelStats, ProgressiveOptions};
pub use film::Film;
pub use frame::{
    CameraRays, CaptureBuffers, FrameCapture, FrameContext, Kept, Modes, PixelColors, PrimaryHits,
    SampleRadiance, Tile,
};
pub use geometry::{SceneGeometry, SceneHit, TableCull, TopLevelSummary};
pub use integrator::{Integrator, integrator_is};
pub use pages::{PixelBuf, ZeroBits};
pub use phase::Phase;
pub use raystage_core::RenderSettings;
pub use raystage_pipeline::{
    Buffer, BuildError, ComponentRegistry, Plan, PlanEntry, Plugin, Resource, Resources, Slot, Tag,
    With,
};
pub use stage::{BOUNDED_SHAPE, RowSink, StageContext, StreamFn, TEXTURE_LOOKUP};
pub use stats::Counters;
pub use tables::SceneTables;
