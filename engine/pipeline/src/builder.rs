//! Plugins and the builder they register on.

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::registry::DeserializeFn;
use crate::{App, ComponentRegistry, Registries, Stage, Tag};

/// A unit of functionality: registers components, named entries and stages. One required
/// method.
pub trait Plugin<A: App> {
    /// Registers this plugin's parts.
    fn build(&self, builder: &mut Builder<A>);

    /// Name shown in listings; defaults to the type's name without its path.
    fn name(&self) -> &'static str {
        crate::slot::short_name::<Self>()
    }
}

/// Why plugins could not be put together. Each names the plugins involved.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum BuildError {
    /// Two plugins registered the same name.
    #[error(
        "{kind} `{name}` is registered by both `{first}` and `{second}`: rename one of them \
         (names are global to the engine)"
    )]
    Duplicate {
        /// What kind of thing (`component`, `stage`, `integrator`).
        kind: &'static str,
        /// The name.
        name: &'static str,
        /// The plugin that registered it first.
        first: &'static str,
        /// The plugin that tried again.
        second: &'static str,
    },
    /// A plugin was added twice.
    #[error("plugin `{0}` is added twice (a plugin set may already include it)")]
    PluginTwice(&'static str),
    /// A stage the application refuses.
    #[error("stage `{stage}` of `{plugin}`: {why}")]
    BadStage {
        /// The stage.
        stage: &'static str,
        /// Its plugin.
        plugin: &'static str,
        /// What is wrong.
        why: String,
    },
}

/// What [`Builder::try_build`] hands the application.
pub struct Assembly<A: App> {
    /// Components by scene-file name.
    pub components: ComponentRegistry,
    /// The other registries.
    pub registries: Registries,
    /// Stages in run order: by phase, then registration order.
    pub stages: Vec<Stage<A>>,
    /// Plugin names in the order they were added.
    pub plugins: Vec<&'static str>,
}

/// Collects plugins' components, registries and stages.
pub struct Builder<A: App> {
    components: ComponentRegistry,
    registries: Registries,
    stages: Vec<Stage<A>>,
    plugins: Vec<&'static str>,
    current: &'static str,
    errors: Vec<BuildError>,
}

impl<A: App> Default for Builder<A> {
    fn default() -> Self {
        Self::new()
    }
}

impl<A: App> Builder<A> {
    /// An empty builder: nothing is installed until a plugin adds it.
    #[must_use]
    pub fn new() -> Self {
        Self {
            components: ComponentRegistry::default(),
            registries: Registries::default(),
            stages: Vec::new(),
            plugins: Vec::new(),
            current: "",
            errors: Vec::new(),
        }
    }

    /// Adds a plugin (builder style).
    #[must_use]
    pub fn add_plugin(mut self, plugin: impl Plugin<A>) -> Self {
        self.add_plugin_mut(&plugin);
        self
    }

    /// Adds a plugin.
    pub fn add_plugin_mut(&mut self, plugin: &dyn Plugin<A>) -> &mut Self {
        let name = plugin.name();
        if self.plugins.contains(&name) {
            self.errors.push(BuildError::PluginTwice(name));
            return self;
        }
        let prev = std::mem::replace(&mut self.current, name);
        self.plugins.push(name);
        plugin.build(self);
        self.current = prev;
        self
    }

    /// Whether a plugin of this name was added.
    #[must_use]
    pub fn has_plugin(&self, name: &str) -> bool {
        self.plugins.contains(&name)
    }

    /// The plugin whose `build` is running.
    #[must_use]
    pub fn current_plugin(&self) -> &'static str {
        self.current
    }

    /// Registers component `T` under its scene-file `name`, read by `deserialize` (see
    /// the application's typed wrapper, which also validates).
    pub fn register_component_with<T>(
        &mut self,
        name: &'static str,
        tags: &'static [Tag],
        deserialize: DeserializeFn,
    ) -> &mut Self
    where
        T: Serialize + DeserializeOwned + Send + Sync + 'static,
    {
        if let Err(first) = self
            .components
            .try_register::<T>(name, self.current, tags, deserialize)
        {
            self.errors.push(BuildError::Duplicate {
                kind: "component",
                name,
                first,
                second: self.current,
            });
        }
        self
    }

    /// Registers `value` as `name` among the `E` values (`kind` names them in errors).
    pub fn register<E: Send + Sync + 'static>(
        &mut self,
        kind: &'static str,
        name: &'static str,
        value: E,
    ) -> &mut Self {
        let current = self.current;
        if let Err(first) = self
            .registries
            .get_mut::<E>()
            .try_register(name, current, value)
        {
            self.errors.push(BuildError::Duplicate {
                kind,
                name,
                first,
                second: current,
            });
        }
        self
    }

    /// The registries so far (a plugin may look at what earlier ones registered).
    #[must_use]
    pub fn registries(&self) -> &Registries {
        &self.registries
    }

    /// Adds a stage; it runs in its phase after the stages registered before it.
    pub fn add_stage(&mut self, mut stage: Stage<A>) -> &mut Self {
        stage.plugin = self.current;
        if let Some(first) = self.stages.iter().find(|s| s.name == stage.name) {
            self.errors.push(BuildError::Duplicate {
                kind: "stage",
                name: stage.name,
                first: first.plugin,
                second: stage.plugin,
            });
            return self;
        }
        if let Err(why) = A::check_stage(&stage) {
            self.errors.push(BuildError::BadStage {
                stage: stage.name,
                plugin: stage.plugin,
                why,
            });
            return self;
        }
        self.stages.push(stage);
        self
    }

    /// The engine, or the first thing that stops the plugins from fitting together.
    pub fn try_build(self) -> Result<A::Engine, BuildError> {
        if let Some(e) = self.errors.into_iter().next() {
            return Err(e);
        }
        let mut stages = self.stages;
        // Stable: registration order inside a phase.
        stages.sort_by_key(|s| s.phase);
        Ok(A::assemble(Assembly {
            components: self.components,
            registries: self.registries,
            stages,
            plugins: self.plugins,
        }))
    }

    /// The engine.
    ///
    /// # Panics
    /// If the plugins do not fit together ([`Builder::try_build`] says why, as an error).
    #[must_use]
    pub fn build(self) -> A::Engine {
        self.try_build().unwrap_or_else(|e| panic!("{e}"))
    }
}
