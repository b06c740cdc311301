//! Attribute values: numbers, lists of numbers, booleans, vectors.

use glam::DVec3;

use crate::doc::{Attr, Element, attr_error};
use crate::error::{ErrorKind, MitsubaError, Source};

/// The numbers of a list written with commas and/or spaces (`"1, 2, 3"`, `"1 2 3"`).
pub(crate) fn floats(src: &Source<'_>, a: &Attr) -> Result<Vec<f64>, MitsubaError> {
    a.value
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| parse_f64(s).ok_or_else(|| bad_number(src, a, s)))
        .collect()
}

fn parse_f64(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}

fn bad_number(src: &Source<'_>, a: &Attr, s: &str) -> MitsubaError {
    attr_error(
        src,
        a,
        ErrorKind::InvalidValue,
        format!("`{s}` is not a finite number"),
        None,
    )
}

/// One number.
pub(crate) fn float(src: &Source<'_>, a: &Attr) -> Result<f64, MitsubaError> {
    parse_f64(a.value.trim()).ok_or_else(|| bad_number(src, a, a.value.trim()))
}

/// An integer.
pub(crate) fn integer(src: &Source<'_>, a: &Attr) -> Result<i64, MitsubaError> {
    a.value.trim().parse::<i64>().map_err(|_| {
        attr_error(
            src,
            a,
            ErrorKind::InvalidValue,
            format!("`{}` is not an integer", a.value.trim()),
            None,
        )
    })
}

/// `true` or `false` (any case, as Mitsuba reads them).
pub(crate) fn boolean(src: &Source<'_>, a: &Attr) -> Result<bool, MitsubaError> {
    match a.value.trim().to_ascii_lowercase().as_str() {
        "true" => Ok(true),
        "false" => Ok(false),
        other => Err(attr_error(
            src,
            a,
            ErrorKind::InvalidValue,
            format!("`{other}` is not a boolean"),
            Some("write `true` or `false`".into()),
        )),
    }
}

/// Exactly three numbers, or one repeated when `splat` (`<rgb value="0.5">`).
pub(crate) fn triple(src: &Source<'_>, a: &Attr, splat: bool) -> Result<DVec3, MitsubaError> {
    let v = floats(src, a)?;
    match v.as_slice() {
        [x, y, z] => Ok(DVec3::new(*x, *y, *z)),
        [s] if splat => Ok(DVec3::splat(*s)),
        _ => Err(attr_error(
            src,
            a,
            ErrorKind::InvalidValue,
            format!(
                "expected 3 numbers{}, got {}",
                if splat { " (or 1)" } else { "" },
                v.len()
            ),
            None,
        )),
    }
}

/// A vector written as `value="x, y, z"` or as `x`, `y`, `z` attributes. With `default`,
/// missing components take it (`<translate x="1"/>`); without, all three are needed.
pub(crate) fn xyz(
    src: &Source<'_>,
    el: &Element,
    default: Option<f64>,
) -> Result<DVec3, MitsubaError> {
    if let Some(v) = el.attr("value") {
        if ["x", "y", "z"].iter().any(|k| el.attr(k).is_some()) {
            return Err(el.error(
                src,
                ErrorKind::InvalidValue,
                format!("<{}> has both `value` and `x`/`y`/`z`", el.tag),
                None,
            ));
        }
        return triple(src, v, false);
    }
    let mut out = [0.0; 3];
    for (i, k) in ["x", "y", "z"].iter().enumerate() {
        out[i] = match (el.attr(k), default) {
            (Some(a), _) => float(src, a)?,
            (None, Some(d)) => d,
            (None, None) => {
                return Err(el.error(
                    src,
                    ErrorKind::InvalidValue,
                    format!("<{}> needs `{k}` (or `value=\"x, y, z\"`)", el.tag),
                    None,
                ));
            }
        };
    }
    Ok(DVec3::from_array(out))
}
