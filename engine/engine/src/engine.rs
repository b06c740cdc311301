//! Building an engine from plugins, and running its plan.

mod settings_check;
mod tile_loop;

use settings_check::check_settings;
pub use settings_check::{MAX_PIXELS, validate_settings};
use tile_loop::FilmSource;

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use hecs::World;
use raystage_core::RenderSettings;
use serde::Serialize;

use raystage_pipeline::{Assembly, Registries, StageAccess, StageResources};

use crate::stage::{StageFn, TileFn};
use crate::{
    ComponentRegistry, Counters, EngineError, Film, Phase, Plan, PlanInput, Render, Resources,
    SceneError, Stage, StageContext,
};

/// Progress callback: `(tiles done, tiles total)`.
pub type Progress = Arc<dyn Fn(u64, u64) + Send + Sync>;

/// Time spent in one stage.
#[derive(Clone, Debug, Serialize)]
pub struct StageTime {
    /// Stage name.
    pub stage: &'static str,
    /// Phase name.
    pub phase: &'static str,
    /// Seconds; for tile stages, summed over all threads.
    pub seconds: f64,
}

/// What a run did.
#[derive(Clone, Debug, Serialize)]
pub struct RunReport {
    /// The plan it executed.
    pub plan: Plan,
    /// Per-stage times, in run order.
    pub stage_times: Vec<StageTime>,
    /// Wall time of the whole run.
    pub wall_seconds: f64,
    /// Work counters.
    pub counters: Counters,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Samples per pixel.
    pub samples_per_pixel: u32,
    /// Name of the last stage run (`run_until`), or `None` for a full run.
    pub stopped_after: Option<&'static str>,
    /// The render's estimate of its own error (`None` below two samples per pixel or when
    /// shading did not run).
    pub error: Option<crate::error_estimate::ErrorEstimate>,
    /// Passes of a progressive run ([`Engine::run_progressive`]); `None` for a plain run.
    pub progressive: Option<crate::error_estimate::ProgressiveSummary>,
}

/// A configured engine with a scene.
pub struct Engine {
    registry: Arc<ComponentRegistry>,
    registries: Arc<Registries>,
    stages: Arc<[Stage]>,
    accesses: Arc<[StageAccess]>,
    plugins: Vec<&'static str>,
    world: World,
    settings: RenderSettings,
    resources: Resources,
    progress: Option<Progress>,
    source: SceneSource,
    modes: crate::frame::Modes,
}

/// Where the scene came from: stages resolve relative paths (textures, meshes) against `dir`.
/// Always present in [`Resources`] during a run.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SceneSource {
    /// The scene file, if it came from one.
    pub path: Option<std::path::PathBuf>,
    /// Directory that relative paths in the scene are resolved against (then the working
    /// directory).
    pub dir: std::path::PathBuf,
}

impl SceneSource {
    /// Resolves `name` against the scene's directory, then the working directory; `Err` lists
    /// every place tried.
    pub fn resolve(&self, name: &str) -> Result<std::path::PathBuf, Vec<std::path::PathBuf>> {
        let p = Path::new(name);
        if p.is_absolute() {
            return if p.is_file() {
                Ok(p.to_path_buf())
            } else {
                Err(vec![p.to_path_buf()])
            };
        }
        let tried = vec![self.dir.join(p), p.to_path_buf()];
        tried.iter().find(|c| c.is_file()).cloned().ok_or(tried)
    }
}

impl Engine {
    /// The engine of the registered parts, with an empty world and default settings.
    pub(crate) fn from_parts(parts: Assembly<Render>) -> Self {
        let accesses = parts.stages.iter().map(Stage::access).collect();
        Engine {
            registry: Arc::new(parts.components),
            registries: Arc::new(parts.registries),
            stages: parts.stages.into(),
            accesses,
            plugins: parts.plugins,
            world: World::new(),
            settings: RenderSettings::default(),
            resources: Resources::default(),
            progress: None,
            source: SceneSource::default(),
            modes: crate::frame::Modes::default(),
        }
    }

    /// The other registries (integrators...).
    #[must_use]
    pub fn registries(&self) -> &Registries {
        &self.registries
    }

    /// `Err` unless the scene's integrator is registered (the error lists those that are).
    pub fn check_integrator(&self) -> Result<(), EngineError> {
        let chosen = self.settings.integrator();
        let known = crate::integrator::names(&self.registries);
        if known.contains(&chosen) {
            return Ok(());
        }
        Err(EngineError::Settings(if known.is_empty() {
            format!(
                "integrator `{chosen}` is not registered, and no plugin registers any \
                 (add DefaultPlugins or an integrator plugin)"
            )
        } else {
            format!(
                "integrator `{chosen}` is not registered; registered: {}",
                known.join(", ")
            )
        }))
    }

    /// Component registry (for scene files and dumps).
    #[must_use]
    pub fn registry(&self) -> &ComponentRegistry {
        &self.registry
    }

    /// Stages in run order.
    #[must_use]
    pub fn stages(&self) -> &[Stage] {
        &self.stages
    }

    /// Names of the plugins, in the order they were added.
    #[must_use]
    pub fn plugins(&self) -> &[&'static str] {
        &self.plugins
    }

    /// The scene.
    #[must_use]
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The scene, mutably (build scenes in code).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// Render settings.
    #[must_use]
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// Render settings, mutably.
    pub fn settings_mut(&mut self) -> &mut RenderSettings {
        &mut self.settings
    }

    /// What the last run wrote.
    #[must_use]
    pub fn resources(&self) -> &Resources {
        &self.resources
    }

    /// Debugging and measuring switches for the next runs.
    pub fn set_modes(&mut self, modes: crate::frame::Modes) {
        self.modes = modes;
    }

    /// The current switches.
    #[must_use]
    pub fn modes(&self) -> crate::frame::Modes {
        self.modes
    }

    /// Reports tile progress during runs.
    pub fn set_progress(&mut self, progress: Option<Progress>) {
        self.progress = progress;
    }

    /// Replaces world and settings with a RON scene file's.
    pub fn load_scene_file(&mut self, path: &Path) -> Result<(), SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        self.load_scene_str(&text, path)
    }

    /// Replaces world and settings with those of RON scene text (`path` is for messages).
    pub fn load_scene_str(&mut self, text: &str, path: &Path) -> Result<(), SceneError> {
        let scene = crate::scene_file::load(text, path, &self.registry)?;
        self.world = scene.world;
        self.settings = scene.settings;
        self.resources = Resources::default();
        self.set_source(path);
        Ok(())
    }

    /// Replaces world and settings (scenes built in code or by a converter); `path` is the
    /// file they came from, for resolving relative paths.
    pub fn set_scene(&mut self, world: World, settings: RenderSettings, path: Option<&Path>) {
        self.world = world;
        self.settings = settings;
        self.resources = Resources::default();
        match path {
            Some(p) => self.set_source(p),
            None => self.source = SceneSource::default(),
        }
    }

    fn set_source(&mut self, path: &Path) {
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        self.source = SceneSource {
            path: Some(path.to_path_buf()),
            dir,
        };
    }

    /// Where the current scene came from.
    #[must_use]
    pub fn source(&self) -> &SceneSource {
        &self.source
    }

    /// Decides what runs for the current scene.
    #[must_use]
    pub fn plan(&self) -> Plan {
        Plan::decide(
            &self.stages,
            &PlanInput {
                world: &self.world,
                settings: &self.settings,
                components: &self.registry,
                registries: &self.registries,
                force_all: self.modes.force_all,
            },
        )
    }

    /// Runs the whole plan.
    pub fn run(&mut self) -> Result<RunReport, EngineError> {
        self.execute(None, None)
    }

    /// Runs the whole plan, rendering progressively: world stages once, then passes of
    /// samples (pass `p` takes samples `p * k .. (p + 1) * k` of every pixel) until
    /// `options` says stop, then the output stages on the mean of all passes. The image is a
    /// function of the scene and the number of passes only (not of thread count or timing).
    pub fn run_progressive(
        &mut self,
        options: &crate::error_estimate::ProgressiveOptions,
    ) -> Result<RunReport, EngineError> {
        let pass = options
            .pass_samples
            .unwrap_or_else(|| self.settings.samples_per_pixel());
        let saved = self.settings.samples;
        if pass != self.settings.samples_per_pixel() {
            if self.settings.sample_method != raystage_core::SampleMethod::Random {
                return Err(EngineError::Settings(format!(
                    "{pass} samples per pass needs `sample_method: Random` (the Uniform grid \
                     always takes N x N = {} samples)",
                    self.settings.samples_per_pixel()
                )));
            }
            self.settings.samples = Some(pass);
        }
        let r = self.execute(None, Some(options));
        self.settings.samples = saved;
        r
    }

    /// Runs the plan up to and including `stage`; later stages do not run, and what they would
    /// have written is absent.
    pub fn run_until(&mut self, stage: &str) -> Result<RunReport, EngineError> {
        let plan = self.plan();
        let entry = plan
            .entry(stage)
            .ok_or_else(|| EngineError::UnknownStage(stage.to_string()))?;
        if !entry.run {
            return Err(EngineError::StageSkipped {
                name: stage.to_string(),
                reason: entry.reason.clone(),
            });
        }
        let idx = self
            .stages
            .iter()
            .position(|s| s.name == stage)
            .expect("entry exists");
        self.execute(Some(idx), None)
    }

    fn execute(
        &mut self,
        stop: Option<usize>,
        progressive: Option<&crate::error_estimate::ProgressiveOptions>,
    ) -> Result<RunReport, EngineError> {
        let start = Instant::now();
        check_settings(&self.settings)?;
        // A run that stops early (debugging the stages before shading) needs no integrator;
        // the plan still says why an unknown one's stages are skipped.
        if stop.is_none() {
            self.check_integrator()?;
        }
        self.settings.transfer = self
            .registries
            .get::<crate::integrator::Integrator>()
            .and_then(|r| r.get(self.settings.integrator()))
            .map_or_else(Default::default, |e| e.value.transfer);
        let plan = self.plan();
        let stages = Arc::clone(&self.stages);
        let last = stop.unwrap_or(stages.len().saturating_sub(1));
        let runs = |i: usize| i <= last && plan.entries[i].run;
        self.resources = Resources::default();
        self.resources.insert(self.source.clone());
        self.resources.insert(crate::film::ImageSize(
            self.settings.width,
            self.settings.height,
        ));
        let mut times = Vec::new();
        let mut counters = Counters::default();
        let spp = self.settings.samples_per_pixel();
        let mut error = None;
        let mut summary = None;

        let first_tile = stages
            .iter()
            .position(|s| s.phase.is_tile())
            .unwrap_or(stages.len());
        let first_output = stages
            .iter()
            .position(|s| s.phase == Phase::Output)
            .unwrap_or(stages.len());

        for i in 0..first_tile {
            if runs(i) {
                times.push(self.run_world_stage(i)?);
            }
        }

        let mut streamed_done: Option<(usize, Duration)> = None;
        let tile_stages: Vec<(usize, TileFn)> = (first_tile..first_output)
            .filter(|&i| runs(i))
            .filter_map(|i| match stages[i].run {
                StageFn::Tile(f) => Some((i, f)),
                StageFn::World(_) => None,
            })
            .collect();
        if !tile_stages.is_empty() {
            let film_from = if self.tiles_write::<crate::PixelColors>(&tile_stages) {
                Some(FilmSource::Pixels)
            } else if self.tiles_write::<crate::SampleRadiance>(&tile_stages) && spp == 1 {
                Some(FilmSource::Samples)
            } else {
                None
            };
            // The first stage after the tiles, streamed while they render where it can be.
            let mut streamed: Option<(usize, Box<dyn crate::RowSink>)> = (first_output
                ..stages.len())
                .find(|&i| runs(i))
                .filter(|_| progressive.is_none() && film_from.is_some())
                .and_then(|i| Some((i, stages[i].extra.stream?(&self.settings))));
            let sink = streamed
                .as_mut()
                .map(|(_, s)| &mut **s as &mut dyn crate::RowSink);
            let (film, tile_times, c, stats, passes, streamed_time) =
                self.run_passes(&tile_stages, film_from, progressive, start, sink);
            for (k, (i, _)) in tile_stages.iter().enumerate() {
                times.push(StageTime {
                    stage: stages[*i].name,
                    phase: stages[*i].phase.name(),
                    seconds: tile_times[k].as_secs_f64(),
                });
            }
            counters = c;
            if let Some((i, sink)) = streamed.take() {
                let t = Instant::now();
                sink.finish(&mut self.resources)
                    .map_err(|cause| EngineError::Stage {
                        stage: stages[i].name,
                        cause,
                    })?;
                streamed_done = Some((i, streamed_time + t.elapsed()));
            }
            if let Some(film) = film {
                self.resources.insert(film);
            }
            if let Some(stats) = stats {
                error = stats.estimate();
                self.resources.insert(stats);
            }
            summary = passes;
        }

        for i in first_output..stages.len() {
            match streamed_done {
                Some((s, seconds)) if s == i => times.push(StageTime {
                    stage: stages[i].name,
                    phase: stages[i].phase.name(),
                    seconds: seconds.as_secs_f64(),
                }),
                _ if runs(i) => times.push(self.run_world_stage(i)?),
                _ => {}
            }
        }
        self.resources.insert(counters);
        Ok(RunReport {
            plan,
            stage_times: times,
            wall_seconds: start.elapsed().as_secs_f64(),
            counters,
            width: self.settings.width,
            height: self.settings.height,
            samples_per_pixel: summary
                .as_ref()
                .and_then(|s| s.passes.last())
                .map_or(spp, |p| p.samples_per_pixel),
            stopped_after: stop.map(|i| stages[i].name),
            error,
            progressive: summary,
        })
    }

    /// The tile stages, once (`progressive` is `None`) or in passes; returns the film, stage
    /// times and counters summed over passes, the per-pixel statistics and the passes.
    #[allow(clippy::type_complexity)]
    fn run_passes(
        &mut self,
        tile_stages: &[(usize, TileFn)],
        film_from: Option<FilmSource>,
        progressive: Option<&crate::error_estimate::ProgressiveOptions>,
        start: Instant,
        mut sink: Option<&mut dyn crate::RowSink>,
    ) -> (
        Option<Film>,
        Vec<Duration>,
        Counters,
        Option<crate::error_estimate::PixelStats>,
        Option<crate::error_estimate::ProgressiveSummary>,
        Duration,
    ) {
        use crate::error_estimate::{PassRecord, PixelStats, ProgressiveSummary, StopReason};
        debug_assert!(sink.is_none() || progressive.is_none(), "one pass streams");
        let mut streamed = Duration::ZERO;
        let spp = self.settings.samples_per_pixel();
        let kind = self.settings.sampler;
        let max_total = match kind {
            raystage_core::SamplerKind::Sobol => raystage_core::sampler::MAX_SOBOL_SAMPLES,
            _ => u32::MAX,
        };
        let mut times = vec![Duration::ZERO; tile_stages.len()];
        let mut counters = Counters::default();
        let mut stats: Option<PixelStats> = None;
        let mut records = Vec::new();
        let mut last_film;
        let mut stop = StopReason::SinglePass;
        let mut pass = 0u32;
        loop {
            let first = pass.saturating_mul(spp);
            let set = raystage_core::SampleSet {
                kind,
                seed: self.settings.seed,
                first,
                count: spp,
                randomisation: self.settings.randomisation,
            };
            let pass_start = Instant::now();
            let estimate = progressive.is_some() || !self.modes.no_error_estimate;
            let (film, t, c, capture, pass_stats, in_sink) =
                self.run_tiles(tile_stages, set, film_from, estimate, sink.take());
            streamed += in_sink;
            pass += 1;
            for (a, b) in times.iter_mut().zip(t) {
                *a += b;
            }
            counters.add(&c);
            if let Some(capture) = capture {
                self.resources.insert(capture);
            }
            match (&mut stats, pass_stats) {
                (Some(s), Some(p)) => s.merge(&p),
                (s @ None, p) => *s = p,
                (Some(_), None) => {}
            }
            last_film = film;
            let Some(o) = progressive else { break };
            let est = stats.as_ref().and_then(PixelStats::estimate);
            let elapsed = start.elapsed().as_secs_f64();
            records.push(PassRecord {
                samples_per_pixel: pass.saturating_mul(spp),
                seconds: elapsed,
                error_rms: est.map(|e| e.rms),
            });
            let pass_seconds = pass_start.elapsed().as_secs_f64();
            if let (Some(t), Some(e)) = (o.target_error, est)
                && e.rms <= t
            {
                stop = StopReason::TargetError;
                break;
            }
            if let Some(b) = o.time_budget
                && elapsed + pass_seconds > b
            {
                stop = StopReason::TimeBudget;
                break;
            }
            if pass >= o.max_passes || u64::from(pass + 1) * u64::from(spp) > u64::from(max_total) {
                stop = StopReason::MaxPasses;
                break;
            }
        }
        let film = if pass > 1 {
            film_from.and(stats.as_ref().map(PixelStats::mean_film))
        } else {
            last_film
        };
        let summary = progressive.map(|_| ProgressiveSummary {
            pass_samples: spp,
            passes: records,
            stop,
        });
        (film, times, counters, stats, summary, streamed)
    }

    /// Whether one of `tile_stages` writes the tile buffer `B`.
    pub(crate) fn tiles_write<B: raystage_pipeline::ItemBuffer>(
        &self,
        tile_stages: &[(usize, TileFn)],
    ) -> bool {
        let slot = raystage_pipeline::Slot::of::<raystage_pipeline::Buffer<B>>();
        tile_stages
            .iter()
            .any(|(i, _)| self.stages[*i].writes.contains(&slot))
    }

    fn run_world_stage(&mut self, i: usize) -> Result<StageTime, EngineError> {
        let stage = &self.stages[i];
        let StageFn::World(f) = stage.run else {
            unreachable!("world phases hold world stages (checked at registration)")
        };
        let t = Instant::now();
        let mut cx = StageContext {
            world: &self.world,
            settings: &self.settings,
            resources: StageResources::new(&mut self.resources, &self.accesses[i]),
            registries: &self.registries,
            force_all: self.modes.force_all,
            sync_output: self.modes.sync_output,
        };
        f(&mut cx).map_err(|cause| EngineError::Stage {
            stage: stage.name,
            cause,
        })?;
        Ok(StageTime {
            stage: stage.name,
            phase: stage.phase.name(),
            seconds: t.elapsed().as_secs_f64(),
        })
    }
}
