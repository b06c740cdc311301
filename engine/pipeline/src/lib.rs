//! raystage-pipeline: a small staged-pipeline framework over a hecs `World`. It knows
//! nothing about rays; an [`App`] (the renderer) fills in what a stage runs and in which
//! phases.
//!
//! - [`Plugin`]s register components (by name, for scene files), named entries of any kind
//!   ([`Registry`]) and [`Stage`]s on a [`Builder`].
//! - A stage declares what it needs and writes by type: resources ([`Resource`]),
//!   components ([`With`]) and per-work-item buffers ([`Buffer`]); [`Plan::decide`] derives
//!   from those declarations what runs and why the rest is skipped.
//! - A running stage reaches [`Resources`] only through a view checked against its
//!   declarations ([`StageAccess`]): reading an undeclared resource is a plugin bug that
//!   panics with the stage's and the type's names.
//!
//! A reader learns it in one sitting: `slot.rs` (what can be declared), `stage.rs` and
//! `need.rs` (a stage and its preconditions), `plan.rs` (the verdicts), `resources.rs`
//! (typed values and checked views), `buffers.rs` (per-item buffers), `registry.rs` (names),
//! `builder.rs` (plugins and assembly).

mod app;
mod buffers;
mod builder;
mod need;
mod plan;
mod registry;
mod resources;
mod slot;
mod stage;

pub use app::{App, PhaseOrder};
pub use buffers::{Buffers, ItemBuffer};
pub use builder::{Assembly, BuildError, Builder, Plugin};
pub use need::{Need, PlanInput};
pub use plan::{Plan, PlanEntry};
pub use registry::{
    ComponentEntry, ComponentError, ComponentRegistry, Entry, Insert, Registries, Registry,
};
pub use resources::{Resources, SharedResources, StageAccess, StageResources};
pub use slot::{Buffer, Declare, Resource, Slot, SlotKind, Tag, With};
pub use stage::{DetailsFn, Stage};
