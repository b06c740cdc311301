//! Rays and the per-ray data precomputed once before traversal.

use glam::Vec3;

/// A ray `origin + t * dir`. `dir` need not be unit length; `t` is in units of `dir`.
///
/// Convention for every query in this crate: a hit is reported only for
/// `0 < t <= t_max` (strictly in front of the origin, with the triangle test's
/// conservative error bound deciding "in front"; there is no user `t_min`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Start point.
    pub origin: Vec3,
    /// Direction (any non-zero length).
    pub dir: Vec3,
}

impl Ray {
    /// A ray from `origin` along `dir`.
    #[inline]
    #[must_use]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Self { origin, dir }
    }

    /// The point at parameter `t`.
    #[inline]
    #[must_use]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }

    /// True when the ray can be traversed: finite origin and direction, a non-zero
    /// direction and `t_max > 0` (false for NaN `t_max`). Rejecting invalid rays up
    /// front avoids the NaN-visits-every-node cliff (robustness.md case 30).
    #[inline]
    #[must_use]
    pub fn is_valid(&self, t_max: f32) -> bool {
        self.origin.is_finite()
            && self.dir.is_finite()
            && self.dir.cmpne(Vec3::ZERO).any()
            && t_max > 0.0
    }
}

/// Half an ulp at 1.0 (pbrt's `MachineEpsilon`).
pub(crate) const MACH_EPS: f32 = f32::EPSILON * 0.5;

/// pbrt's γ(n) = nε / (1 − nε), a bound on the relative error of n roundings.
#[inline]
#[must_use]
pub(crate) const fn gamma(n: i32) -> f32 {
    let ne = n as f32 * MACH_EPS;
    ne / (1.0 - ne)
}

/// Per-ray data for the slab test and the watertight triangle test.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PreparedRay {
    pub org: Vec3,
    /// `1 / dir` (±inf for ±0 components).
    pub inv: Vec3,
    /// `inv * (1 + 2γ(4))`: the conservative far-distance scale folded into the
    /// reciprocal (γ(4) instead of pbrt's γ(3) pays for the extra rounding).
    pub inv_far: Vec3,
    /// Index (0..6) of the near plane per axis into `[min_x, max_x, min_y, ...]`,
    /// chosen by the sign bit of `inv` so that +0 and −0 agree (robustness.md B.5).
    pub near: [u8; 3],
    /// Index of the far plane per axis.
    pub far: [u8; 3],
    /// True when every component of `inv` is finite (no zero direction
    /// component): then no slab distance can be NaN, and the slab test may
    /// combine its three axes in any order (see `node_test_avx2`).
    pub inv_finite: bool,
    /// Shear constants of the watertight test (dominant axis `kz`).
    pub sx: f32,
    pub sy: f32,
    pub sz: f32,
    pub kz: u8,
    /// `[kx, ky, kz]`: the axes that the watertight test maps to x, y and z.
    pub perm: [u8; 3],
    /// The origin in that order, `[org[kx], org[ky], org[kz]]`.
    pub org_perm: [f32; 3],
}

impl PreparedRay {
    /// Precomputes; the caller has checked [`Ray::is_valid`]. Always inlined,
    /// so that each traversal copy compiles it with its own instruction set
    /// (the AVX-512 copy called a baseline-compiled copy otherwise).
    #[inline(always)]
    pub fn new(ray: &Ray) -> Self {
        let d = ray.dir;
        let inv = d.recip();
        let inv_far = inv * (1.0 + 2.0 * gamma(4));
        let neg = [
            inv.x.is_sign_negative(),
            inv.y.is_sign_negative(),
            inv.z.is_sign_negative(),
        ];
        let near = [neg[0] as u8, 2 + neg[1] as u8, 4 + neg[2] as u8];
        let far = [1 - neg[0] as u8, 3 - neg[1] as u8, 5 - neg[2] as u8];
        let a = d.abs();
        let kz: usize = if a.x > a.y {
            if a.x > a.z { 0 } else { 2 }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let kx = (kz + 1) % 3;
        let ky = (kx + 1) % 3;
        let dz = d[kz];
        Self {
            org: ray.origin,
            inv,
            inv_far,
            near,
            far,
            inv_finite: inv.is_finite(),
            sx: -d[kx] / dz,
            sy: -d[ky] / dz,
            sz: 1.0 / dz,
            kz: kz as u8,
            perm: [kx as u8, ky as u8, kz as u8],
            org_perm: [ray.origin[kx], ray.origin[ky], ray.origin[kz]],
        }
    }
}
