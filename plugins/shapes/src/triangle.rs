//! Single triangles: the watertight ray/triangle test (Woop, Benthin, Wald 2013, in pbrt-v4's
//! form, `robustness.md` B.3) in f64, hit points interpolated from the vertices with pbrt's
//! error bound, and the legacy normal and barycentric texture coordinates.

use raystage_core::float::{difference_of_products, gamma};
use raystage_core::validate::{Invalid, check_point};
use raystage_core::{Aabb, DVec2, DVec3, Ray, Shape, ShapeHit, SurfaceHit, UvKind, Validate};
use raystage_engine::{
    BOUNDED_SHAPE, EngineBuilder, Phase, Plugin, Stage, StageContext, StageError,
};
use raystage_engine::{RegisterComponents as _, Render, SceneTables, StageExt as _, With};
use serde::{Deserialize, Serialize};

/// Triangle component: three vertices and optional per-vertex texture coordinates.
///
/// The geometric normal is the legacy `normalize((v0 - v1) x (v0 - v2))`, never flipped
/// (everything is two-sided; shading picks the side). `uvs` are the legacy `image-vert1..3:`
/// values: fractions of the image size with v pointing down (row 0 is the top).
///
/// ```ron
/// { "Triangle": (vertices: [(0, 0, 0), (2, 0, 0), (0, 0, 2)]), "Solid": (color: (1, 0, 0)) }
/// { "Triangle": (vertices: [(0, 0, 0), (2, 0, 0), (0, 0, 2)],
///                uvs: Some([(0, 1), (1, 1), (0, 0)])),
///   "Image": (path: "textures/earth2.ppm") }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Triangle {
    /// Vertices `v0, v1, v2` (a RON list of exactly three points).
    #[serde(with = "three")]
    pub vertices: [DVec3; 3],
    /// Texture coordinates of `v0, v1, v2` (fractions of the image, v down), if textured.
    #[serde(default, skip_serializing_if = "Option::is_none", with = "three_opt")]
    pub uvs: Option<[DVec2; 3]>,
}

/// `[T; 3]` as a list (`[a, b, c]`), like polygon vertices, instead of serde's tuple form.
mod three {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer, T: Serialize>(v: &[T; 3], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v)
    }

    pub fn deserialize<'de, D, T>(d: D) -> Result<[T; 3], D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de>,
    {
        let v = Vec::<T>::deserialize(d)?;
        let n = v.len();
        <[T; 3]>::try_from(v).map_err(|_| D::Error::custom(format!("expected 3 entries, got {n}")))
    }
}

/// `Option<[T; 3]>` as `Some([a, b, c])`.
mod three_opt {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[allow(clippy::ref_option, reason = "the signature serde's `with` requires")]
    pub fn serialize<S, T>(v: &Option<[T; 3]>, s: S) -> Result<S::Ok, S::Error>
    where
        S: Serializer,
        T: Serialize,
    {
        v.as_ref().map(<[T; 3]>::as_slice).serialize(s)
    }

    pub fn deserialize<'de, D, T>(d: D) -> Result<Option<[T; 3]>, D::Error>
    where
        D: Deserializer<'de>,
        T: Deserialize<'de>,
    {
        let Some(v) = Option::<Vec<T>>::deserialize(d)? else {
            return Ok(None);
        };
        let n = v.len();
        <[T; 3]>::try_from(v)
            .map(Some)
            .map_err(|_| D::Error::custom(format!("expected 3 entries, got {n}")))
    }
}

impl Validate for Triangle {
    fn validate(&self) -> Result<(), Invalid> {
        TriangleShape::try_new(self).map(|_| ()).map_err(|m| {
            // try_new checks the vertices before the uvs: if they pass without uvs, the uvs
            // are at fault.
            let no_uvs = Triangle { uvs: None, ..*self };
            let field = if TriangleShape::try_new(&no_uvs).is_ok() {
                "uvs"
            } else {
                "vertices"
            };
            Invalid::field(field, m)
        })
    }
}

/// A triangle prepared for intersection: the component plus its unit legacy normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleShape {
    p: [DVec3; 3],
    n: DVec3,
    uvs: Option<[DVec2; 3]>,
}

impl TriangleShape {
    /// From the component; `Err` says why it cannot be intersected (non-finite or huge
    /// coordinates, zero area).
    pub fn try_new(t: &Triangle) -> Result<Self, String> {
        for (i, v) in t.vertices.iter().enumerate() {
            check_point(&format!("triangle vertex {i}"), *v)?;
        }
        if let Some(uvs) = &t.uvs
            && let Some(i) = uvs.iter().position(|uv| !uv.is_finite())
        {
            return Err(format!("triangle uv {i} must be finite, got {}", uvs[i]));
        }
        let [v0, v1, v2] = t.vertices;
        // Also the watertight test's precondition (B.3): a degenerate triangle has no plane.
        let n = (v0 - v1).cross(v0 - v2).try_normalize().ok_or_else(|| {
            format!(
                "triangle has zero area (its vertices {v0}, {v1}, {v2} coincide or are \
                 collinear): it has no normal and cannot be hit"
            )
        })?;
        Ok(Self {
            p: t.vertices,
            n,
            uvs: t.uvs,
        })
    }

    /// Unit legacy normal `normalize((v0 - v1) x (v0 - v2))`.
    #[must_use]
    pub fn normal(&self) -> DVec3 {
        self.n
    }

    /// The watertight test: `(t, b0, b1, b2)` for a hit with `t_err < t < t_max`, where `b_i`
    /// is the barycentric weight of vertex `i`.
    ///
    /// The edge functions use Kahan's difference of products, whose relative error is at most
    /// 2 ulps (Jeannerod, Louvet and Muller 2013): their signs are exact, so pbrt's
    /// "recompute in higher precision when an edge function is 0" fallback is implied, and two
    /// triangles sharing an edge see exactly opposite signs for it (the watertight property).
    #[inline]
    #[must_use]
    #[allow(
        clippy::neg_cmp_op_on_partial_ord,
        reason = "`!(x > y)` is the NaN-safe form: NaN rejects (robustness.md case 14)"
    )]
    pub fn intersect_bary(&self, ray: &Ray, t_max: f64) -> Option<(f64, f64, f64, f64)> {
        watertight(self, ray, t_max)
    }
}

raystage_core::simd_dispatch!(
    /// [`TriangleShape::intersect_bary`], compiled with FMA where the CPU has it: Kahan's
    /// difference of products is four `mul_add`s, a library call each without it (the same
    /// exactly rounded results either way).
    fn watertight(tri: &TriangleShape, ray: &Ray, t_max: f64) -> Option<(f64, f64, f64, f64)> => TriangleShape::watertight_body
);

impl TriangleShape {
    #[inline(always)]
    #[allow(
        clippy::neg_cmp_op_on_partial_ord,
        reason = "`!(x > y)` is the NaN-safe form: NaN rejects (robustness.md case 14)"
    )]
    fn watertight_body(&self, ray: &Ray, t_max: f64) -> Option<(f64, f64, f64, f64)> {
        let d = ray.dir;
        // Permute so that the ray's major axis becomes z.
        let ad = d.abs();
        let kz = if ad.x > ad.y {
            if ad.x > ad.z { 0 } else { 2 }
        } else if ad.y > ad.z {
            1
        } else {
            2
        };
        let kx = (kz + 1) % 3;
        let ky = (kx + 1) % 3;
        if !(d[kz] != 0.0) {
            return None; // zero or NaN direction
        }
        let sx = -d[kx] / d[kz];
        let sy = -d[ky] / d[kz];
        let sz = 1.0 / d[kz];
        // Translate to the origin, permute, shear so that the ray is +z.
        let sheared = |v: DVec3| {
            let q = v - ray.origin;
            DVec3::new(q[kx] + sx * q[kz], q[ky] + sy * q[kz], q[kz])
        };
        let a = sheared(self.p[0]);
        let b = sheared(self.p[1]);
        let c = sheared(self.p[2]);
        let e0 = difference_of_products(b.x, c.y, b.y, c.x);
        let e1 = difference_of_products(c.x, a.y, c.y, a.x);
        let e2 = difference_of_products(a.x, b.y, a.y, b.x);
        // Positive forms, so that NaN rejects.
        let all_pos = e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0;
        let all_neg = e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0;
        if !(all_pos || all_neg) {
            return None;
        }
        let det = e0 + e1 + e2;
        if !(det != 0.0) {
            return None;
        }
        let (az, bz, cz) = (a.z * sz, b.z * sz, c.z * sz);
        let ts = e0 * az + e1 * bz + e2 * cz;
        // An early out only where t = ts / det is surely >= t_max (4 ulps of slack for the
        // roundings of both sides): the final `t < t_max` decides, so that
        // `intersect(ray, next_up(t))` finds the hit at t again.
        let limit = t_max * det * (1.0 + 4.0 * f64::EPSILON);
        let in_range = if det > 0.0 {
            ts > 0.0 && ts < limit
        } else {
            ts < 0.0 && ts > limit
        };
        if !in_range {
            return None;
        }
        let inv_det = 1.0 / det;
        let t = ts * inv_det;
        // pbrt-v4's conservative bound on the error of t: closer than that may be the surface
        // the ray starts on.
        let max_z = az.abs().max(bz.abs()).max(cz.abs());
        let max_x = a.x.abs().max(b.x.abs()).max(c.x.abs());
        let max_y = a.y.abs().max(b.y.abs()).max(c.y.abs());
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_z = gamma(3) * max_z;
        let delta_x = gamma(5) * (max_x + max_z);
        let delta_y = gamma(5) * (max_y + max_z);
        let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
        let delta_t =
            3.0 * (gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e) * inv_det.abs();
        if !(t > delta_t && t < t_max) {
            return None;
        }
        Some((t, e0 * inv_det, e1 * inv_det, e2 * inv_det))
    }

    /// Hit point `sum b_i p_i` and its error bound `gamma(7) sum |b_i p_i|` (pbrt-v4).
    #[must_use]
    pub fn point(&self, b0: f64, b1: f64) -> (DVec3, DVec3) {
        let b2 = 1.0 - b0 - b1;
        let (q0, q1, q2) = (self.p[0] * b0, self.p[1] * b1, self.p[2] * b2);
        // v0's term added last (NVIDIA 2023): the two small terms first.
        let p = (q1 + q2) + q0;
        (p, gamma(7) * (q0.abs() + q1.abs() + q2.abs()))
    }
}

impl Shape for TriangleShape {
    #[inline]
    fn intersect(&self, ray: &Ray, t_max: f64) -> Option<ShapeHit> {
        let (t, b0, b1, _) = self.intersect_bary(ray, t_max)?;
        Some(ShapeHit {
            t,
            param: DVec2::new(b0, b1),
            sub: 0,
        })
    }

    fn surface(&self, _ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        // The report's barycentrics: u weighs v0, v weighs v1, w = 1 - u - v weighs v2.
        let (u, v) = (hit.param.x, hit.param.y);
        let (p, p_error) = self.point(u, v);
        let (uv, uv_kind) = match &self.uvs {
            Some(t) => (
                t[0] * u + t[1] * v + t[2] * (1.0 - u - v),
                UvKind::Barycentric,
            ),
            None => (DVec2::new(u, v), UvKind::None),
        };
        SurfaceHit {
            p,
            p_error,
            n: self.n,
            shading_n: self.n,
            uv,
            uv_kind,
        }
    }

    fn bounds(&self) -> Option<Aabb> {
        Some(Aabb::from_corners(self.p[0], self.p[1]).grow(self.p[2]))
    }
}

/// Registers `Triangle` and the `gather-triangles` stage.
pub struct TrianglePlugin;

impl Plugin<Render> for TrianglePlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_tagged_component::<Triangle>("Triangle", &[BOUNDED_SHAPE]);
        b.add_stage(
            Stage::world("gather-triangles", Phase::Extract, gather)
                .about("copy Triangle components into a flat triangle table")
                .needs::<With<Triangle>>()
                .needs::<SceneTables>()
                .writes::<SceneTables>(),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    raystage_engine::tables::gather_shapes_with(cx, "triangle", TriangleShape::try_new)
}

#[cfg(test)]
mod tests;
