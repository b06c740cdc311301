//! Which parts of the legacy model a scene uses, decided once per frame, and the plan's
//! listing of them (`raystage plan`).

use crate::{Light, Surface};
use raystage_engine::PlanInput;

/// Which parts of the model a scene uses; the rest is never executed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Features {
    /// Area-light sampling (15 samples, then adaptive).
    pub soft_shadows: bool,
    /// Ambient occlusion.
    pub occlusion: bool,
    /// Some object is transparent.
    pub refraction: bool,
    /// Some object reflects and recursion > 0.
    pub reflection: bool,
    /// Lights to sample.
    pub lights: bool,
    /// Forced: 15 light samples even where one is exact (the soft-shadow path, for
    /// measuring what leaving it out saves).
    pub forced_light_samples: bool,
}

impl Features {
    pub(super) fn decide(
        settings: &raystage_core::RenderSettings,
        lights: &[Light],
        surfaces: &[Surface],
    ) -> Self {
        let depth = settings.recursion > 0;
        Self {
            // As the original: silently off unless some light has a half_size.
            soft_shadows: settings.soft_shadows && lights.iter().any(|l| l.half_size != 0.0),
            occlusion: settings.occlusion.is_some(),
            refraction: depth && surfaces.iter().any(|s| s.transmission > 0.0),
            reflection: depth && surfaces.iter().any(|s| s.reflection > 0.0),
            lights: !lights.is_empty(),
            forced_light_samples: false,
        }
    }

    pub(super) fn forced(mut self, settings: &raystage_core::RenderSettings) -> Self {
        self.forced_light_samples = !self.soft_shadows;
        self.refraction = settings.recursion > 0;
        self.reflection = settings.recursion > 0;
        self
    }
}

pub(super) fn details(p: &PlanInput<'_>) -> Vec<String> {
    let lights: Vec<Light> = p.world.query::<&Light>().iter().map(|(_, l)| *l).collect();
    let surfaces: Vec<Surface> = p
        .world
        .query::<&Surface>()
        .iter()
        .map(|(_, s)| *s)
        .collect();
    let f = Features::decide(p.settings, &lights, &surfaces);
    let onoff = |b: bool| if b { "on" } else { "off" };
    vec![
        format!(
            "lights: {} ({} light{})",
            onoff(f.lights),
            lights.len(),
            if lights.len() == 1 { "" } else { "s" }
        ),
        format!(
            "soft shadows: {}{}",
            onoff(f.soft_shadows),
            if f.soft_shadows {
                String::new()
            } else if !p.settings.soft_shadows {
                " (soft_shadows is false: one shadow ray per light)".into()
            } else {
                " (no light has a half_size > 0: one shadow ray per light)".into()
            }
        ),
        format!(
            "reflection: {}{}",
            onoff(f.reflection),
            if f.reflection {
                ""
            } else if p.settings.recursion == 0 {
                " (recursion is 0)"
            } else {
                " (no object reflects)"
            }
        ),
        format!(
            "refraction: {}{}",
            onoff(f.refraction),
            if f.refraction {
                ""
            } else if p.settings.recursion == 0 {
                " (recursion is 0)"
            } else {
                " (no object has transmission > 0)"
            }
        ),
        format!(
            "occlusion: {}{}",
            onoff(f.occlusion),
            if f.occlusion { "" } else { " (not enabled)" }
        ),
        {
            let (n, names) = p
                .components
                .count_tagged(p.world, raystage_engine::TEXTURE_LOOKUP);
            if n == 0 {
                "textures: off (every colour is constant: no texture lookups)".to_string()
            } else {
                format!("textures: on ({n} objects: {})", names.join(", "))
            }
        },
    ]
}
