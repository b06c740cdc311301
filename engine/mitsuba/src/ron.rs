//! Writing RON values: numbers, tuples, strings, transforms.

use glam::DVec3;
use raystage_core::transform::{Transform, TransformStep};

/// A number, shortest round-trip form (`90`, `0.885809`, `1e-9`).
pub(crate) fn num(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `(x, y, z)`.
pub(crate) fn vec3(v: DVec3) -> String {
    format!("({}, {}, {})", num(v.x), num(v.y), num(v.z))
}

/// A quoted string (`"` and `\` escaped; control characters as `\u{..}`).
pub(crate) fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// `[Scale((..)), Rotate(axis: (..), angle: a), ...]`.
pub(crate) fn transform(t: &Transform) -> String {
    let steps: Vec<String> =
        t.0.iter()
            .map(|s| match s {
                TransformStep::Scale(v) => format!("Scale({})", vec3(*v)),
                TransformStep::Rotate { axis, angle } => {
                    format!("Rotate(axis: {}, angle: {})", vec3(*axis), num(*angle))
                }
                TransformStep::Translate(v) => format!("Translate({})", vec3(*v)),
                TransformStep::Matrix(m) => {
                    let n: Vec<String> = m.iter().map(|v| num(*v)).collect();
                    format!("Matrix([{}])", n.join(", "))
                }
                TransformStep::LookAt { origin, target, up } => format!(
                    "LookAt(origin: {}, target: {}, up: {})",
                    vec3(*origin),
                    vec3(*target),
                    vec3(*up)
                ),
            })
            .collect();
    format!("[{}]", steps.join(", "))
}

/// A component's fields: `(a: 1, b: 2)`.
pub(crate) fn fields(f: &[(&str, String)]) -> String {
    let parts: Vec<String> = f.iter().map(|(k, v)| format!("{k}: {v}")).collect();
    format!("({})", parts.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for v in [0.0, 90.0, -17.0, 0.885809, 1e-9, 3.5e20, -0.3] {
            let s = num(v);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(num(90.0), "90");
    }

    #[test]
    fn strings_are_escaped() {
        assert_eq!(string("a\"b\\c"), r#""a\"b\\c""#);
    }
}
