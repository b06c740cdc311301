//! The camera: the legacy pinhole (eye, view direction, zoom; z up, no roll) or a
//! conventional perspective camera (look-at frame, field of view in degrees).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::Ray;

/// Camera component, in one of two forms.
///
/// The legacy form: an eye, a **view direction** (not a look-at point) and a zoom. The image
/// plane sits at distance 1 along `direction`, `1 / zoom` units wide (zoom 1 is a 53.13
/// degree horizontal field of view); z is up and the camera has no roll.
///
/// ```ron
/// { "Camera": (origin: (2, -6, 2), direction: (-0.5, 1, 0), zoom: 1) }
/// ```
///
/// The conventional form (Mitsuba's `perspective` sensor): a look-at frame and a field of
/// view in degrees along `fov_axis` (`X`, the default, `Y`, `Smaller`, `Larger` or
/// `Diagonal` of the image).
///
/// ```ron
/// { "Camera": (look_at: (origin: (0, -5, 1), target: (0, 0, 1), up: (0, 0, 1)), fov: 40) }
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Eye position (legacy form).
    #[serde(default)]
    pub origin: DVec3,
    /// View direction (legacy form); any length, not parallel to the z axis.
    #[serde(default)]
    pub direction: Option<DVec3>,
    /// Image plane width is `1 / zoom` (legacy form); must be > 0.
    #[serde(default = "one")]
    pub zoom: f64,
    /// Eye, target and up (conventional form).
    #[serde(default)]
    pub look_at: Option<LookAt>,
    /// Field of view in degrees along `fov_axis`, in (0, 180) (conventional form).
    #[serde(default)]
    pub fov: Option<f64>,
    /// Which image extent `fov` spans.
    #[serde(default)]
    pub fov_axis: FovAxis,
}

/// The fields of each form as scene files write them (optional values bare).
#[derive(Serialize)]
#[serde(rename = "Camera")]
struct LegacyForm {
    origin: DVec3,
    direction: DVec3,
    zoom: f64,
}

#[derive(Serialize)]
#[serde(rename = "Camera")]
struct LookAtForm {
    look_at: LookAt,
    fov: f64,
    #[serde(skip_serializing_if = "FovAxis::is_default")]
    fov_axis: FovAxis,
}

impl Serialize for Camera {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match (self.direction, self.look_at, self.fov) {
            (_, Some(look_at), Some(fov)) => LookAtForm {
                look_at,
                fov,
                fov_axis: self.fov_axis,
            }
            .serialize(s),
            (direction, _, _) => LegacyForm {
                origin: self.origin,
                direction: direction.unwrap_or_default(),
                zoom: self.zoom,
            }
            .serialize(s),
        }
    }
}

/// A look-at frame: the camera at `origin` looks at `target`, `up` is the image's up.
///
/// ```ron
/// look_at: (origin: (0, 0, 3.9), target: (0, 0, 0), up: (0, 1, 0))
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LookAt {
    /// Eye.
    pub origin: DVec3,
    /// A point on the view axis.
    pub target: DVec3,
    /// Up hint; not parallel to `target - origin`.
    pub up: DVec3,
}

/// The image extent a field of view spans (Mitsuba's `fov_axis`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum FovAxis {
    /// The width.
    #[default]
    X,
    /// The height.
    Y,
    /// The shorter side.
    Smaller,
    /// The longer side.
    Larger,
    /// The diagonal.
    Diagonal,
}

impl FovAxis {
    #[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if signature
    fn is_default(&self) -> bool {
        *self == Self::X
    }

    /// The extent in pixels of a `width x height` image along the axis.
    #[must_use]
    pub fn extent(self, width: u32, height: u32) -> f64 {
        let (w, h) = (f64::from(width), f64::from(height));
        match self {
            Self::X => w,
            Self::Y => h,
            Self::Smaller => w.min(h),
            Self::Larger => w.max(h),
            Self::Diagonal => w.hypot(h),
        }
    }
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
    /// Neither or both of the two forms (`direction` or `look_at` with `fov`).
    Form,
    /// `look_at` is not finite, its target is its origin, or up is parallel to the view.
    LookAt,
    /// `fov` is not in (0, 180) degrees.
    Fov,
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
            Self::Form => {
                "a camera has either `direction` (and `origin`, `zoom`: the legacy form) or \
                 `look_at` and `fov` (degrees), not both and not neither"
            }
            Self::LookAt => {
                "camera look_at must be finite, its target must differ from its origin and \
                 up must not be parallel to the view direction"
            }
            Self::Fov => "camera fov must be in (0, 180) degrees",
        })
    }
}

impl std::error::Error for CameraError {}

/// The camera's image-plane frame for a given image size.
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
    /// World units per pixel on the plane at distance 1.
    pub scale: f64,
    /// Half the image size in pixels.
    pub half: (f64, f64),
}

impl Camera {
    /// A legacy-form camera.
    #[must_use]
    pub fn legacy(origin: DVec3, direction: DVec3, zoom: f64) -> Self {
        Self {
            origin,
            direction: Some(direction),
            zoom,
            ..Self::default()
        }
    }

    /// A conventional camera: `fov` degrees along `fov_axis`.
    #[must_use]
    pub fn look_at(look_at: LookAt, fov: f64, fov_axis: FovAxis) -> Self {
        Self {
            zoom: 1.0,
            look_at: Some(look_at),
            fov: Some(fov),
            fov_axis,
            ..Self::default()
        }
    }

    /// The image-plane frame for a `width x height` image, or why there is none.
    pub fn try_basis(&self, width: u32, height: u32) -> Result<CameraBasis, CameraError> {
        let half = (f64::from(width) / 2.0, f64::from(height) / 2.0);
        match (self.direction, self.look_at, self.fov) {
            (Some(direction), None, None) => self.legacy_basis(direction, width, half),
            (None, Some(l), Some(fov)) => {
                if !(fov.is_finite() && fov > 0.0 && fov < 180.0) {
                    return Err(CameraError::Fov);
                }
                if !(l.origin.is_finite() && l.target.is_finite() && l.up.is_finite()) {
                    return Err(CameraError::LookAt);
                }
                let w = (l.target - l.origin)
                    .try_normalize()
                    .ok_or(CameraError::LookAt)?;
                let u = l.up.cross(w).try_normalize().ok_or(CameraError::LookAt)?;
                let v = w.cross(u);
                let extent = self.fov_axis.extent(width, height);
                Ok(CameraBasis {
                    eye: l.origin,
                    center: l.origin + w,
                    u,
                    v,
                    scale: 2.0 * (fov.to_radians() / 2.0).tan() / extent,
                    half,
                })
            }
            _ => Err(CameraError::Form),
        }
    }

    fn legacy_basis(
        &self,
        direction: DVec3,
        width: u32,
        half: (f64, f64),
    ) -> Result<CameraBasis, CameraError> {
        if !self.origin.is_finite() {
            return Err(CameraError::Origin);
        }
        if !(self.zoom.is_finite() && self.zoom > 0.0) {
            return Err(CameraError::Zoom);
        }
        let w = direction.try_normalize().ok_or(CameraError::Direction)?;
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
            half,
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
                CameraError::Direction | CameraError::Form => "direction",
                CameraError::Zoom => "zoom",
                CameraError::Origin => "origin",
                CameraError::LookAt => "look_at",
                CameraError::Fov => "fov",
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
        let cam = Camera::legacy(DVec3::ZERO, DVec3::new(0.0, 2.0, 0.0), 1.0);
        let b = cam.try_basis(640, 480).unwrap();
        let r = b.ray(320.0, 240.0);
        assert!((r.dir - DVec3::Y).length() < 1e-12);
        // Left edge of the image points to the viewer's left (u = -x when looking along +y).
        assert!(b.ray(0.0, 240.0).dir.x < 0.0);
        assert!(b.ray(320.0, 0.0).dir.z > 0.0, "row 0 is the top");
    }

    #[test]
    fn look_at_fov_spans_the_chosen_axis() {
        let l = LookAt {
            origin: DVec3::new(0.0, 0.0, 3.9),
            target: DVec3::ZERO,
            up: DVec3::Y,
        };
        let cam = Camera::look_at(l, 90.0, FovAxis::Y);
        let b = cam.try_basis(200, 100).unwrap();
        // The top edge of the image is 45 degrees above the axis.
        let top = b.ray(100.0, 0.0).dir.normalize();
        assert!((top.dot(-DVec3::Z) - 0.5f64.sqrt()).abs() < 1e-12, "{top}");
        assert!(top.y > 0.0);
        // Image x grows to the viewer's right: world +x when looking down -z with y up.
        assert!(b.ray(200.0, 50.0).dir.x > 0.0);
        let wide = Camera::look_at(l, 90.0, FovAxis::Larger)
            .try_basis(200, 100)
            .unwrap();
        assert!((wide.scale - b.scale / 2.0).abs() < 1e-15);
    }

    #[test]
    fn one_form_only() {
        let mut cam = Camera::legacy(DVec3::ZERO, DVec3::Y, 1.0);
        cam.fov = Some(40.0);
        assert_eq!(cam.try_basis(4, 4), Err(CameraError::Form));
        assert_eq!(Camera::default().try_basis(4, 4), Err(CameraError::Form));
        let l = LookAt {
            origin: DVec3::ZERO,
            target: DVec3::Y,
            up: DVec3::Y,
        };
        assert_eq!(
            Camera::look_at(l, 40.0, FovAxis::X).try_basis(4, 4),
            Err(CameraError::LookAt)
        );
        let l = LookAt { up: DVec3::Z, ..l };
        assert_eq!(
            Camera::look_at(l, 180.0, FovAxis::X).try_basis(4, 4),
            Err(CameraError::Fov)
        );
    }

    #[test]
    fn degenerate_cameras_are_errors() {
        for d in [DVec3::ZERO, DVec3::Z, -DVec3::Z * 3.0, DVec3::NAN] {
            let cam = Camera::legacy(DVec3::ZERO, d, 1.0);
            assert_eq!(cam.try_basis(4, 4), Err(CameraError::Direction));
        }
        let cam = Camera::legacy(DVec3::ZERO, DVec3::Y, 0.0);
        assert_eq!(cam.try_basis(4, 4), Err(CameraError::Zoom));
    }
}
