//! Bounding volume hierarchies for raystage.
//!
//! - [`TriangleBvh`]: an 8-wide SAH BVH over an indexed f32 triangle mesh with a
//!   watertight triangle test (robustness.md B.3) and a robust slab test (B.5).
//! - [`Bvh`]: a SAH BVH over boxes with 4-wide SSE nodes, traversed with a closure (top level).
//! - [`rayfile`]: the `RAYS` / `HITS` files of `raybench.py`.
//! - [`bench`](mod@bench): the ray-casting benchmark driver and a minimal OBJ reader.
//!
//! Conventions: rays are `origin + t * dir` with `dir` of any non-zero length;
//! queries report hits with `0 < t <= t_max` only (no user `t_min`; "t > 0" is
//! decided by the watertight test's conservative error bound, so a hit can be
//! rejected only when it is within rounding error of the origin). Rays with a
//! non-finite component, a zero direction or `!(t_max > 0)` never hit.

mod aabb;
pub mod bench;
mod build;
mod node;
mod ray;
pub mod rayfile;
mod stats;
mod top_level;
mod traverse;
mod triangle;

pub use aabb::Aabb;
pub use build::MAX_DEPTH;
pub use node::{BuildError, TriangleBvh};
pub use ray::Ray;
pub use stats::BvhStats;
pub use top_level::{Bvh, TopLevelStats};
pub use traverse::{TraversalCounters, TriHit};
pub use triangle::{intersect_triangle, triangle_is_valid};
