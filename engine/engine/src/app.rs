//! The renderer as an application of the pipeline framework: its phases, its two kinds of
//! stage function, its per-stage extras, and the names plugins use.

use raystage_core::{RenderSettings, Validate};
use raystage_pipeline::{App, Assembly, Slot};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::stage::StageFn;
use crate::{Engine, Phase};

/// The renderer: the [`App`] every raystage plugin builds on (`impl Plugin<Render> for ...`).
pub struct Render;

/// What the renderer carries per stage beyond the framework's declarations.
#[derive(Clone, Copy, Default)]
pub struct StageExtra {
    /// Writes what the stage produced for a person to look at (`raystage stage --dump`).
    pub dump: Option<crate::dump::DumpFn>,
    /// The stage's streamed form, for output stages that read the film.
    pub stream: Option<crate::stage::StreamFn>,
}

impl App for Render {
    type Phase = Phase;
    type Settings = RenderSettings;
    type Run = StageFn;
    type Extra = StageExtra;
    type Engine = Engine;

    fn assemble(parts: Assembly<Self>) -> Engine {
        Engine::from_parts(parts)
    }

    fn provided() -> Vec<Slot> {
        vec![
            Slot::of::<crate::SceneSource>(),
            Slot::of::<crate::film::ImageSize>(),
        ]
    }

    fn check_stage(stage: &Stage) -> Result<(), String> {
        match (stage.run, stage.phase.is_tile()) {
            (StageFn::World(_), true) => Err(format!(
                "a world stage in tile phase {}: use Stage::tile",
                stage.phase
            )),
            (StageFn::Tile(_), false) => Err(format!(
                "a tile stage in world phase {}: use Stage::world",
                stage.phase
            )),
            _ if stage.extra.stream.is_some() && stage.phase != Phase::Output => {
                Err("only output stages stream".into())
            }
            _ => Ok(()),
        }
    }
}

/// A renderer stage.
pub type Stage = raystage_pipeline::Stage<Render>;
/// A renderer stage's precondition.
pub type Need = raystage_pipeline::Need<Render>;
/// What the renderer's planner looks at.
pub type PlanInput<'a> = raystage_pipeline::PlanInput<'a, Render>;
/// Collects plugins' components and stages: `EngineBuilder::new().add_plugin(...).build()`.
pub type EngineBuilder = raystage_pipeline::Builder<Render>;

/// The renderer's shorthands on stages: world and tile stages, dumps, streamed forms.
pub trait StageExt: Sized {
    /// A world stage: runs once per frame, over the World.
    fn world(name: &'static str, phase: Phase, run: crate::stage::WorldFn) -> Self;
    /// A tile stage: runs once per image tile, on many tiles in parallel.
    fn tile(name: &'static str, phase: Phase, run: crate::stage::TileFn) -> Self;
    /// Sets the function that writes the stage's dump.
    #[must_use]
    fn dump(self, f: crate::dump::DumpFn) -> Self;
    /// Sets the stage's streamed form: its [`crate::RowSink`] takes the film's rows while
    /// the tiles render (an output stage that reads the film: `quantize`).
    #[must_use]
    fn streams(self, f: crate::stage::StreamFn) -> Self;
}

impl StageExt for Stage {
    fn world(name: &'static str, phase: Phase, run: crate::stage::WorldFn) -> Self {
        Stage::new(name, phase, StageFn::World(run))
    }

    fn tile(name: &'static str, phase: Phase, run: crate::stage::TileFn) -> Self {
        Stage::new(name, phase, StageFn::Tile(run))
    }

    fn dump(mut self, f: crate::dump::DumpFn) -> Self {
        self.extra.dump = Some(f);
        self
    }

    fn streams(mut self, f: crate::stage::StreamFn) -> Self {
        self.extra.stream = Some(f);
        self
    }
}

fn deserialize_as<T>(
    de: &mut dyn erased_serde::Deserializer<'_>,
) -> Result<raystage_pipeline::Insert, raystage_pipeline::ComponentError>
where
    T: DeserializeOwned + Validate + Send + Sync + 'static,
{
    use raystage_pipeline::ComponentError;
    let value: T = erased_serde::deserialize(de).map_err(ComponentError::Parse)?;
    value.validate().map_err(|e| ComponentError::Invalid {
        field: e.field,
        message: e.message,
    })?;
    Ok(Box::new(move |b: &mut hecs::EntityBuilder| {
        b.add(value);
    }))
}

/// Registering components that scene files name: values are validated as they load.
pub trait RegisterComponents {
    /// Registers component `T` under its scene-file `name`.
    fn register_component<T>(&mut self, name: &'static str) -> &mut Self
    where
        T: Serialize + DeserializeOwned + Validate + Send + Sync + 'static;

    /// Registers component `T` with tags stages can count by ([`crate::BOUNDED_SHAPE`]...).
    fn register_tagged_component<T>(
        &mut self,
        name: &'static str,
        tags: &'static [raystage_pipeline::Tag],
    ) -> &mut Self
    where
        T: Serialize + DeserializeOwned + Validate + Send + Sync + 'static;
}

impl RegisterComponents for EngineBuilder {
    fn register_component<T>(&mut self, name: &'static str) -> &mut Self
    where
        T: Serialize + DeserializeOwned + Validate + Send + Sync + 'static,
    {
        self.register_component_with::<T>(name, &[], deserialize_as::<T>)
    }

    fn register_tagged_component<T>(
        &mut self,
        name: &'static str,
        tags: &'static [raystage_pipeline::Tag],
    ) -> &mut Self
    where
        T: Serialize + DeserializeOwned + Validate + Send + Sync + 'static,
    {
        self.register_component_with::<T>(name, tags, deserialize_as::<T>)
    }
}

// The engine's resource types whose files belong to other concepts (geometry, output,
// statistics): declared here so the list of what flows between stages is in one place.
impl raystage_pipeline::Resource for crate::SceneTables {}
impl raystage_pipeline::Resource for crate::SceneGeometry {}
impl raystage_pipeline::Resource for crate::TopLevelSummary {}
impl raystage_pipeline::Resource for crate::Film {}
impl raystage_pipeline::Resource for crate::film::ImageSize {}
impl raystage_pipeline::Resource for crate::SceneSource {}
impl raystage_pipeline::Resource for crate::output::Quantized {}
impl raystage_pipeline::Resource for crate::PixelStats {}
impl raystage_pipeline::Resource for crate::FrameCapture {}
impl raystage_pipeline::Resource for crate::Counters {}
