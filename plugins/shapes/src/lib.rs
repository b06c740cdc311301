//! Built-in shapes, each registered by its own plugin.
//!
//! | component | plugin | stage |
//! |---|---|---|
//! | `Sphere` | [`SpherePlugin`] | `gather-spheres` |
//! | `Plane` | [`PlanePlugin`] | `gather-planes` |

pub mod plane;
pub mod sphere;

pub use plane::{Plane, PlanePlugin};
pub use sphere::{Sphere, SpherePlugin};
