//! The default plugin set: every built-in shape and texture.

use raystage_engine::{Engine, EngineBuilder, Plugin};

/// Adds every built-in shape and texture plugin. A new plugin crate adds its line to `build`
/// (and its dependency to this crate's `Cargo.toml`).
pub struct DefaultPlugins;

impl Plugin for DefaultPlugins {
    fn build(&self, b: &mut EngineBuilder) {
        b.add_plugin_mut(&raystage_shapes::SpherePlugin)
            .add_plugin_mut(&raystage_shapes::PlanePlugin)
            .add_plugin_mut(&raystage_shapes::TrianglePlugin)
            .add_plugin_mut(&raystage_shapes::PolygonPlugin)
            .add_plugin_mut(&raystage_shapes::MeshPlugin)
            .add_plugin_mut(&raystage_textures::SolidPlugin)
            .add_plugin_mut(&raystage_textures::CheckerPlugin)
            .add_plugin_mut(&raystage_textures::ImagePlugin);
        b.add_plugin_mut(&raystage_torus::TorusPlugin);
        b.add_plugin_mut(&raystage_marble::MarblePlugin);
    }
}

/// An engine with the default plugins.
#[must_use]
pub fn default_engine() -> Engine {
    EngineBuilder::new().add_plugin(DefaultPlugins).build()
}
