//! The emitter interface and its registry. Implementations live beside it in `emitter/`.
//!
//! Three kinds, as in Mitsuba 3: **surface** emitters belong to a shape's entity and are hit
//! by rays (`area`); **environment** emitters light every ray that escapes the scene
//! (`constant`, `envmap`); **delta** emitters are points no ray can hit (`point`). The
//! integrator picks one emitter uniformly for each light sample and weights the two
//! strategies (emitter sampling, BSDF sampling) by the power heuristic.
//!
//! A new emitter is a component type implementing [`EmitterComponent`] and one
//! [`RegisterEmitter::register_emitter`] call in its plugin's `build`.

pub mod area;
pub mod constant;
pub mod envmap;
pub mod point;
pub mod surface;

use std::sync::Arc;

use hecs::{Entity, World};
use raystage_core::{DVec2, DVec3, Rgb, Validate};
use raystage_engine::{EngineBuilder, RegisterComponents as _};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::texture::TextureCache;

/// Which of the three kinds an emitter is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmitterKind {
    /// On a shape: rays hit it ([`Emitter::eval`] at the hit).
    Surface,
    /// At infinity: rays that escape see it.
    Environment,
    /// A point (or another delta): only sampling reaches it.
    Delta,
}

/// The point being lit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Position.
    pub p: DVec3,
}

/// A sampled point on an emitter, seen from a [`Reference`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitterSample {
    /// Unit direction from the reference point to the emitter point.
    pub wi: DVec3,
    /// Distance to the emitter point (`f64::INFINITY` for environments).
    pub dist: f64,
    /// The emitter point (unused for environments).
    pub p: DVec3,
    /// Bound on the error of `p` (for spawning the shadow ray's far end).
    pub p_error: DVec3,
    /// The emitter's geometric normal at `p` (zero for points and environments).
    pub n: DVec3,
    /// Density in solid angle at the reference (for a delta emitter, 1).
    pub pdf: f64,
    /// Radiance arriving at the reference along `-wi` divided by `pdf` (for a point,
    /// intensity over distance squared), before any occlusion.
    pub weight: Rgb,
    /// From a delta emitter: no MIS with BSDF sampling.
    pub delta: bool,
}

/// Where a ray met an emitter (for [`Emitter::eval`] and [`Emitter::pdf`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmitterHit {
    /// Unit direction of the ray that met it (from the reference point).
    pub wi: DVec3,
    /// Distance travelled (`f64::INFINITY` for environments).
    pub dist: f64,
    /// The point met (unused for environments).
    pub p: DVec3,
    /// Geometric normal there (zero for environments).
    pub n: DVec3,
    /// Shading normal there (zero for environments).
    pub shading_n: DVec3,
    /// Texture coordinates there.
    pub uv: DVec2,
}

impl EmitterHit {
    /// The hit of a ray that escaped the scene in unit direction `wi`.
    #[must_use]
    pub fn escaped(wi: DVec3) -> Self {
        Self {
            wi,
            dist: f64::INFINITY,
            p: DVec3::ZERO,
            n: DVec3::ZERO,
            shading_n: DVec3::ZERO,
            uv: DVec2::ZERO,
        }
    }
}

/// A light source (see the module docs for the three kinds).
pub trait Emitter: Send + Sync + std::fmt::Debug {
    /// Which kind it is.
    fn kind(&self) -> EmitterKind;

    /// Samples a point of the emitter as seen from `r` with uniform numbers `u`; `None`
    /// where it cannot light `r` (the back of a one-sided emitter, zero radiance).
    fn sample(&self, r: &Reference, u: DVec2) -> Option<EmitterSample>;

    /// Radiance leaving the emitter towards the reference along `-hit.wi` (surface:
    /// front side only; environment: what the escaped direction sees; delta: zero).
    fn eval(&self, hit: &EmitterHit) -> Rgb;

    /// The solid-angle density with which [`Emitter::sample`] from `r` returns the point of
    /// `hit` (zero for delta emitters).
    fn pdf(&self, r: &Reference, hit: &EmitterHit) -> f64;
}

/// What building an emitter may read: the entity's shape (for area emitters), textures, and
/// what earlier stages prepared (as far as `pbr-scene` declares it: [`crate::scene::stage`]).
pub struct EmitterContext<'a, 'r> {
    /// The scene.
    pub world: &'a World,
    /// The emitter's entity.
    pub entity: Entity,
    /// The entity's object id (surface emitters).
    pub object: u32,
    /// How to sample the entity's surface, if its shape can be sampled.
    pub surface: Option<Arc<dyn surface::SurfaceSampler>>,
    /// Decoded images.
    pub textures: &'a mut TextureCache,
    /// The resources `pbr-scene` reads (an emitter's precomputed tables, such as the
    /// environment map's sampling tables of `envmap-sampling`).
    pub resources: &'a raystage_pipeline::StageResources<'r>,
}

/// An emitter's scene component.
pub trait EmitterComponent:
    Serialize + DeserializeOwned + Validate + Clone + Send + Sync + 'static
{
    /// The emitter; `Err` says what is wrong (an area emitter on a shape that cannot be
    /// sampled, an image that does not decode).
    fn build(&self, cx: &mut EmitterContext<'_, '_>) -> Result<Arc<dyn Emitter>, String>;
}

/// A registered emitter kind.
#[derive(Clone, Copy)]
pub struct EmitterType {
    /// The component's scene-file name.
    pub component: &'static str,
    /// Whether the entity has this kind's component.
    pub present: fn(&World, Entity) -> bool,
    /// How many entities have the component.
    pub count: fn(&World) -> usize,
    /// The entity's emitter.
    pub build: BuildFn,
}

/// [`EmitterType::build`]: `None` without the component, else the emitter or why not.
pub type BuildFn = fn(&mut EmitterContext<'_, '_>) -> Option<Result<Arc<dyn Emitter>, String>>;

fn present<C: EmitterComponent>(world: &World, e: Entity) -> bool {
    world.get::<&C>(e).is_ok()
}

fn count<C: EmitterComponent>(world: &World) -> usize {
    world.query::<&C>().iter().count()
}

fn build_from<C: EmitterComponent>(
    cx: &mut EmitterContext<'_, '_>,
) -> Option<Result<Arc<dyn Emitter>, String>> {
    let c = cx.world.get::<&C>(cx.entity).ok()?.clone();
    Some(c.build(cx))
}

/// Registering emitter components.
pub trait RegisterEmitter {
    /// Registers component `C` under its scene-file `name` as an emitter.
    fn register_emitter<C: EmitterComponent>(&mut self, name: &'static str) -> &mut Self;
}

impl RegisterEmitter for EngineBuilder {
    fn register_emitter<C: EmitterComponent>(&mut self, name: &'static str) -> &mut Self {
        self.register_component::<C>(name);
        self.register(
            "emitter",
            name,
            EmitterType {
                component: name,
                present: present::<C>,
                count: count::<C>,
                build: build_from::<C>,
            },
        )
    }
}
