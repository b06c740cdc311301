//! Plugins: everything that is not the engine's skeleton arrives through one.

use crate::EngineBuilder;

/// A unit of functionality: registers components and stages. One required method.
///
/// ```
/// use raystage_engine::{EngineBuilder, Plugin};
/// struct Nothing;
/// impl Plugin for Nothing {
///     fn build(&self, _engine: &mut EngineBuilder) {}
/// }
/// let engine = EngineBuilder::new().add_plugin(Nothing).build();
/// assert!(engine.plugins().contains(&"Nothing"));
/// ```
pub trait Plugin {
    /// Registers this plugin's components and stages.
    fn build(&self, engine: &mut EngineBuilder);

    /// Name shown in `raystage stages`; defaults to the type's name without its path.
    fn name(&self) -> &'static str {
        let full = std::any::type_name::<Self>();
        full.rsplit("::").next().unwrap_or(full)
    }
}
