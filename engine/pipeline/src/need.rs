//! A stage's preconditions, and what the planner looks at to decide them.

use std::fmt;
use std::sync::Arc;

use hecs::World;

use crate::{App, ComponentRegistry, Registries, Slot, Tag};

/// What the planner can look at: the scene before anything ran.
pub struct PlanInput<'a, A: App> {
    /// The scene.
    pub world: &'a World,
    /// The application's settings.
    pub settings: &'a A::Settings,
    /// Registered components (tag counts, scene-file names).
    pub components: &'a ComponentRegistry,
    /// The application's other registries (integrators...).
    pub registries: &'a Registries,
    /// Do the work even where it changes nothing: tag and condition needs that only decide
    /// whether work is worth doing count as met.
    pub force_all: bool,
}

/// A run condition: `Ok(why it runs)` or `Err(why it is skipped)`.
pub type Check<A> = Arc<dyn Fn(&PlanInput<'_, A>) -> Result<String, String> + Send + Sync>;

/// A precondition of a stage. When one is not met the stage is skipped and the plan says why.
pub enum Need<A: App> {
    /// A resource or buffer that an earlier running stage writes (or the application
    /// provides); for a component, at least one entity with it.
    Slot(Slot),
    /// At least one of these.
    AnySlot(Vec<Slot>),
    /// At least `min` entities with components carrying `tag`.
    Tagged {
        /// The tag.
        tag: Tag,
        /// Fewest entities for which the stage is worth running.
        min: usize,
        /// Why fewer are not worth it (shown when skipped).
        why: &'static str,
    },
    /// A condition on settings and scene.
    Condition {
        /// Short description for listings of stages.
        what: &'static str,
        /// The test.
        check: Check<A>,
    },
}

impl<A: App> Clone for Need<A> {
    fn clone(&self) -> Self {
        match self {
            Need::Slot(s) => Need::Slot(*s),
            Need::AnySlot(s) => Need::AnySlot(s.clone()),
            Need::Tagged { tag, min, why } => Need::Tagged {
                tag: *tag,
                min: *min,
                why,
            },
            Need::Condition { what, check } => Need::Condition {
                what,
                check: Arc::clone(check),
            },
        }
    }
}

impl<A: App> fmt::Display for Need<A> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Need::Slot(s) => write!(f, "{s}"),
            Need::AnySlot(s) => {
                let names: Vec<String> = s.iter().map(ToString::to_string).collect();
                write!(f, "one of {}", names.join(" | "))
            }
            Need::Tagged { tag, min, .. } => write!(f, "at least {min} entities tagged {tag}"),
            Need::Condition { what, .. } => f.write_str(what),
        }
    }
}
