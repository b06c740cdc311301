//! A torus shape for raystage, added as a plugin: one crate, one registration line.
//!
//! | component | plugin | stage |
//! |---|---|---|
//! | `Torus` | [`TorusPlugin`] | `gather-tori` |
//!
//! The ray-torus intersection is a quartic. It is solved by real-root isolation (the roots of
//! the derivatives split the ray into monotone pieces) on a well-conditioned frame, with the
//! sign test done on the torus's signed distance instead of the expanded polynomial; see
//! [`torus`] for the method and its error.

pub mod plugin;
pub mod roots;
pub mod torus;

pub use plugin::TorusPlugin;
pub use torus::Torus;
