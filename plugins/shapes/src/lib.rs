//! Built-in shapes, each registered by its own plugin.
//!
//! | component | plugin | stage |
//! |---|---|---|
//! | `Sphere` | [`SpherePlugin`] | `gather-spheres` |
//! | `Plane` | [`PlanePlugin`] | `gather-planes` |
//! | `Triangle` | [`TrianglePlugin`] | `gather-triangles` |
//! | `Polygon` | [`PolygonPlugin`] | `gather-polygons` |
//! | `Mesh` | [`MeshPlugin`] | `gather-meshes` |
//! | `Rectangle`, `Cube` | [`BuiltinMeshPlugin`] | `gather-builtin-meshes` |

pub mod builtin_mesh;
pub mod mesh;
pub mod plane;
pub mod polygon;
pub mod sphere;
pub mod triangle;

pub use builtin_mesh::{BuiltinMeshPlugin, Cube, Rectangle};
pub use mesh::{Mesh, MeshPlugin};
pub use plane::{Plane, PlanePlugin};
pub use polygon::{Polygon, PolygonPlugin};
pub use sphere::{Sphere, SpherePlugin};
pub use triangle::{Triangle, TrianglePlugin};
