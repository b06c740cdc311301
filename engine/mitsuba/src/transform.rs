//! `<transform>`: Mitsuba's steps (`translate`, `rotate`, `scale`, `matrix`, `lookat`) as
//! raystage's [`TransformStep`]s, in document order (each applies after those before it, in
//! both).

use glam::DVec3;
use raystage_core::transform::{Transform, TransformStep};

use crate::doc::Element;
use crate::error::{ErrorKind, MitsubaError, Source};
use crate::values::{float, floats, triple, xyz};

const STEPS: &str = "translate, rotate, scale, matrix, lookat";

/// The steps of a `<transform>` element.
pub(crate) fn parse(src: &Source<'_>, el: &Element) -> Result<Transform, MitsubaError> {
    el.check_attrs(src, &["name"])?;
    let mut steps = Vec::new();
    for c in &el.children {
        let step = match c.tag.as_str() {
            "translate" => {
                c.check_attrs(src, &["value", "x", "y", "z"])?;
                TransformStep::Translate(xyz(src, c, Some(0.0))?)
            }
            "scale" => {
                c.check_attrs(src, &["value", "x", "y", "z"])?;
                let s = match c.attr("value") {
                    Some(v) if ["x", "y", "z"].iter().all(|k| c.attr(k).is_none()) => {
                        triple(src, v, true)?
                    }
                    _ => xyz(src, c, Some(1.0))?,
                };
                TransformStep::Scale(s)
            }
            "rotate" => {
                c.check_attrs(src, &["value", "x", "y", "z", "angle"])?;
                let angle = float(src, c.required(src, "angle")?)?;
                TransformStep::Rotate {
                    axis: xyz(src, c, Some(0.0))?,
                    angle,
                }
            }
            "matrix" => {
                c.check_attrs(src, &["value"])?;
                let a = c.required(src, "value")?;
                let m = floats(src, a)?;
                let m = match m.len() {
                    16 => m,
                    9 => vec![
                        m[0], m[1], m[2], 0.0, m[3], m[4], m[5], 0.0, m[6], m[7], m[8], 0.0, 0.0,
                        0.0, 0.0, 1.0,
                    ],
                    n => {
                        return Err(src.error(
                            ErrorKind::InvalidValue,
                            a.at,
                            a.len,
                            format!("a matrix has 16 numbers (or 9 for 3 x 3), got {n}"),
                            None,
                        ));
                    }
                };
                TransformStep::Matrix(m)
            }
            "lookat" => {
                c.check_attrs(src, &["origin", "target", "up"])?;
                let get = |k: &str| -> Result<DVec3, MitsubaError> {
                    triple(src, c.required(src, k)?, false)
                };
                TransformStep::LookAt {
                    origin: get("origin")?,
                    target: get("target")?,
                    up: get("up")?,
                }
            }
            other => {
                return Err(c.error(
                    src,
                    ErrorKind::UnknownElement,
                    format!("<{other}> is not a transform step"),
                    Some(format!("steps of a <transform>: {STEPS}")),
                ));
            }
        };
        if let Err(why) = step.try_affine() {
            return Err(c.error(src, ErrorKind::InvalidValue, why, None));
        }
        steps.push(step);
    }
    let t = Transform(steps);
    if let Err(why) = t.validate() {
        return Err(el.error(src, ErrorKind::InvalidValue, why, None));
    }
    Ok(t)
}
