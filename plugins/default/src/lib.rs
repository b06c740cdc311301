//! The default plugin set: the core stages, every built-in shape and texture.

use raystage_engine::Render;
use raystage_engine::{Engine, EngineBuilder, Plugin};

/// Adds every built-in shape and texture plugin. A new plugin crate adds its line to `build`
/// (and its dependency to this crate's `Cargo.toml`).
pub struct DefaultPlugins;

impl Plugin<Render> for DefaultPlugins {
    fn build(&self, b: &mut EngineBuilder) {
        b.add_plugin_mut(&raystage_engine::stages::CorePlugin)
            .add_plugin_mut(&raystage_shapes::SpherePlugin)
            .add_plugin_mut(&raystage_shapes::PlanePlugin)
            .add_plugin_mut(&raystage_shapes::TrianglePlugin)
            .add_plugin_mut(&raystage_shapes::PolygonPlugin)
            .add_plugin_mut(&raystage_shapes::MeshPlugin)
            .add_plugin_mut(&raystage_shapes::BuiltinMeshPlugin)
            .add_plugin_mut(&raystage_textures::SolidPlugin)
            .add_plugin_mut(&raystage_textures::CheckerPlugin)
            .add_plugin_mut(&raystage_textures::ImagePlugin);
        b.add_plugin_mut(&raystage_torus::TorusPlugin);
        b.add_plugin_mut(&raystage_marble::MarblePlugin);
        // Integrators after the shapes and textures: scene files list an entity's
        // components in registration order (shape, texture, then surface).
        b.add_plugin_mut(&raystage_legacy_shading::LegacyShadingPlugin)
            .add_plugin_mut(&raystage_normals::NormalsPlugin)
            .add_plugin_mut(&raystage_pbr::PbrPlugin);
    }
}

/// An engine with the default plugins.
#[must_use]
pub fn default_engine() -> Engine {
    EngineBuilder::new().add_plugin(DefaultPlugins).build()
}
