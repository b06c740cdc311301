//! The vocabulary every raystage crate shares: plain data, no ECS, testable alone.
//!
//! - geometry: [`Ray`], [`Aabb`], robust float helpers in [`float`];
//! - what a shape reports: [`ShapeHit`] (cheap, per candidate) and [`SurfaceHit`] (full, once per
//!   closest hit);
//! - the plugin-facing traits [`ShapeSet`] and [`Texture`];
//! - the engine's own components: [`Camera`], [`Name`] and the per-scene [`RenderSettings`]
//!   (the legacy model's `Light` and `Surface` belong to its plugin, `raystage-legacy-shading`);
//! - deterministic random numbers keyed by (seed, pixel, sample, dimension): [`SampleStream`];
//! - the machinery of fast loops: one run-time instruction-set choice ([`simd`]) and one
//!   huge-page array ([`PageBuf`]).

pub mod aabb;
pub mod bundle;
pub mod camera;
pub mod float;
pub mod hit;
pub mod name;
pub mod named_materials;
pub mod pages;
pub mod ray;
pub mod sampler;
pub mod sampling;
pub mod settings;
pub mod shape;
pub mod simd;
pub mod snippet;
pub mod texture;
pub mod transform;
pub mod validate;

pub use aabb::Aabb;
pub use bundle::{DirBox, LANES, LaneMask, Lanes3, RayBundle, RayPacket};
pub use camera::{Camera, CameraBasis, FovAxis, LookAt};
pub use glam::{DVec2, DVec3};
pub use hit::{ShapeHit, SurfaceHit, SurfaceLanes, UvKind};
pub use name::Name;
pub use pages::{PageBuf, ZeroBits};
pub use ray::Ray;
pub use sampler::{Randomisation, SampleSet, Sampler, SamplerKind};
pub use sampling::SampleStream;
pub use settings::{FilmTransfer, Occlusion, RenderSettings, SampleMethod};
pub use shape::{BundleHits, LaneHits, SceneHit, Shape, ShapeSet, ShapeTable, TraversalCost};
pub use texture::Texture;
pub use transform::{Transform, TransformStep};
pub use validate::{InField, Invalid, Validate};

/// Linear RGB colour. Values outside [0, 1] are legal until output (the legacy sky leaves it).
pub type Rgb = DVec3;
