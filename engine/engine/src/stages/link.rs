//! `link`: materials from surfaces and texture bindings, and the scene geometry.

use raystage_core::Surface;

use crate::tables::TextureBinding;
use crate::{Material, Need, Phase, SceneGeometry, SceneTables, Stage, StageContext, StageError};

/// What shading reads per object: materials and textures.
#[derive(Default)]
pub struct Shading {
    /// One per object id.
    pub materials: Vec<Material>,
    /// Texture slots.
    pub textures: Vec<Box<dyn raystage_core::Texture>>,
}

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("link", Phase::Accelerate, run)
        .about("materials from Surface and texture components; geometry from the shape tables")
        .needs(Need::Resource("scene-tables"))
        .writes(&["scene-geometry", "materials"])
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let mut tables = cx
        .resources
        .remove::<SceneTables>()
        .expect("planned after index-objects");
    let mut materials = vec![Material::default(); tables.object_count()];
    for (object, m) in materials.iter_mut().enumerate() {
        let e = tables.entity(object as u32);
        if let Ok(s) = cx.world.get::<&Surface>(e) {
            m.surface = *s;
        }
        match tables.texture_of.get(&e) {
            Some(TextureBinding::Constant(c)) => m.color = *c,
            Some(TextureBinding::Slot(t)) => m.texture = Some(*t),
            None => {}
        }
    }
    let sets = std::mem::take(&mut tables.shape_sets);
    let textures = std::mem::take(&mut tables.textures);
    cx.resources.insert(SceneGeometry::new(sets));
    cx.resources.insert(Shading {
        materials,
        textures,
    });
    // Keep the object index for dumps and later stages.
    cx.resources.insert(tables);
    Ok(())
}
