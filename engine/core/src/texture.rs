//! The plugin-facing texture interface.

use crate::{LANES, LaneMask, Lanes3, Rgb, SurfaceHit, SurfaceLanes};

/// A colour as a function of the surface point. One required method.
pub trait Texture: Send + Sync + 'static {
    /// The colour at `hit` (linear; no gamma anywhere in the legacy model).
    fn eval(&self, hit: &SurfaceHit) -> Rgb;

    /// [`Texture::eval`] of every lane `l` with `lanes[l]`, into lane `l` of `out` (the
    /// others are left as they were). Override to evaluate the lanes in SIMD.
    fn eval_lanes(&self, s: &SurfaceLanes, lanes: &LaneMask, out: &mut Lanes3) {
        for l in 0..LANES {
            if lanes[l] {
                let c = self.eval(&s.get(l));
                (out[0][l], out[1][l], out[2][l]) = (c.x, c.y, c.z);
            }
        }
    }
}
