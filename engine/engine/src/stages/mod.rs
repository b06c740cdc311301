//! The engine's own stages: everything that needs no concrete shape or texture.
//!
//! | phase | stage | does |
//! |---|---|---|
//! | extract | `index-objects` | dense object ids in file order ([`crate::SceneTables`]) |
//! | extract | `extract-camera` | the camera's image-plane frame |
//! | accelerate | `link` | [`crate::SceneGeometry`] from the shape tables |
//! | accelerate | `build-bvh` | top-level BVH over bounded primitives (6 or more) |
//! | generate | `camera-rays` | one ray per sample |
//! | cast | `cast` | closest hit of each camera ray |
//! | resolve | `reduce-supersamples` | mean of each pixel's finite samples |
//! | output | `quantize` | levels D with Floyd-Steinberg dithering |
//! | output | `write-image` | PPM, PNG or PFM, atomically |

pub mod bvh;
pub mod camera;
pub mod cast;
pub mod index;
pub mod link;
pub mod quantize;
pub mod reduce;
pub mod write_image;

use raystage_core::{Camera, Name};

use crate::{EngineBuilder, Plugin, RegisterComponents, Render};

/// Registers the core components (`Camera`, `Name`) and the stages every integrator builds
/// on (tables, camera rays, closest hits, pixels, output). An engine renders nothing without
/// it: `DefaultPlugins` adds it first. Shading comes from an integrator plugin.
pub struct CorePlugin;

impl Plugin<Render> for CorePlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_component::<Camera>("Camera")
            .register_component::<Name>("Name");
        b.add_stage(index::stage())
            .add_stage(camera::extract_stage())
            .add_stage(link::stage())
            .add_stage(bvh::stage())
            .add_stage(camera::rays_stage())
            .add_stage(cast::stage())
            .add_stage(reduce::stage())
            .add_stage(quantize::stage())
            .add_stage(write_image::stage());
    }

    fn name(&self) -> &'static str {
        "core"
    }
}
