//! Physically based light transport with Mitsuba 3's conventions: the `path` integrator,
//! BSDFs (`bsdf/`), emitters (`emitter/`) and textures (`texture/`), each registered by name
//! like shapes.
//!
//! | phase | stage | does |
//! |---|---|---|
//! | accelerate | `envmap-sampling` | environment maps decoded, their sampling tables (only with an `EnvMap`) |
//! | accelerate | `pbr-scene` | every object's BSDF and emitter, the environment ([`scene::PbrScene`]) |
//! | shade | `path` | path tracing with NEE and MIS ([`path`]) |
//!
//! Its stages run only when the scene's integrator is `path`:
//!
//! ```ron
//! settings: (integrator: "path", sample_method: Random, samples: 64)
//! ```
//!
//! The film holds linear radiance; PPM and PNG output is sRGB-encoded, PFM stays linear.

pub mod bsdf;
pub mod emitter;
pub mod frame;
pub mod path;
pub mod scene;
pub mod texture;
pub mod warp;

use raystage_core::Rgb;
use raystage_engine::integrator::RegisterIntegrator;
use raystage_engine::{EngineBuilder, Plugin, RegisterComponents as _, Render};

pub use bsdf::{Bsdf, BsdfComponent, BsdfFlags, BsdfSample, RegisterBsdf, ShadingPoint};
pub use emitter::{Emitter, EmitterComponent, EmitterKind, EmitterSample, RegisterEmitter};
pub use frame::Frame;
pub use scene::{PathIntegrator, PbrScene, SurfaceSamplerKind};

/// The integrator's registered name.
pub const NAME: &str = "path";

/// Registers the `path` integrator, its settings component, every built-in BSDF and
/// emitter, and the stages in the table above.
pub struct PbrPlugin;

impl Plugin<Render> for PbrPlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_linear_integrator(
            NAME,
            "path tracing (Mitsuba 3's path: NEE, MIS, Russian roulette), linear radiance",
        );
        b.register_component::<PathIntegrator>("PathIntegrator");
        b.register_bsdf::<bsdf::diffuse::Diffuse>("Diffuse");
        b.register_bsdf::<bsdf::conductor::Conductor>("Conductor")
            .register_bsdf::<bsdf::roughconductor::RoughConductor>("RoughConductor")
            .register_bsdf::<bsdf::dielectric::Dielectric>("Dielectric")
            .register_bsdf::<bsdf::thindielectric::ThinDielectric>("ThinDielectric");
        b.register_component::<bsdf::twosided::TwoSided>("TwoSided");
        b.register_emitter::<emitter::area::AreaEmitter>("AreaEmitter")
            .register_emitter::<emitter::point::PointEmitter>("PointEmitter")
            .register_emitter::<emitter::constant::ConstantEmitter>("ConstantEmitter")
            .register_emitter::<emitter::envmap::EnvMap>("EnvMap");
        b.add_stage(emitter::envmap::stage())
            .add_stage(scene::stage())
            .add_stage(path::stage());
    }
}

/// Checks a colour parameter: finite and non-negative per channel.
pub(crate) fn validate_color(what: &str, c: Rgb) -> Result<(), String> {
    if c.is_finite() && c.min_element() >= 0.0 {
        Ok(())
    } else {
        Err(format!(
            "{what} must be finite and >= 0 per channel, got {c}"
        ))
    }
}
