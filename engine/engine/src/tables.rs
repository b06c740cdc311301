//! Flat tables that Extract stages fill from the World and later stages read.

use std::collections::HashMap;

use hecs::{Entity, World};
use raystage_core::{Rgb, ShapeSet, Surface, Texture};

/// The shading description of one scene object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Reflection, transparency, unlit.
    pub surface: Surface,
    /// Texture slot, or `None` when the colour is the constant `color`.
    pub texture: Option<u32>,
    /// Colour used when `texture` is `None`.
    pub color: Rgb,
}

/// The material values the lane path reads, one column per value indexed by object id, so
/// that lanes gather them branch-free (never empty: a scene without objects gets one unused
/// row, so gathers need no bounds case).
#[derive(Clone, Debug, Default)]
pub struct MaterialColumns {
    /// Reflection coefficient.
    pub reflection: Vec<f64>,
    /// [`MaterialColumns::OWN`], [`MaterialColumns::UNLIT`] and [`MaterialColumns::TEXTURED`].
    pub flags: Vec<u32>,
    /// Texture slot ([`MaterialColumns::NO_TEXTURE`] for a constant colour).
    pub texture: Vec<u32>,
    /// Constant colour, by channel.
    pub color: [Vec<f64>; 3],
}

impl MaterialColumns {
    /// The surface shows its own colour (`reflection < 1`).
    pub const OWN: u32 = 1;
    /// Unlit: lighting 1.
    pub const UNLIT: u32 = 2;
    /// The colour is a texture's.
    pub const TEXTURED: u32 = 4;
    /// `texture` of constant-colour materials.
    pub const NO_TEXTURE: u32 = u32::MAX;

    /// The columns of `materials`.
    #[must_use]
    pub fn new(materials: &[Material]) -> Self {
        let mut c = Self::default();
        let unused = [Material::default()];
        let rows = if materials.is_empty() {
            &unused[..]
        } else {
            materials
        };
        for m in rows {
            c.reflection.push(m.surface.reflection);
            let mut f = 0;
            if m.surface.reflection < 1.0 {
                f |= Self::OWN;
            }
            if m.surface.unlit {
                f |= Self::UNLIT;
            }
            if m.texture.is_some() {
                f |= Self::TEXTURED;
            }
            c.flags.push(f);
            c.texture.push(m.texture.unwrap_or(Self::NO_TEXTURE));
            for (i, col) in c.color.iter_mut().enumerate() {
                col.push(m.color[i]);
            }
        }
        c
    }

    /// Rows (at least one).
    #[must_use]
    pub fn len(&self) -> usize {
        self.flags.len()
    }

    /// Never: see the type's docs.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.flags.is_empty()
    }
}

impl Default for Material {
    fn default() -> Self {
        Self {
            surface: Surface::default(),
            texture: None,
            color: Rgb::ONE,
        }
    }
}

/// Objects, materials, shape tables and textures in flat arrays.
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
    /// One per object, filled by the link stage.
    pub materials: Vec<Material>,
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
    let tables = cx
        .resources
        .get_mut::<SceneTables>()
        .ok_or_else(|| crate::StageError::new("index-objects did not run"))?;
    let mut table = raystage_core::ShapeTable::<S>::new(kind);
    for (e, component) in tables.entities_with::<C>(cx.world) {
        let shape = prepare(&component).map_err(crate::StageError::new)?;
        table.push(shape, tables.object_of(e));
    }
    tables.shape_sets.push(Box::new(table));
    Ok(())
}
