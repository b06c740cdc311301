//! `materials`: what the legacy model reads per object (surface, colour or texture),
//! from `Surface` components and the texture plugins' bindings.

use crate::Surface;
use raystage_core::Rgb;
use raystage_engine::tables::TextureBinding;
use raystage_engine::{
    Phase, Resource, SceneTables, Stage, StageContext, StageError, StageExt, integrator_is,
};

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

/// What shading reads per object: materials and textures.
#[derive(Default)]
pub struct Shading {
    /// One per object id.
    pub materials: Vec<Material>,
    /// Texture slots.
    pub textures: Vec<Box<dyn raystage_core::Texture>>,
    /// `materials` by column, for the lane path.
    pub columns: MaterialColumns,
}

impl Resource for Shading {}

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("materials", Phase::Accelerate, run)
        .about("materials from Surface components and texture bindings")
        .requires(integrator_is(crate::NAME))
        .needs::<SceneTables>()
        .writes::<SceneTables>()
        .writes::<Shading>()
}

/// A constant colour evaluated per hit: only used when every stage is forced on, to measure
/// what folding constants into materials saves.
struct Constant(Rgb);

impl raystage_core::Texture for Constant {
    fn eval(&self, _: &raystage_core::SurfaceHit) -> Rgb {
        self.0
    }
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let force_textures = cx.force_all;
    let world = cx.world;
    let tables = cx.resources.need_mut::<SceneTables>();
    let mut materials = vec![Material::default(); tables.object_count()];
    for (object, m) in materials.iter_mut().enumerate() {
        let e = tables.entity(object as u32);
        if let Ok(s) = world.get::<&Surface>(e) {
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
    let textures = std::mem::take(&mut tables.textures);
    cx.resources.insert(Shading {
        columns: MaterialColumns::new(&materials),
        materials,
        textures,
    });
    Ok(())
}
