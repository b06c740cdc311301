//! The legacy shading model as a plugin (legacy-format.md section 4): the `legacy`
//! integrator with its point and cube lights (`Light`), its surface model (`Surface`),
//! ambient occlusion and the sky.
//!
//! | phase | stage | does |
//! |---|---|---|
//! | extract | `extract-lights` | lights in file order ([`lights::Lights`]) |
//! | accelerate | `materials` | per-object surface, colour or texture ([`materials::Shading`]) |
//! | shade | `shade` | the model, exactly, with robust ray spawning |
//!
//! Its stages run only when the scene's integrator is `legacy` (the default).

pub mod light;
pub mod lights;
pub mod materials;
pub mod shade;
pub mod surface;

pub use light::Light;
pub use surface::Surface;

use raystage_engine::integrator::RegisterIntegrator;
use raystage_engine::{EngineBuilder, Plugin, RegisterComponents, Render};

/// The integrator's registered name.
pub const NAME: &str = raystage_core::settings::DEFAULT_INTEGRATOR;

/// Registers the `legacy` integrator, the `Light` and `Surface` components and the stages
/// in the table above.
pub struct LegacyShadingPlugin;

impl Plugin<Render> for LegacyShadingPlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_integrator(
            NAME,
            "the 2016 model: sky, Lambert with (soft) shadows, 0.75 x reflection, refraction, AO",
        );
        b.register_component::<Light>("Light")
            .register_component::<Surface>("Surface");
        b.add_stage(lights::stage())
            .add_stage(materials::stage())
            .add_stage(shade::stage());
    }
}
