//! The BSDF interface and its registry. Implementations live beside it in `bsdf/`.
//!
//! Conventions are Mitsuba 3's: directions are in the local shading frame ([`crate::Frame`],
//! `z` along the shading normal) and point away from the surface; `wi` points towards where
//! the path came from (the camera side), `wo` towards where it goes (the light side).
//! [`Bsdf::eval`] includes the cosine foreshortening `|cos wo|`, and a sample's `weight` is
//! `eval / pdf` (for a delta lobe, the lobe's throughput). One-sided BSDFs are black when
//! `wi.z <= 0` (seen from the back); [`twosided`] mirrors a BSDF onto the back.
//!
//! A new BSDF is a component type implementing [`BsdfComponent`] and one
//! [`RegisterBsdf::register_bsdf`] call in its plugin's `build`.

pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;
pub mod microfacet;
pub mod roughconductor;
pub mod thindielectric;
pub mod twosided;

use std::sync::Arc;

use hecs::{Entity, World};
use raystage_core::{DVec2, DVec3, Rgb, Validate};
use raystage_engine::{EngineBuilder, RegisterComponents as _};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::texture::TextureCache;

/// Where a BSDF is evaluated, beyond the two directions: what textures read.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadingPoint {
    /// Texture coordinates (Mitsuba's convention: v down, row 0 of an image at v = 0).
    pub uv: DVec2,
}

/// What kind of lobes a BSDF has: the integrator samples emitters only for BSDFs with a
/// smooth lobe, and the MIS weight of a delta sample is 1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BsdfFlags {
    /// Has a non-delta lobe (diffuse, glossy): [`Bsdf::eval`] and [`Bsdf::pdf`] can be
    /// non-zero.
    pub smooth: bool,
    /// Has a delta lobe (smooth mirror or glass): [`Bsdf::sample`] can return a
    /// [`BsdfSample`] with `delta` set, which `eval` and `pdf` never see.
    pub delta: bool,
}

/// A sampled direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// Sampled direction (local, unit).
    pub wo: DVec3,
    /// Its density in solid angle; for a delta lobe, the probability of choosing the lobe.
    pub pdf: f64,
    /// `eval(wi, wo) / pdf` (for a delta lobe, its throughput over the lobe probability).
    pub weight: Rgb,
    /// Relative index of refraction across the surface for a transmitted sample (the
    /// medium entered over the one left), 1 for reflection: Russian roulette divides by its
    /// square, as Mitsuba does.
    pub eta: f64,
    /// Drawn from a delta lobe.
    pub delta: bool,
}

/// A surface's scattering function (see the module docs for conventions).
pub trait Bsdf: Send + Sync + std::fmt::Debug {
    /// Which lobes it has.
    fn flags(&self) -> BsdfFlags;

    /// Samples `wo` for incident `wi` with the uniform numbers `u1` (choice of lobe) and `u2`
    /// (direction); `None` where there is nothing to sample (seen from the back, total
    /// absorption) or the sample has zero weight.
    fn sample(&self, sp: &ShadingPoint, wi: DVec3, u1: f64, u2: DVec2) -> Option<BsdfSample>;

    /// `f(wi, wo) |cos wo|` of the smooth lobes (zero for delta lobes).
    fn eval(&self, sp: &ShadingPoint, wi: DVec3, wo: DVec3) -> Rgb;

    /// The solid-angle density with which [`Bsdf::sample`] returns `wo` from its smooth
    /// lobes (zero for delta lobes).
    fn pdf(&self, sp: &ShadingPoint, wi: DVec3, wo: DVec3) -> f64;

    /// An albedo-like colour for AOVs and dumps (diffuse reflectance, specular tint).
    fn albedo(&self, sp: &ShadingPoint) -> Rgb {
        let _ = sp;
        Rgb::ONE
    }
}

/// What building a BSDF from its component may read: textures by path, the scene's
/// directory.
pub struct BuildContext<'a> {
    /// Decoded images, shared by every material that uses the same file.
    pub textures: &'a mut TextureCache,
}

/// A BSDF's scene component: the RON value a scene file writes, turned into the BSDF the
/// integrator calls.
pub trait BsdfComponent:
    Serialize + DeserializeOwned + Validate + Clone + Send + Sync + 'static
{
    /// The BSDF this component describes; `Err` says what is wrong (a texture file that
    /// does not decode, say).
    fn build(&self, cx: &mut BuildContext<'_>) -> Result<Arc<dyn Bsdf>, String>;
}

/// A registered BSDF kind: how the material stage finds it on an entity.
#[derive(Clone, Copy)]
pub struct BsdfKind {
    /// The component's scene-file name.
    pub component: &'static str,
    /// How many entities have the component.
    pub count: fn(&World) -> usize,
    /// The entity's BSDF if it has this kind's component.
    pub build: BuildFn,
}

/// [`BsdfKind::build`]: `None` without the component, else the built BSDF or why not.
pub type BuildFn = fn(&World, Entity, &mut BuildContext<'_>) -> Option<BuildResult>;

/// A built BSDF or why it could not be built.
pub type BuildResult = Result<Arc<dyn Bsdf>, String>;

fn count<C: BsdfComponent>(world: &World) -> usize {
    world.query::<&C>().iter().count()
}

fn build_from<C: BsdfComponent>(
    world: &World,
    e: Entity,
    cx: &mut BuildContext<'_>,
) -> Option<Result<Arc<dyn Bsdf>, String>> {
    let c = world.get::<&C>(e).ok()?.clone();
    Some(c.build(cx))
}

/// Registering BSDF components.
pub trait RegisterBsdf {
    /// Registers component `C` under its scene-file `name` as a BSDF.
    fn register_bsdf<C: BsdfComponent>(&mut self, name: &'static str) -> &mut Self;
}

impl RegisterBsdf for EngineBuilder {
    fn register_bsdf<C: BsdfComponent>(&mut self, name: &'static str) -> &mut Self {
        self.register_component::<C>(name);
        self.register(
            "bsdf",
            name,
            BsdfKind {
                component: name,
                count: count::<C>,
                build: build_from::<C>,
            },
        )
    }
}

/// The local reflection of `w` about the normal.
#[inline]
#[must_use]
pub fn reflect(w: DVec3) -> DVec3 {
    DVec3::new(-w.x, -w.y, w.z)
}
