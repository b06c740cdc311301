//! Stages: named units of pipeline work with typed declarations.

use std::sync::Arc;

use crate::need::Check;
use crate::{App, Declare, Need, PlanInput, Slot, StageAccess, Tag};

/// Lists the work inside a stage that a scene switches on or off.
pub type DetailsFn<A> = fn(&PlanInput<'_, A>) -> Vec<String>;

/// A named unit of pipeline work. Its declarations say what it needs (it is skipped
/// otherwise), what it may read besides, and what it writes; [`crate::Plan::decide`] derives
/// the plan from them and the stage's resource view enforces them.
///
/// ```
/// # use raystage_pipeline::*;
/// # struct Demo;
/// # #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)] enum P { One }
/// # impl std::fmt::Display for P { fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result { f.write_str("one") } }
/// # impl PhaseOrder for P { const ALL: &'static [P] = &[P::One]; fn name(self) -> &'static str { "one" } }
/// # impl App for Demo { type Phase = P; type Settings = (); type Run = fn(); type Extra = (); type Engine = Assembly<Demo>;
/// #   fn assemble(p: Assembly<Demo>) -> Assembly<Demo> { p } }
/// struct Tables;
/// impl Resource for Tables {}
/// struct Geometry;
/// impl Resource for Geometry {}
/// fn link() {}
/// let stage: Stage<Demo> = Stage::new("link", P::One, link as fn())
///     .about("geometry from the tables")
///     .needs::<Tables>()
///     .writes::<Geometry>();
/// assert_eq!(stage.writes[0], Slot::of::<Geometry>());
/// ```
pub struct Stage<A: App> {
    /// Unique name (`cast`, `gather-spheres`), for people and the command line.
    pub name: &'static str,
    /// Phase it runs in.
    pub phase: A::Phase,
    /// Plugin that registered it (set on registration).
    pub plugin: &'static str,
    /// One-line description.
    pub about: &'static str,
    /// Preconditions, in the order they are checked.
    pub needs: Vec<Need<A>>,
    /// Resources it may read that need not be there.
    pub reads: Vec<Slot>,
    /// What it produces (or changes), for later stages' needs.
    pub writes: Vec<Slot>,
    /// The work.
    pub run: A::Run,
    /// Lists the work inside the stage that this scene switches on or off.
    pub details: Option<DetailsFn<A>>,
    /// The application's own per-stage extras.
    pub extra: A::Extra,
}

impl<A: App> Clone for Stage<A> {
    fn clone(&self) -> Self {
        Self {
            name: self.name,
            phase: self.phase,
            plugin: self.plugin,
            about: self.about,
            needs: self.needs.clone(),
            reads: self.reads.clone(),
            writes: self.writes.clone(),
            run: self.run.clone(),
            details: self.details,
            extra: self.extra.clone(),
        }
    }
}

impl<A: App> Stage<A> {
    /// A stage named `name` in `phase` that runs `run`.
    #[must_use]
    pub fn new(name: &'static str, phase: A::Phase, run: A::Run) -> Self {
        Self {
            name,
            phase,
            plugin: "",
            about: "",
            needs: Vec::new(),
            reads: Vec::new(),
            writes: Vec::new(),
            run,
            details: None,
            extra: A::Extra::default(),
        }
    }

    /// Sets the description.
    #[must_use]
    pub fn about(mut self, about: &'static str) -> Self {
        self.about = about;
        self
    }

    /// Needs `T`: a resource or buffer an earlier running stage writes, or entities with a
    /// component (`With<C>`).
    #[must_use]
    pub fn needs<T: Declare>(mut self) -> Self {
        self.needs.push(Need::Slot(Slot::of::<T>()));
        self
    }

    /// Adds a precondition made elsewhere (a plugin's shared run condition, such as
    /// "the scene chose this integrator").
    #[must_use]
    pub fn requires(mut self, need: Need<A>) -> Self {
        self.needs.push(need);
        self
    }

    /// Needs at least one of `slots`.
    #[must_use]
    pub fn needs_any(mut self, slots: &[Slot]) -> Self {
        self.needs.push(Need::AnySlot(slots.to_vec()));
        self
    }

    /// Needs at least `min` entities whose components carry `tag`; `why` says why fewer
    /// are not worth the work.
    #[must_use]
    pub fn needs_tagged(mut self, tag: Tag, min: usize, why: &'static str) -> Self {
        self.needs.push(Need::Tagged { tag, min, why });
        self
    }

    /// Runs only if `check` says so (`Ok(why)`, or `Err(why not)`); `what` describes it.
    #[must_use]
    pub fn run_if(
        mut self,
        what: &'static str,
        check: impl Fn(&PlanInput<'_, A>) -> Result<String, String> + Send + Sync + 'static,
    ) -> Self {
        let check: Check<A> = Arc::new(check);
        self.needs.push(Need::Condition { what, check });
        self
    }

    /// May read `T` when it is there (no precondition).
    #[must_use]
    pub fn reads<T: Declare>(mut self) -> Self {
        self.reads.push(Slot::of::<T>());
        self
    }

    /// Writes (or changes) `T`.
    #[must_use]
    pub fn writes<T: Declare>(mut self) -> Self {
        self.writes.push(Slot::of::<T>());
        self
    }

    /// Sets the function that lists the work inside the stage for a scene.
    #[must_use]
    pub fn details(mut self, f: DetailsFn<A>) -> Self {
        self.details = Some(f);
        self
    }

    /// Every slot the stage names in a need (for listings and access).
    pub fn needed_slots(&self) -> impl Iterator<Item = &Slot> {
        self.needs.iter().flat_map(|n| match n {
            Need::Slot(s) => std::slice::from_ref(s),
            Need::AnySlot(s) => &s[..],
            _ => &[],
        })
    }

    /// What the stage may touch in the resources.
    #[must_use]
    pub fn access(&self) -> StageAccess {
        StageAccess::new(
            self.name,
            self.needed_slots().chain(&self.reads),
            &self.writes,
        )
    }
}
