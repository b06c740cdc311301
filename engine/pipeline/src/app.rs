//! What an application tells the framework: its phases, settings and stage functions.

use std::fmt::{Debug, Display};

use crate::{Assembly, Slot};

/// The fixed order of an application's phases.
pub trait PhaseOrder: Copy + Ord + Debug + Display + Send + Sync + 'static {
    /// Every phase, in run order.
    const ALL: &'static [Self];
    /// Lower-case name (`"extract"`).
    fn name(self) -> &'static str;
}

/// An application built on the framework (the renderer is one). Each associated type is
/// what the framework carries without looking inside.
pub trait App: Sized + 'static {
    /// The phases stages run in.
    type Phase: PhaseOrder;
    /// What run conditions look at besides the World (render settings).
    type Settings: 'static;
    /// How a stage runs (for example a function over the World, or one per work item).
    type Run: Clone + Send + Sync;
    /// Application-specific per-stage extras (dumps, streamed forms); `Default` is none.
    type Extra: Clone + Default + Send + Sync;
    /// What [`crate::Builder::try_build`] returns.
    type Engine;

    /// Makes the engine from the registered parts.
    fn assemble(parts: Assembly<Self>) -> Self::Engine;

    /// Resources and buffers the application provides before any stage runs: needs on them
    /// are met in every plan.
    #[must_use]
    fn provided() -> Vec<Slot> {
        Vec::new()
    }

    /// Checks a stage at registration (for example that its run kind fits its phase);
    /// `Err` says what is wrong.
    fn check_stage(_stage: &crate::Stage<Self>) -> Result<(), String> {
        Ok(())
    }
}
