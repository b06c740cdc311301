//! Stages: named units of pipeline work with declared needs.

use hecs::World;
use raystage_core::RenderSettings;

use crate::{FrameContext, Phase, Resources, StageError, Tile};

/// What a world stage sees.
pub struct StageContext<'a> {
    /// The scene.
    pub world: &'a World,
    /// Render settings.
    pub settings: &'a RenderSettings,
    /// Everything earlier stages wrote.
    pub resources: &'a mut Resources,
    /// [`crate::frame::Modes::force_all`]: do the work even where it changes nothing.
    pub force_all: bool,
    /// [`crate::frame::Modes::sync_output`]: flush output files to the disk.
    pub sync_output: bool,
}

/// A world stage: runs once per frame.
pub type WorldFn = fn(&mut StageContext<'_>) -> Result<(), StageError>;

/// The streamed form of an output stage that reads the film ([`Stage::streams`]): it takes
/// the film's rows top to bottom while the tiles still render, and then writes what the
/// stage's own run would have written. The engine uses it in place of the run when the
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
pub const BOUNDED_SHAPE: &str = "bounded-shape";

/// Tag of texture components evaluated per hit (not folded into a constant colour).
pub const TEXTURE_LOOKUP: &str = "texture-lookup";

/// What the planner can look at: the scene before anything ran.
pub struct PlanInput<'a> {
    /// The scene.
    pub world: &'a World,
    /// Render settings.
    pub settings: &'a RenderSettings,
    /// Registered components (for tag counts).
    pub registry: &'a crate::ComponentRegistry,
    /// [`crate::frame::Modes::force_all`]: tag and condition needs count as met where they
    /// only decide whether work is worth doing.
    pub force_all: bool,
}

/// A precondition of a stage. When one is not met the stage is skipped and the plan says why.
#[derive(Clone, Copy)]
pub enum Need {
    /// At least one entity has the component (hecs archetypes answer this without borrowing).
    Entities {
        /// Component name as in scene files.
        component: &'static str,
        /// Counts matching entities.
        count: fn(&World) -> usize,
    },
    /// A resource that an earlier, running stage declares it writes.
    Resource(&'static str),
    /// At least one of these resources.
    AnyResource(&'static [&'static str]),
    /// At least `min` entities with components carrying `tag`.
    Tagged {
        /// The tag.
        tag: &'static str,
        /// Fewest entities for which the stage is worth running.
        min: usize,
        /// Why fewer are not worth it (shown when skipped).
        why: &'static str,
    },
    /// A condition on settings and scene: `Ok(why it runs)` or `Err(why it is skipped)`.
    Condition {
        /// Short description for `raystage stages`.
        what: &'static str,
        /// The test.
        check: fn(&PlanInput<'_>) -> Result<String, String>,
    },
}

fn count_with<T: hecs::Component>(world: &World) -> usize {
    world
        .archetypes()
        .filter(|a| a.has::<T>())
        .map(|a| a.len() as usize)
        .sum()
}

impl Need {
    /// Needs at least one entity with component `T`, named `component` in scene files.
    #[must_use]
    pub fn entities<T: hecs::Component>(component: &'static str) -> Self {
        Need::Entities {
            component,
            count: count_with::<T>,
        }
    }

    /// A one-line description for `raystage stages`.
    #[must_use]
    pub fn describe(&self) -> String {
        match self {
            Need::Entities { component, .. } => format!("entities with {component}"),
            Need::Resource(r) => format!("resource {r}"),
            Need::AnyResource(rs) => format!("one of {}", rs.join(" | ")),
            Need::Tagged { tag, min, .. } => format!("at least {min} entities tagged {tag}"),
            Need::Condition { what, .. } => (*what).to_string(),
        }
    }
}

/// A named unit of pipeline work.
#[derive(Clone)]
pub struct Stage {
    /// Unique name (`cast`, `gather-spheres`).
    pub name: &'static str,
    /// Phase it runs in.
    pub phase: Phase,
    /// Plugin that registered it (set on registration).
    pub plugin: &'static str,
    /// One-line description.
    pub about: &'static str,
    /// Preconditions.
    pub needs: Vec<Need>,
    /// Names of what it produces, for later stages' [`Need::Resource`].
    pub writes: Vec<&'static str>,
    /// The work.
    pub run: StageFn,
    /// Lists the work inside the stage that this scene switches on or off.
    pub details: Option<fn(&PlanInput<'_>) -> Vec<String>>,
    /// Writes what the stage produced for a person to look at (`raystage stage --dump`).
    pub dump: Option<crate::dump::DumpFn>,
    /// The stage's streamed form ([`RowSink`]), for output stages that read the film.
    pub stream: Option<StreamFn>,
}

impl Stage {
    /// A world stage.
    #[must_use]
    pub fn world(name: &'static str, phase: Phase, run: WorldFn) -> Self {
        debug_assert!(
            !phase.is_tile(),
            "world stage `{name}` in tile phase {phase}"
        );
        Self::new(name, phase, StageFn::World(run))
    }

    /// A tile stage.
    #[must_use]
    pub fn tile(name: &'static str, phase: Phase, run: TileFn) -> Self {
        debug_assert!(
            phase.is_tile(),
            "tile stage `{name}` in world phase {phase}"
        );
        Self::new(name, phase, StageFn::Tile(run))
    }

    fn new(name: &'static str, phase: Phase, run: StageFn) -> Self {
        Self {
            name,
            phase,
            plugin: "",
            about: "",
            needs: Vec::new(),
            writes: Vec::new(),
            run,
            details: None,
            dump: None,
            stream: None,
        }
    }

    /// Adds a need.
    #[must_use]
    pub fn needs(mut self, need: Need) -> Self {
        self.needs.push(need);
        self
    }

    /// Declares what it writes.
    #[must_use]
    pub fn writes(mut self, names: &[&'static str]) -> Self {
        self.writes.extend_from_slice(names);
        self
    }

    /// Sets the function that lists the work inside the stage for a scene.
    #[must_use]
    pub fn details(mut self, f: fn(&PlanInput<'_>) -> Vec<String>) -> Self {
        self.details = Some(f);
        self
    }

    /// Sets the function that writes the stage's dump.
    #[must_use]
    pub fn dump(mut self, f: crate::dump::DumpFn) -> Self {
        self.dump = Some(f);
        self
    }

    /// Sets the stage's streamed form: its [`RowSink`] takes the film's rows while the tiles
    /// render (an output stage that reads the film: `quantize`).
    #[must_use]
    pub fn streams(mut self, f: StreamFn) -> Self {
        debug_assert!(self.phase == Phase::Output, "only output stages stream");
        self.stream = Some(f);
        self
    }

    /// Sets the description.
    #[must_use]
    pub fn about(mut self, about: &'static str) -> Self {
        self.about = about;
        self
    }
}
