//! The plugin-facing texture interface.

use crate::{Rgb, SurfaceHit};

/// A colour as a function of the surface point. One required method.
pub trait Texture: Send + Sync + 'static {
    /// The colour at `hit` (linear; no gamma anywhere in the legacy model).
    fn eval(&self, hit: &SurfaceHit) -> Rgb;
}
