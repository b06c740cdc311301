//! The engine's own stages: everything that needs no concrete shape or texture.
//!
//! | phase | stage | does |
//! |---|---|---|
//! | extract | `index-objects` | dense object ids in file order ([`crate::SceneTables`]) |
//! | extract | `extract-camera` | the camera's image-plane frame |
//! | extract | `extract-lights` | lights in file order |
//! | accelerate | `link` | materials from surfaces and texture bindings; [`crate::SceneGeometry`] |
//! | accelerate | `build-bvh` | top-level BVH over bounded primitives (6 or more) |
//! | generate | `camera-rays` | one ray per sample |
//! | cast | `cast` | closest hit of each camera ray |
//! | shade | `shade` | the legacy shading model |
//! | resolve | `reduce-supersamples` | mean of each pixel's finite samples |
//! | output | `quantize` | levels D with Floyd-Steinberg dithering |
//! | output | `write-image` | PPM, PNG or PFM, atomically |

pub mod bvh;
pub mod camera;
pub mod cast;
pub mod index;
pub mod lights;
pub mod link;
pub mod quantize;
pub mod reduce;
pub mod shade;
pub mod write_image;

use raystage_core::{Camera, Light, Name, Surface};

use crate::{EngineBuilder, Plugin};

/// Registers the core components (`Camera`, `Light`, `Surface`, `Name`) and the core stages.
/// Every engine has it; [`EngineBuilder::new`] adds it first.
pub struct CorePlugin;

impl Plugin for CorePlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_component::<Camera>("Camera")
            .register_component::<Light>("Light")
            .register_component::<Surface>("Surface")
            .register_component::<Name>("Name");
        b.add_stage(index::stage())
            .add_stage(camera::extract_stage())
            .add_stage(lights::stage())
            .add_stage(link::stage())
            .add_stage(bvh::stage())
            .add_stage(camera::rays_stage())
            .add_stage(cast::stage())
            .add_stage(shade::stage())
            .add_stage(reduce::stage())
            .add_stage(quantize::stage())
            .add_stage(write_image::stage());
    }

    fn name(&self) -> &'static str {
        "core"
    }
}
