//! Flat tables that Extract stages fill from the World and later stages read.

use std::collections::HashMap;

use hecs::{Entity, World};
use raystage_core::{Rgb, ShapeSet, Texture};

/// Objects, shape tables and textures in flat arrays.
///
/// Object ids are dense indices of entities in creation order, which for loaded scenes is file
/// order: the closest-hit rule "first object wins ties" uses them.
#[derive(Default)]
pub struct SceneTables {
    objects: Vec<Entity>,
    object_of: HashMap<Entity, u32>,
    /// Shape tables, one per shape kind present.
    pub shape_sets: Vec<Box<dyn ShapeSet>>,
    /// Textures; materials index into this.
    pub textures: Vec<Box<dyn Texture>>,
    /// Texture slot of each textured entity; a constant colour instead when the texture is one.
    pub texture_of: HashMap<Entity, TextureBinding>,
}

/// What a texture plugin bound to an entity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TextureBinding {
    /// Constant colour: folded into the material, no per-hit lookup.
    Constant(Rgb),
    /// A texture slot.
    Slot(u32),
}

impl SceneTables {
    /// Indexes every entity of `world` in creation order.
    #[must_use]
    pub fn index(world: &World) -> Self {
        let mut objects: Vec<Entity> = world.iter().map(|e| e.entity()).collect();
        objects.sort_by_key(|e| e.id());
        let object_of = objects
            .iter()
            .enumerate()
            .map(|(i, e)| (*e, i as u32))
            .collect();
        Self {
            objects,
            object_of,
            ..Self::default()
        }
    }

    /// Object id of an entity.
    #[must_use]
    pub fn object_of(&self, entity: Entity) -> u32 {
        self.object_of[&entity]
    }

    /// The entity of an object id.
    #[must_use]
    pub fn entity(&self, object: u32) -> Entity {
        self.objects[object as usize]
    }

    /// Number of objects (all entities).
    #[must_use]
    pub fn object_count(&self) -> usize {
        self.objects.len()
    }

    /// Entities with component `T`, in object (file) order: stages iterate this so that tables
    /// come out in file order whatever hecs' archetype order.
    #[must_use]
    pub fn entities_with<T: hecs::Component + Clone>(&self, world: &World) -> Vec<(Entity, T)> {
        let mut v: Vec<(Entity, T)> = world
            .query::<&T>()
            .iter()
            .map(|(e, c)| (e, c.clone()))
            .collect();
        v.sort_by_key(|(e, _)| self.object_of.get(e).copied().unwrap_or(u32::MAX));
        v
    }

    /// Adds a texture, returning its slot.
    pub fn add_texture(&mut self, texture: Box<dyn Texture>) -> u32 {
        self.textures.push(texture);
        (self.textures.len() - 1) as u32
    }
}

/// Gathers every entity's component `T` (itself a [`raystage_core::Shape`]) into one
/// monomorphic shape table of kind `kind`: the body of a plugin's `gather-*` stage.
pub fn gather_shapes<T>(
    cx: &mut crate::StageContext<'_>,
    kind: &'static str,
) -> Result<(), crate::StageError>
where
    T: raystage_core::Shape + hecs::Component + Clone,
{
    gather_shapes_with::<T, T>(cx, kind, |c| Ok(c.clone()))
}

/// Like [`gather_shapes`] for a component `C` that is turned into a prepared shape `S`
/// (normalised normals, precomputed frames). `prepare`'s error becomes the stage's: scene
/// files were validated at load, but worlds built in code reach this check first.
pub fn gather_shapes_with<C, S>(
    cx: &mut crate::StageContext<'_>,
    kind: &'static str,
    prepare: fn(&C) -> Result<S, String>,
) -> Result<(), crate::StageError>
where
    C: hecs::Component + Clone,
    S: raystage_core::Shape,
{
    let tables = cx.resources.need_mut::<SceneTables>();
    let mut table = raystage_core::ShapeTable::<S>::new(kind);
    for (e, component) in tables.entities_with::<C>(cx.world) {
        let shape = prepare(&component).map_err(crate::StageError::new)?;
        table.push(shape, tables.object_of(e));
    }
    tables.shape_sets.push(Box::new(table));
    Ok(())
}
