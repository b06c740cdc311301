//! The raystage engine: a library, not a framework.
//!
//! - [`Plugin`]s register components (by name, for scene files) and [`Stage`]s.
//! - Stages run in fixed [`Phase`]s; each declares its [`Need`]s. [`Engine::plan`] decides what
//!   runs and why the rest is skipped; [`Engine::run`] and [`Engine::run_until`] execute it.
//! - World stages (Extract, Accelerate, Output) are plain functions over the hecs `World` and
//!   typed [`Resources`]; tile stages (Generate, Cast, Shade, Resolve) run per image tile, in
//!   parallel, on tile-local buffers.
//! - Scenes load from RON ([`scene_file`]) into a `World` plus [`RenderSettings`].

pub mod dump;
pub mod engine;
pub mod error;
pub mod error_estimate;
pub mod film;
pub mod frame;
pub mod geometry;
pub mod output;
mod pages;
pub mod phase;
pub mod plan;
pub mod plugin;
pub mod registry;
pub mod resources;
pub mod scene_file;
pub mod stage;
pub mod stages;
pub mod stats;
pub mod tables;

pub use engine::{Engine, EngineBuilder, RunReport, SceneSource};
pub use error::{EngineError, SceneError, StageError};
pub use error_estimate::{ErrorEstimate, PixelStats, ProgressiveOptions};
pub use film::Film;
pub use frame::{CaptureBuffers, FrameCapture, FrameContext, Kept, Modes, Tile};
pub use geometry::{SceneGeometry, SceneHit, TableCull, TopLevelSummary};
pub use pages::{PixelBuf, ZeroBits};
pub use phase::Phase;
pub use plan::{Plan, PlanEntry};
pub use plugin::Plugin;
pub use raystage_core::RenderSettings;
pub use registry::ComponentRegistry;
pub use resources::Resources;
pub use stage::{BOUNDED_SHAPE, Need, RowSink, Stage, StageContext, StreamFn, TEXTURE_LOOKUP};
pub use stats::Counters;
pub use tables::{Material, SceneTables};
