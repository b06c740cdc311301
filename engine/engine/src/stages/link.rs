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
    /// `materials` by column, for the lane path.
    pub columns: crate::tables::MaterialColumns,
}

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("link", Phase::Accelerate, run)
        .about("materials from Surface and texture components; geometry from the shape tables")
        .needs(Need::Resource("scene-tables"))
        .writes(&["scene-geometry", "materials"])
}

/// A constant colour evaluated per hit: only used when every stage is forced on, to measure
/// what folding constants into materials saves.
struct Constant(raystage_core::Rgb);

impl raystage_core::Texture for Constant {
    fn eval(&self, _: &raystage_core::SurfaceHit) -> raystage_core::Rgb {
        self.0
    }
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let force_textures = cx.force_all;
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
        match tables.texture_of.get(&e).copied() {
            Some(TextureBinding::Constant(c)) if force_textures => {
                m.texture = Some(tables.add_texture(Box::new(Constant(c))));
            }
            Some(TextureBinding::Constant(c)) => m.color = c,
            Some(TextureBinding::Slot(t)) => m.texture = Some(t),
            None if force_textures => {
                m.texture = Some(tables.add_texture(Box::new(Constant(m.color))));
            }
            None => {}
        }
    }
    let sets = std::mem::take(&mut tables.shape_sets);
    let textures = std::mem::take(&mut tables.textures);
    cx.resources.insert(SceneGeometry::new(sets));
    cx.resources.insert(Shading {
        columns: crate::tables::MaterialColumns::new(&materials),
        materials,
        textures,
    });
    // Keep the object index for dumps and later stages.
    cx.resources.insert(tables);
    Ok(())
}
