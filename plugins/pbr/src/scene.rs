//! `pbr-scene`: every object's BSDF and emitter, the environment, and the integrator's
//! settings, gathered once per frame into [`PbrScene`] for the `path` stage.

use std::sync::Arc;

use hecs::{Entity, World};
use raystage_core::validate::Invalid;
use raystage_core::{Rgb, Validate};
use raystage_engine::{
    Phase, Resource, SceneSource, SceneTables, Stage, StageContext, StageError, StageExt,
    integrator_is,
};
use raystage_shapes::mesh::PlacedMeshes;
use serde::{Deserialize, Serialize};

use crate::bsdf::diffuse::DiffuseBsdf;
use crate::bsdf::twosided::{TwoSided, TwoSidedBsdf};
use crate::bsdf::{Bsdf, BsdfKind, BuildContext};
use crate::emitter::surface::{SphereSurface, SurfaceSampler, TriangleSurface};
use crate::emitter::{Emitter, EmitterContext, EmitterKind, EmitterType};
use crate::texture::{ColorSource, TextureCache};

/// The `path` integrator's settings component (an entity of its own; defaults when absent):
/// Mitsuba's `max_depth` (1: emitters seen directly, 2: direct light, -1: unbounded) and
/// `rr_depth` (the depth from which Russian roulette may end a path).
///
/// ```ron
/// { "PathIntegrator": (max_depth: 8, rr_depth: 5) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathIntegrator {
    /// Longest path in segments; -1 for no limit.
    pub max_depth: i32,
    /// First depth at which Russian roulette applies (>= 1).
    pub rr_depth: u32,
    /// Do not show emitters (and the environment) to camera rays.
    pub hide_emitters: bool,
}

impl Default for PathIntegrator {
    fn default() -> Self {
        Self {
            max_depth: -1,
            rr_depth: 5,
            hide_emitters: false,
        }
    }
}

impl Validate for PathIntegrator {
    fn validate(&self) -> Result<(), Invalid> {
        if self.max_depth < -1 || self.max_depth == 0 {
            return Err(Invalid::field(
                "max_depth",
                format!(
                    "max_depth must be -1 (unbounded) or >= 1, got {}",
                    self.max_depth
                ),
            ));
        }
        if self.rr_depth == 0 {
            return Err(Invalid::field("rr_depth", "rr_depth must be >= 1"));
        }
        Ok(())
    }
}

/// Marks "no emitter" in [`PbrScene::emitter_of`].
pub const NO_EMITTER: u32 = u32::MAX;

/// What the `path` stage reads per hit.
pub struct PbrScene {
    /// BSDFs; slot 0 is the default (diffuse 0.5, Mitsuba's default) for objects without one
    /// (emitting objects without one get black, as in Mitsuba).
    pub bsdfs: Vec<Arc<dyn Bsdf>>,
    /// BSDF slot of every object id.
    pub bsdf_of: Vec<u32>,
    /// Every emitter (surface, environment and delta).
    pub emitters: Vec<Arc<dyn Emitter>>,
    /// Emitter of every object id, or [`NO_EMITTER`].
    pub emitter_of: Vec<u32>,
    /// The environment emitter, if any.
    pub environment: Option<u32>,
    /// Integrator settings.
    pub settings: PathIntegrator,
}

impl Resource for PbrScene {}

impl PbrScene {
    /// The BSDF of object `object`.
    #[inline]
    #[must_use]
    pub fn bsdf(&self, object: u32) -> &dyn Bsdf {
        &*self.bsdfs[self.bsdf_of[object as usize] as usize]
    }

    /// The emitter of object `object`, if it has one.
    #[inline]
    #[must_use]
    pub fn emitter(&self, object: u32) -> Option<&dyn Emitter> {
        match self.emitter_of[object as usize] {
            NO_EMITTER => None,
            i => Some(&*self.emitters[i as usize]),
        }
    }
}

/// A surface sampler a shape plugin registers for its component (area emitters on it).
#[derive(Clone, Copy)]
pub struct SurfaceSamplerKind {
    /// The entity's sampler if it has the shape's component.
    pub build: SamplerFn,
}

/// [`SurfaceSamplerKind::build`]: `None` without the shape's component.
pub type SamplerFn = fn(&World, Entity) -> Option<Result<Arc<dyn SurfaceSampler>, String>>;

fn sphere_sampler(world: &World, e: Entity) -> Option<Result<Arc<dyn SurfaceSampler>, String>> {
    let s = world.get::<&raystage_shapes::Sphere>(e).ok()?;
    Some(Ok(Arc::new(SphereSurface {
        center: s.center,
        radius: s.radius,
        flip: false,
    })))
}

/// The registration of the sphere's sampler (the pbr plugin's own).
pub(crate) const SPHERE_SAMPLER: SurfaceSamplerKind = SurfaceSamplerKind {
    build: sphere_sampler,
};

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::world("pbr-scene", Phase::Accelerate, run)
        .about("every object's BSDF and emitter, the environment, the path settings")
        .requires(integrator_is(crate::NAME))
        .needs::<SceneTables>()
        .reads::<SceneSource>()
        .reads::<PlacedMeshes>()
        .reads::<crate::emitter::envmap::EnvMapTables>()
        .writes::<PbrScene>()
        .details(details)
}

/// What the plan says the scene needs: BSDF and emitter kinds present, and what that turns
/// on in the integrator (emitter sampling, the environment).
fn details(p: &raystage_engine::PlanInput<'_>) -> Vec<String> {
    let list = |counts: Vec<(&str, usize)>| {
        let parts: Vec<String> = counts
            .into_iter()
            .filter(|(_, n)| *n > 0)
            .map(|(name, n)| format!("{name} x{n}"))
            .collect();
        if parts.is_empty() {
            "none".to_string()
        } else {
            parts.join(", ")
        }
    };
    let bsdfs = p
        .registries
        .get::<BsdfKind>()
        .map(|r| {
            r.iter()
                .map(|e| (e.value.component, (e.value.count)(p.world)))
                .collect()
        })
        .unwrap_or_default();
    let emitters: Vec<(&str, usize)> = p
        .registries
        .get::<EmitterType>()
        .map(|r| {
            r.iter()
                .map(|e| (e.value.component, (e.value.count)(p.world)))
                .collect()
        })
        .unwrap_or_default();
    let total: usize = emitters.iter().map(|e| e.1).sum();
    vec![
        format!(
            "BSDFs: {} (objects without one: diffuse 0.5; emitters without one: black)",
            list(bsdfs)
        ),
        format!(
            "emitters: {}{}",
            list(emitters),
            if total == 0 {
                ": no emitter sampling, the image is black"
            } else {
                ""
            }
        ),
    ]
}

fn entity_error(world: &World, e: Entity, what: &str, message: &str) -> StageError {
    let name = world
        .get::<&raystage_core::Name>(e)
        .map(|n| format!(" `{}`", n.0))
        .unwrap_or_default();
    StageError::new(format!("{what} of entity{name}: {message}"))
}

fn run(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    if let (raystage_core::SampleMethod::Uniform, Some(n)) =
        (cx.settings.sample_method, cx.settings.samples)
    {
        return Err(StageError::new(format!(
            "settings: samples: {n} takes random sample positions (sample_method: Random); the \
             Uniform grid takes supersample x supersample samples and ignores `samples`"
        )));
    }
    let source = cx
        .resources
        .get::<SceneSource>()
        .cloned()
        .unwrap_or_default();
    let mut textures = TextureCache::new(source);
    let tables = cx.resources.need::<SceneTables>();
    let placed = cx.resources.get::<PlacedMeshes>();
    let world = cx.world;
    let bsdf_kinds: Vec<BsdfKind> = cx
        .registries
        .get::<BsdfKind>()
        .map(|r| r.iter().map(|e| e.value).collect())
        .unwrap_or_default();
    let emitter_kinds: Vec<EmitterType> = cx
        .registries
        .get::<EmitterType>()
        .map(|r| r.iter().map(|e| e.value).collect())
        .unwrap_or_default();
    let mut samplers: Vec<SurfaceSamplerKind> = cx
        .registries
        .get::<SurfaceSamplerKind>()
        .map(|r| r.iter().map(|e| e.value).collect())
        .unwrap_or_default();
    samplers.push(SPHERE_SAMPLER);

    let n = tables.object_count();
    let default: Arc<dyn Bsdf> = Arc::new(DiffuseBsdf::new(ColorSource::Constant(Rgb::splat(0.5))));
    let black: Arc<dyn Bsdf> = Arc::new(DiffuseBsdf::new(ColorSource::Constant(Rgb::ZERO)));
    let mut scene = PbrScene {
        bsdfs: vec![default],
        bsdf_of: vec![0; n],
        emitters: Vec::new(),
        emitter_of: vec![NO_EMITTER; n],
        environment: None,
        settings: PathIntegrator::default(),
    };
    let mut settings_seen = 0;
    for object in 0..n as u32 {
        let e = tables.entity(object);
        if let Ok(s) = world.get::<&PathIntegrator>(e) {
            scene.settings = *s;
            settings_seen += 1;
        }
        // The BSDF: at most one kind per entity.
        let mut found: Option<(&str, Arc<dyn Bsdf>)> = None;
        for kind in &bsdf_kinds {
            let mut bcx = BuildContext {
                textures: &mut textures,
            };
            if let Some(b) = (kind.build)(world, e, &mut bcx) {
                let b = b.map_err(|m| entity_error(world, e, kind.component, &m))?;
                if let Some((first, _)) = &found {
                    return Err(entity_error(
                        world,
                        e,
                        "BSDF",
                        &format!(
                            "two BSDF components ({first} and {}); an entity has one",
                            kind.component
                        ),
                    ));
                }
                found = Some((kind.component, b));
            }
        }
        let two_sided = world.get::<&TwoSided>(e).is_ok();
        let emits = emitter_kinds.iter().any(|k| (k.present)(world, e));
        if found.is_none() && emits {
            // Mitsuba's default for an emitting shape without a BSDF: black (it only emits).
            found = Some(("", Arc::clone(&black)));
        }
        if let Some((_, b)) = found {
            let b = if two_sided {
                Arc::new(TwoSidedBsdf::new(b)) as Arc<dyn Bsdf>
            } else {
                b
            };
            scene.bsdfs.push(b);
            scene.bsdf_of[object as usize] = (scene.bsdfs.len() - 1) as u32;
        } else if two_sided {
            return Err(entity_error(
                world,
                e,
                "TwoSided",
                "TwoSided needs a BSDF component on the same entity",
            ));
        }
        // The emitter.
        let Some(kind) = emitter_kinds.iter().find(|k| (k.present)(world, e)) else {
            continue;
        };
        let surface = match placed.and_then(|p| p.0.get(&object)) {
            Some(m) => TriangleSurface::new(m.triangles(), true)
                .map(|t| Arc::new(t) as Arc<dyn SurfaceSampler>),
            None => samplers
                .iter()
                .find_map(|s| (s.build)(world, e))
                .transpose()
                .map_err(|m| entity_error(world, e, "surface sampler", &m))?,
        };
        let mut ecx = EmitterContext {
            world,
            entity: e,
            object,
            surface,
            textures: &mut textures,
            resources: &cx.resources,
        };
        let emitter = (kind.build)(&mut ecx)
            .expect("present")
            .map_err(|m| entity_error(world, e, kind.component, &m))?;
        let index = scene.emitters.len() as u32;
        match emitter.kind() {
            EmitterKind::Surface => scene.emitter_of[object as usize] = index,
            EmitterKind::Environment => {
                if scene.environment.is_some() {
                    return Err(entity_error(
                        world,
                        e,
                        kind.component,
                        "a scene has at most one environment emitter",
                    ));
                }
                scene.environment = Some(index);
            }
            EmitterKind::Delta => {}
        }
        scene.emitters.push(emitter);
    }
    if settings_seen > 1 {
        return Err(StageError::new(format!(
            "the scene has {settings_seen} PathIntegrator components; at most one"
        )));
    }
    cx.resources.insert(scene);
    Ok(())
}
