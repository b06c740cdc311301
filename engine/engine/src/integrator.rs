//! Integrators: named light-transport models that plugins register, one chosen per scene
//! (`settings: (integrator: "legacy")`). An integrator's stages run only when it is chosen.

use crate::{EngineBuilder, Need, PlanInput};

/// A registered integrator: what `raystage stages` and errors say about it.
#[derive(Clone, Debug)]
pub struct Integrator {
    /// One-line description.
    pub about: &'static str,
    /// What its film holds: display values (quantised as they are) or linear radiance
    /// (sRGB-encoded for PPM and PNG).
    pub transfer: raystage_core::FilmTransfer,
}

/// Registers integrators by name (the registering plugin is recorded).
pub trait RegisterIntegrator {
    /// Registers integrator `name`; its stages carry [`integrator_is`]`(name)`.
    fn register_integrator(&mut self, name: &'static str, about: &'static str) -> &mut Self;

    /// Registers integrator `name` whose film holds linear radiance (sRGB-encoded on output).
    fn register_linear_integrator(&mut self, name: &'static str, about: &'static str) -> &mut Self;
}

impl RegisterIntegrator for EngineBuilder {
    fn register_integrator(&mut self, name: &'static str, about: &'static str) -> &mut Self {
        self.register(
            "integrator",
            name,
            Integrator {
                about,
                transfer: raystage_core::FilmTransfer::Display,
            },
        )
    }

    fn register_linear_integrator(&mut self, name: &'static str, about: &'static str) -> &mut Self {
        self.register(
            "integrator",
            name,
            Integrator {
                about,
                transfer: raystage_core::FilmTransfer::Srgb,
            },
        )
    }
}

/// The need of an integrator's stages: the scene chose integrator `name`.
#[must_use]
pub fn integrator_is(name: &'static str) -> Need {
    Need::Condition {
        what: "the scene's integrator",
        check: std::sync::Arc::new(move |p: &PlanInput<'_>| {
            let chosen = p.settings.integrator();
            if chosen == name {
                Ok(format!("integrator is {name}"))
            } else {
                Err(format!("integrator is {chosen}, not {name}"))
            }
        }),
    }
}

/// The registered integrators' names, sorted (for errors).
#[must_use]
pub fn names(registries: &raystage_pipeline::Registries) -> Vec<&'static str> {
    registries
        .get::<Integrator>()
        .map(raystage_pipeline::Registry::names)
        .unwrap_or_default()
}
