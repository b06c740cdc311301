//! Object-to-world transforms written as a list of steps, the way Mitsuba's `<transform>`
//! writes them: each step applies after the ones before it.

use glam::{DAffine3, DMat3, DMat4, DVec3, DVec4};
use serde::{Deserialize, Serialize};

/// One step of a [`Transform`]. Angles are in degrees.
///
/// ```ron
/// [Scale((0.3, 0.3, 0.3)), Rotate(axis: (0, 1, 0), angle: -17), Translate((0.3, -0.7, 0.4))]
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum TransformStep {
    /// Per-axis scale (non-zero; a negative factor mirrors).
    Scale(DVec3),
    /// Rotation by `angle` degrees about `axis` (right-handed, any non-zero length).
    Rotate {
        /// Axis of rotation.
        axis: DVec3,
        /// Degrees, counter-clockwise looking down the axis.
        angle: f64,
    },
    /// Translation.
    Translate(DVec3),
    /// A 4x4 matrix, 16 numbers row by row; the last row must be `0 0 0 1` (no projection).
    Matrix(Vec<f64>),
    /// A camera or light frame: `+z` towards `target`, `+y` towards `up`, `+x` to the left.
    LookAt {
        /// Eye position (the frame's origin).
        origin: DVec3,
        /// Point looked at.
        target: DVec3,
        /// Up hint (not parallel to `target - origin`).
        up: DVec3,
    },
}

/// An affine object-to-world transform: the steps in order (`[Scale(s), Translate(t)]`
/// scales first). An empty list is the identity.
///
/// ```ron
/// to_world: [Rotate(axis: (1, 0, 0), angle: 90), Translate((0, 1, 0))]
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Transform(pub Vec<TransformStep>);

impl TransformStep {
    /// The step as an affine map, or why it is not one.
    pub fn try_affine(&self) -> Result<DAffine3, String> {
        let finite = |v: DVec3, what: &str| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("{what} must be finite, got {v}"))
            }
        };
        match self {
            Self::Scale(s) => {
                let s = finite(*s, "a scale")?;
                if s.cmpeq(DVec3::ZERO).any() {
                    return Err(format!("a scale must be non-zero on every axis, got {s}"));
                }
                Ok(DAffine3::from_scale(s))
            }
            Self::Rotate { axis, angle } => {
                let axis = finite(*axis, "a rotation axis")?
                    .try_normalize()
                    .ok_or("a rotation axis must be non-zero")?;
                if !angle.is_finite() {
                    return Err(format!("a rotation angle must be finite, got {angle}"));
                }
                Ok(DAffine3::from_axis_angle(axis, angle.to_radians()))
            }
            Self::Translate(t) => Ok(DAffine3::from_translation(finite(*t, "a translation")?)),
            Self::Matrix(m) => {
                if m.len() != 16 {
                    return Err(format!(
                        "a matrix has 16 numbers (4 rows of 4), got {}",
                        m.len()
                    ));
                }
                if m.iter().any(|v| !v.is_finite()) {
                    return Err("a matrix must have finite entries".into());
                }
                if m[12..] != [0.0, 0.0, 0.0, 1.0] {
                    return Err(format!(
                        "a matrix's last row must be 0 0 0 1 (affine), got {:?}",
                        &m[12..]
                    ));
                }
                let row = |r: usize| DVec4::new(m[4 * r], m[4 * r + 1], m[4 * r + 2], m[4 * r + 3]);
                let rows = DMat4::from_cols(row(0), row(1), row(2), row(3)).transpose();
                let a = DAffine3::from_mat4(rows);
                if a.matrix3.determinant().abs() < f64::MIN_POSITIVE {
                    return Err("a matrix must be invertible".into());
                }
                Ok(a)
            }
            Self::LookAt { origin, target, up } => {
                let origin = finite(*origin, "a look-at origin")?;
                let dir = (finite(*target, "a look-at target")? - origin)
                    .try_normalize()
                    .ok_or("a look-at target must differ from its origin")?;
                let left = finite(*up, "a look-at up")?
                    .cross(dir)
                    .try_normalize()
                    .ok_or("a look-at up must not be parallel to the view direction")?;
                let new_up = dir.cross(left);
                Ok(DAffine3::from_mat3_translation(
                    DMat3::from_cols(left, new_up, dir),
                    origin,
                ))
            }
        }
    }
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Self = Self(Vec::new());

    /// The composed map (later steps applied after earlier ones), or the first step's
    /// problem.
    pub fn try_affine(&self) -> Result<DAffine3, String> {
        let mut m = DAffine3::IDENTITY;
        for (i, step) in self.0.iter().enumerate() {
            let a = step
                .try_affine()
                .map_err(|e| format!("step {} of the transform: {e}", i + 1))?;
            m = a * m;
        }
        Ok(m)
    }

    /// The composed map; a transform that [`Transform::validate`] accepted never fails.
    #[must_use]
    pub fn affine(&self) -> DAffine3 {
        self.try_affine().unwrap_or(DAffine3::IDENTITY)
    }

    /// Checks every step and that the whole is invertible.
    pub fn validate(&self) -> Result<(), String> {
        let m = self.try_affine()?;
        let det = m.matrix3.determinant();
        if !(det.is_finite() && det.abs() > f64::MIN_POSITIVE) {
            return Err("the transform must be invertible".into());
        }
        Ok(())
    }

    /// Whether there are no steps.
    #[must_use]
    pub fn is_identity(&self) -> bool {
        self.0.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_apply_in_order() {
        let t = Transform(vec![
            TransformStep::Scale(DVec3::splat(2.0)),
            TransformStep::Translate(DVec3::new(1.0, 0.0, 0.0)),
        ]);
        let p = t.affine().transform_point3(DVec3::new(1.0, 1.0, 1.0));
        assert!((p - DVec3::new(3.0, 2.0, 2.0)).length() < 1e-12, "{p}");
    }

    #[test]
    fn rotate_is_right_handed_in_degrees() {
        let t = TransformStep::Rotate {
            axis: DVec3::X,
            angle: 90.0,
        };
        let n = t.try_affine().unwrap().transform_vector3(DVec3::Z);
        assert!((n - DVec3::new(0.0, -1.0, 0.0)).length() < 1e-12, "{n}");
    }

    #[test]
    fn matrix_is_row_major() {
        let mut m = vec![0.0; 16];
        (m[0], m[5], m[10], m[15], m[3]) = (1.0, 1.0, 1.0, 1.0, 5.0);
        let a = TransformStep::Matrix(m).try_affine().unwrap();
        assert_eq!(a.translation, DVec3::new(5.0, 0.0, 0.0));
    }

    #[test]
    fn look_at_frame_has_x_to_the_left() {
        let a = TransformStep::LookAt {
            origin: DVec3::new(0.0, 0.0, 3.9),
            target: DVec3::ZERO,
            up: DVec3::Y,
        }
        .try_affine()
        .unwrap();
        // Looking down -z with y up, the viewer's left is world -x (x = up x dir).
        assert!((a.transform_vector3(DVec3::Z) - DVec3::new(0.0, 0.0, -1.0)).length() < 1e-12);
        assert!((a.transform_vector3(DVec3::X) - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-12);
        assert!((a.transform_vector3(DVec3::Y) - DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn bad_steps_say_why() {
        assert!(
            TransformStep::Scale(DVec3::new(1.0, 0.0, 1.0))
                .try_affine()
                .unwrap_err()
                .contains("non-zero")
        );
        assert!(
            TransformStep::Matrix(vec![1.0; 15])
                .try_affine()
                .unwrap_err()
                .contains("16 numbers")
        );
        let t = Transform(vec![TransformStep::Rotate {
            axis: DVec3::ZERO,
            angle: 1.0,
        }]);
        assert!(t.validate().unwrap_err().contains("step 1"));
    }
}
