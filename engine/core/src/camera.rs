//! The legacy pinhole camera (z up, right-handed, no roll).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::Ray;

/// Camera component: an eye, a **view direction** (not a look-at point) and a zoom.
///
/// The image plane sits at distance 1 along `direction`, `1 / zoom` units wide (zoom 1 is a
/// 53.13 degree horizontal field of view).
///
/// ```ron
/// { "Camera": (origin: (2, -6, 2), direction: (-0.5, 1, 0), zoom: 1) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Eye position.
    #[serde(default)]
    pub origin: DVec3,
    /// View direction; any length, not parallel to the z axis.
    pub direction: DVec3,
    /// Image plane width is `1 / zoom`; must be > 0.
    #[serde(default = "one")]
    pub zoom: f64,
}

fn one() -> f64 {
    1.0
}

/// Why a camera has no usable basis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraError {
    /// Direction is zero, non-finite, or parallel to the z axis (the basis is undefined there).
    Direction,
    /// Zoom is not a positive finite number.
    Zoom,
    /// Origin is not finite.
    Origin,
}

impl std::fmt::Display for CameraError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Direction => {
                "camera direction must be finite, non-zero and not parallel to the z axis \
                 (the camera has no roll: its 'left' is horizontal)"
            }
            Self::Zoom => "camera zoom must be a finite number > 0",
            Self::Origin => "camera origin must be finite",
        })
    }
}

impl std::error::Error for CameraError {}

/// The camera's image-plane frame for a given image width (legacy section 4.1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraBasis {
    /// Eye.
    pub eye: DVec3,
    /// Image-plane centre `eye + w`.
    pub center: DVec3,
    /// Points to the viewer's left.
    pub u: DVec3,
    /// Points up.
    pub v: DVec3,
    /// World units per pixel: `1 / (width * zoom)`.
    pub scale: f64,
    /// Half the image size in pixels.
    pub half: (f64, f64),
}

impl Camera {
    /// The image-plane frame for a `width x height` image, or why there is none.
    pub fn try_basis(&self, width: u32, height: u32) -> Result<CameraBasis, CameraError> {
        if !self.origin.is_finite() {
            return Err(CameraError::Origin);
        }
        if !(self.zoom.is_finite() && self.zoom > 0.0) {
            return Err(CameraError::Zoom);
        }
        let w = self
            .direction
            .try_normalize()
            .ok_or(CameraError::Direction)?;
        let u = DVec3::new(-w.y, w.x, 0.0)
            .try_normalize()
            .ok_or(CameraError::Direction)?;
        let v = w.cross(u).try_normalize().ok_or(CameraError::Direction)?;
        Ok(CameraBasis {
            eye: self.origin,
            center: self.origin + w,
            u,
            v,
            scale: 1.0 / (f64::from(width) * self.zoom),
            half: (f64::from(width) / 2.0, f64::from(height) / 2.0),
        })
    }
}

impl CameraBasis {
    /// The ray through image position (`sx`, `sy`) in pixels (row 0 at the top). The direction is
    /// `A - eye`, deliberately not normalised.
    #[inline]
    #[must_use]
    pub fn ray(&self, sx: f64, sy: f64) -> Ray {
        let a = self.center
            - (sx - self.half.0) * self.scale * self.u
            - (sy - self.half.1) * self.scale * self.v;
        Ray::new(self.eye, a - self.eye)
    }
}

impl crate::Validate for Camera {
    fn validate(&self) -> Result<(), crate::Invalid> {
        use crate::validate::InField;
        crate::validate::check_point("camera origin", self.origin).in_field("origin")?;
        self.try_basis(1, 1).map(|_| ()).map_err(|e| {
            let field = match e {
                CameraError::Direction => "direction",
                CameraError::Zoom => "zoom",
                CameraError::Origin => "origin",
            };
            crate::Invalid::field(field, e.to_string())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_looks_along_direction() {
        let cam = Camera {
            origin: DVec3::ZERO,
            direction: DVec3::new(0.0, 2.0, 0.0),
            zoom: 1.0,
        };
        let b = cam.try_basis(640, 480).unwrap();
        let r = b.ray(320.0, 240.0);
        assert!((r.dir - DVec3::Y).length() < 1e-12);
        // Left edge of the image points to the viewer's left (u = -x when looking along +y).
        assert!(b.ray(0.0, 240.0).dir.x < 0.0);
        assert!(b.ray(320.0, 0.0).dir.z > 0.0, "row 0 is the top");
    }

    #[test]
    fn degenerate_cameras_are_errors() {
        for d in [DVec3::ZERO, DVec3::Z, -DVec3::Z * 3.0, DVec3::NAN] {
            let cam = Camera {
                origin: DVec3::ZERO,
                direction: d,
                zoom: 1.0,
            };
            assert_eq!(cam.try_basis(4, 4), Err(CameraError::Direction));
        }
        let cam = Camera {
            origin: DVec3::ZERO,
            direction: DVec3::Y,
            zoom: 0.0,
        };
        assert_eq!(cam.try_basis(4, 4), Err(CameraError::Zoom));
    }
}
