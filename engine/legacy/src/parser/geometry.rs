//! Small vector helpers for validating triangles and polygons (no dependency on glam here).

pub(super) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(super) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(super) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Newell's normal: twice the vector area of a (possibly non-convex) polygon.
pub(super) fn newell(v: &[[f64; 3]]) -> [f64; 3] {
    let mut n = [0.0; 3];
    for (i, &a) in v.iter().enumerate() {
        let b = v[(i + 1) % v.len()];
        let c = cross(a, b);
        n = [n[0] + c[0], n[1] + c[1], n[2] + c[2]];
    }
    n
}

/// Twice the polygon's area; 0 for collinear vertices.
pub(super) fn polygon_area2(v: &[[f64; 3]]) -> f64 {
    let n = newell(v);
    dot(n, n).sqrt()
}

/// All vertices within a small relative distance of the plane through the first one.
pub(super) fn is_planar(v: &[[f64; 3]]) -> bool {
    let n = newell(v);
    let len = dot(n, n).sqrt();
    let size = v
        .iter()
        .map(|p| dot(sub(*p, v[0]), sub(*p, v[0])).sqrt())
        .fold(0.0, f64::max);
    v.iter()
        .all(|p| (dot(sub(*p, v[0]), n) / len).abs() <= 1e-9 * size.max(1.0))
}
