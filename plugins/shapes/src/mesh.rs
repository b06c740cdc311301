//! Triangle meshes from OBJ files: one object each, with its own BVH (the bottom level of the
//! two-level structure) in object space, placed by an affine transform.

use std::path::PathBuf;
use std::sync::Arc;

use raystage_bvh::TriangleBvh;
use raystage_core::float::gamma;
use raystage_core::validate::{InField, Invalid, check_point};
use raystage_core::{
    Aabb, DVec2, DVec3, Ray, Shape, ShapeHit, SurfaceHit, Transform, UvKind, Validate,
};
use serde::{Deserialize, Serialize};

use glam::{DAffine3, DMat3, Vec3};

/// Mesh component: an OBJ file (positions, optional normals and texture coordinates; n-gons
/// are triangulated as fans) placed by `scale`, then `rotate` (degrees about x, then y, then
/// z), then `translate`. A negative scale mirrors (the legacy `obj:` command is `scale: (1, 1,
/// -1)`). The path is relative to the scene file, then the working directory.
///
/// ```ron
/// { "Mesh": (path: "meshes/stanford-bunny.obj", scale: (10, 10, 10), rotate: (90, 0, 0),
///            translate: (0, 0, -0.3), smooth: true), "Solid": (color: (0.8, 0.8, 0.8)) }
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mesh {
    /// OBJ file.
    pub path: String,
    /// Per-axis scale (non-zero).
    #[serde(default = "ones")]
    pub scale: DVec3,
    /// Rotation in degrees about x, then y, then z.
    #[serde(default)]
    pub rotate: DVec3,
    /// Translation.
    #[serde(default)]
    pub translate: DVec3,
    /// Interpolate vertex normals for shading (the file's, or area-weighted ones computed from
    /// the faces when it has none); `false` shades every triangle flat.
    #[serde(default = "yes")]
    pub smooth: bool,
    /// A further placement applied after `scale`, `rotate` and `translate` (Mitsuba's
    /// `to_world`).
    #[serde(default, skip_serializing_if = "Transform::is_identity")]
    pub to_world: Transform,
    /// Turn the surface inside out: normals point the other way (one-sided materials and
    /// emitters face the other side).
    #[serde(default, skip_serializing_if = "is_false")]
    pub flip_normals: bool,
    /// How vertex normals are computed for a file without them: `Area` weights each face's
    /// normal by its area (the default), `Angle` by its angle at the vertex (Mitsuba's rule).
    #[serde(default, skip_serializing_if = "VertexNormals::is_area")]
    pub vertex_normals: VertexNormals,
}

/// The weighting of face normals in computed vertex normals ([`Mesh::vertex_normals`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum VertexNormals {
    /// Each face's normal weighted by its area.
    #[default]
    Area,
    /// Each face's unit normal weighted by its angle at the vertex (Mitsuba 3).
    Angle,
}

impl VertexNormals {
    fn is_area(&self) -> bool {
        *self == Self::Area
    }
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if signature
fn is_false(v: &bool) -> bool {
    !*v
}

fn ones() -> DVec3 {
    DVec3::ONE
}
fn yes() -> bool {
    true
}

impl Validate for Mesh {
    fn validate(&self) -> Result<(), Invalid> {
        if self.path.is_empty() {
            return Err(Invalid::field("path", "mesh path must name an OBJ file"));
        }
        check_point("mesh scale", self.scale).in_field("scale")?;
        if self.scale.cmpeq(DVec3::ZERO).any() {
            return Err(Invalid::field(
                "scale",
                format!(
                    "mesh scale must be non-zero on every axis, got {}",
                    self.scale
                ),
            ));
        }
        check_point("mesh rotate", self.rotate).in_field("rotate")?;
        check_point("mesh translate", self.translate).in_field("translate")?;
        self.to_world.validate().in_field("to_world")
    }
}

impl Mesh {
    /// Object-to-world transform.
    #[must_use]
    pub fn transform(&self) -> DAffine3 {
        let r = self.rotate * (std::f64::consts::PI / 180.0);
        let rot =
            DMat3::from_rotation_z(r.z) * DMat3::from_rotation_y(r.y) * DMat3::from_rotation_x(r.x);
        self.to_world.affine()
            * DAffine3::from_translation(self.translate)
            * DAffine3::from_mat3(rot * DMat3::from_diagonal(self.scale))
    }
}

/// A mesh's arrays, as [`MeshData::from_parts`] takes them: positions and triangles, and
/// per-corner indices into normals and texture coordinates (each pair empty or one entry per
/// triangle; texture coordinates with v down, row 0 of an image at v = 0).
#[derive(Clone, Debug, Default)]
pub struct MeshArrays {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Vertex indices, counter-clockwise about the outward normal.
    pub triangles: Vec<[u32; 3]>,
    /// Normals.
    pub normals: Vec<Vec3>,
    /// Normal indices per triangle corner.
    pub normal_index: Vec<[u32; 3]>,
    /// Texture coordinates.
    pub texcoords: Vec<DVec2>,
    /// Texture coordinate indices per triangle corner.
    pub texcoord_index: Vec<[u32; 3]>,
}

/// A decoded mesh with its BVH, shared by every instance of the same file.
pub struct MeshData {
    /// Source file.
    pub path: PathBuf,
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    normals: Vec<Vec3>,
    normal_index: Vec<[u32; 3]>,
    texcoords: Vec<DVec2>,
    texcoord_index: Vec<[u32; 3]>,
    /// The bottom-level BVH, in object space.
    pub bvh: TriangleBvh,
    /// Seconds spent building the BVH.
    pub build_seconds: f64,
}

impl MeshData {
    /// Reads and indexes an OBJ file and builds its BVH; vertex normals missing from the
    /// file are computed with `weighting`.
    pub fn load(path: PathBuf, weighting: VertexNormals) -> Result<Self, String> {
        let obj = raystage_legacy::obj::read_obj(&path).map_err(|e| match &e {
            raystage_legacy::LegacyError::Parse(d) => d
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("\n"),
            other => other.to_string(),
        })?;
        let positions: Vec<Vec3> = obj
            .positions
            .iter()
            .map(|p| DVec3::from_array(*p).as_vec3())
            .collect();
        let triangles: Vec<[u32; 3]> = obj.triangles.iter().map(|t| t.v).collect();
        if triangles.is_empty() {
            return Err(format!("mesh `{}` has no faces", path.display()));
        }
        // Per-vertex attributes are used only when every face has them.
        let with_normals = !obj.normals.is_empty() && obj.triangles.iter().all(|t| t.vn.is_some());
        let (normals, normal_index) = if with_normals {
            (
                obj.normals
                    .iter()
                    .map(|n| DVec3::from_array(*n).as_vec3())
                    .collect(),
                obj.triangles.iter().filter_map(|t| t.vn).collect(),
            )
        } else {
            // No normals in the file: computed vertex normals, so `smooth` still works.
            let mut acc = vec![DVec3::ZERO; positions.len()];
            for t in &triangles {
                let p = t.map(|i| positions[i as usize].as_dvec3());
                let n = (p[1] - p[0]).cross(p[2] - p[0]);
                for (k, &i) in t.iter().enumerate() {
                    acc[i as usize] += match weighting {
                        VertexNormals::Area => n,
                        VertexNormals::Angle => {
                            let e1 = p[(k + 1) % 3] - p[k];
                            let e2 = p[(k + 2) % 3] - p[k];
                            n.normalize_or_zero() * e1.angle_between(e2)
                        }
                    };
                }
            }
            (
                acc.iter()
                    .map(|n| n.normalize_or_zero().as_vec3())
                    .collect(),
                triangles.clone(),
            )
        };
        let with_uvs = !obj.texcoords.is_empty() && obj.triangles.iter().all(|t| t.vt.is_some());
        // OBJ's v points up; texture lookups take v down (row 0 at the top), as Mitsuba's.
        let (texcoords, texcoord_index) = if with_uvs {
            (
                obj.texcoords
                    .iter()
                    .map(|t| DVec2::new(t[0], 1.0 - t[1]))
                    .collect(),
                obj.triangles.iter().filter_map(|t| t.vt).collect(),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        Self::from_parts(
            path,
            MeshArrays {
                positions,
                triangles,
                normals,
                normal_index,
                texcoords,
                texcoord_index,
            },
        )
    }

    /// A mesh from arrays (built-in shapes, generated meshes); `label` names it in messages.
    pub fn from_parts(label: PathBuf, a: MeshArrays) -> Result<Self, String> {
        let start = std::time::Instant::now();
        let bvh = TriangleBvh::build(&a.positions, &a.triangles)
            .map_err(|e| format!("cannot build a BVH for `{}`: {e}", label.display()))?;
        Ok(Self {
            path: label,
            positions: a.positions,
            triangles: a.triangles,
            normals: a.normals,
            normal_index: a.normal_index,
            texcoords: a.texcoords,
            texcoord_index: a.texcoord_index,
            build_seconds: start.elapsed().as_secs_f64(),
            bvh,
        })
    }

    /// Triangle `i`'s vertices placed by `to_world`.
    #[must_use]
    pub fn placed_triangle(&self, i: usize, to_world: &DAffine3) -> [DVec3; 3] {
        self.triangles[i].map(|v| to_world.transform_point3(self.vertex(v)))
    }

    /// Number of triangles.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    fn vertex(&self, i: u32) -> DVec3 {
        self.positions[i as usize].as_dvec3()
    }
}

/// One placed mesh: the primitive the top-level BVH sees.
pub struct MeshInstance {
    data: Arc<MeshData>,
    to_world: DAffine3,
    to_local: DAffine3,
    normal_matrix: DMat3,
    smooth: bool,
    /// Normals point the other way (Mitsuba's `flip_normals`).
    flip: bool,
    bounds: Aabb,
    /// Largest coordinate magnitude of `bounds` (for the pre-test's padding).
    bounds_mag: f64,
}

/// f32 rounding: each f32 operation has relative error at most 2^-24.
fn gamma32(n: u32) -> f64 {
    let e = f64::from(n) * f64::from(f32::EPSILON) * 0.5;
    e / (1.0 - e)
}

fn up32(t: f64) -> f32 {
    let f = t as f32;
    if f.is_finite() { f.next_up() } else { f }
}

impl MeshInstance {
    /// Places `data` with `to_world` (must be invertible).
    #[must_use]
    pub fn new(data: Arc<MeshData>, to_world: DAffine3, smooth: bool) -> Self {
        let b = data.bvh.bounds();
        let mut bounds = Aabb::EMPTY;
        for i in 0..8 {
            let c = DVec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x }.into(),
                if i & 2 == 0 { b.min.y } else { b.max.y }.into(),
                if i & 4 == 0 { b.min.z } else { b.max.z }.into(),
            );
            bounds = bounds.grow(to_world.transform_point3(c));
        }
        Self {
            to_local: to_world.inverse(),
            normal_matrix: to_world.matrix3.inverse().transpose(),
            data,
            to_world,
            smooth,
            flip: false,
            bounds,
            bounds_mag: bounds.min.abs().max(bounds.max.abs()).max_element(),
        }
    }

    /// The same instance with its normals turned the other way.
    #[must_use]
    pub fn flipped(mut self, flip: bool) -> Self {
        self.flip = flip;
        self
    }

    /// World-space box pre-test: false only when the mesh's BVH cannot report a hit, so most
    /// rays that pass by skip the transform and the BVH's ray setup. The box is padded by
    /// 2^-18 of the largest coordinate involved: the f32 local ray the BVH sees is off from
    /// the exact ray by a few 2^-24 of |origin| + |t dir| (at most that magnitude inside the
    /// box), so no hit of the BVH lies outside the padded box. NaN products (a zero direction
    /// component on a slab plane) are ignored, which keeps such rays.
    #[inline]
    fn may_hit(&self, ray: &Ray, t_max: f64) -> bool {
        let pad = (ray.origin.abs().max_element() + self.bounds_mag) * (1.0 / f64::from(1 << 18));
        let (lo, hi) = (self.bounds.min - pad, self.bounds.max + pad);
        let (mut t0, mut t1) = (0.0f64, t_max);
        for a in 0..3 {
            let inv = 1.0 / ray.dir[a];
            let (n, f) = if inv.is_sign_negative() {
                (hi[a], lo[a])
            } else {
                (lo[a], hi[a])
            };
            let tn = (n - ray.origin[a]) * inv;
            let tf = (f - ray.origin[a]) * inv * (1.0 + 2.0 * raystage_core::float::gamma(3));
            if tn > t0 {
                t0 = tn;
            }
            if tf < t1 {
                t1 = tf;
            }
        }
        t0 <= t1
    }

    fn local_ray(&self, ray: &Ray) -> raystage_bvh::Ray {
        let o = self.to_local.transform_point3(ray.origin);
        let d = self.to_local.transform_vector3(ray.dir);
        raystage_bvh::Ray::new(o.as_vec3(), d.as_vec3())
    }
}

impl Shape for MeshInstance {
    #[inline]
    fn intersect(&self, ray: &Ray, t_max: f64) -> Option<ShapeHit> {
        if !self.may_hit(ray, t_max) {
            return None;
        }
        // Affine maps keep the ray parameter: t in object space is t in world space.
        let h = self.data.bvh.intersect(&self.local_ray(ray), up32(t_max))?;
        let t = f64::from(h.t);
        (t < t_max).then_some(ShapeHit {
            t,
            param: DVec2::new(h.b1.into(), h.b2.into()),
            sub: h.prim,
        })
    }

    fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        if !self.may_hit(ray, t_max) {
            return false;
        }
        self.data.bvh.occluded(&self.local_ray(ray), t_max as f32)
    }

    fn intersect_counted(
        &self,
        ray: &Ray,
        t_max: f64,
        cost: &mut raystage_core::TraversalCost,
    ) -> Option<ShapeHit> {
        let mut c = raystage_bvh::TraversalCounters::default();
        let h = self
            .data
            .bvh
            .intersect_counted(&self.local_ray(ray), up32(t_max), &mut c);
        cost.bvh_nodes += c.nodes_visited;
        cost.primitives += c.triangles_tested;
        let h = h?;
        let t = f64::from(h.t);
        (t < t_max).then_some(ShapeHit {
            t,
            param: DVec2::new(h.b1.into(), h.b2.into()),
            sub: h.prim,
        })
    }

    fn surface(&self, _ray: &Ray, hit: &ShapeHit) -> SurfaceHit {
        let d = &*self.data;
        let tri = d.triangles[hit.sub as usize];
        let (v0, v1, v2) = (d.vertex(tri[0]), d.vertex(tri[1]), d.vertex(tri[2]));
        let (b1, b2) = (hit.param.x, hit.param.y);
        let b0 = 1.0 - b1 - b2;
        let pl = b0 * v0 + b1 * v1 + b2 * v2;
        // The BVH decided the hit in f32: bound the point by f32 rounding, not f64's.
        let err_local = gamma32(8) * ((b0 * v0).abs() + (b1 * v1).abs() + (b2 * v2).abs());
        let m = self.to_world.matrix3;
        let abs_m = DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
        let p = self.to_world.transform_point3(pl);
        let p_error = abs_m * err_local * (1.0 + gamma(3))
            + gamma(3) * (abs_m * pl.abs() + self.to_world.translation.abs());
        let (w0, w1, w2) = (
            self.to_world.transform_point3(v0),
            self.to_world.transform_point3(v1),
            self.to_world.transform_point3(v2),
        );
        let mut n = (w0 - w1).cross(w0 - w2).normalize_or_zero();
        let mut shading_n = n;
        if self.smooth && !d.normals.is_empty() {
            let ni = d.normal_index[hit.sub as usize];
            let nl = b0 * d.normals[ni[0] as usize].as_dvec3()
                + b1 * d.normals[ni[1] as usize].as_dvec3()
                + b2 * d.normals[ni[2] as usize].as_dvec3();
            let ns = (self.normal_matrix * nl).normalize_or_zero();
            if ns != DVec3::ZERO {
                // Keep the geometric side: shading normals only bend, never flip, the surface.
                shading_n = if ns.dot(n) < 0.0 { -ns } else { ns };
            }
        }
        let (uv, uv_kind) = if d.texcoords.is_empty() {
            (DVec2::ZERO, UvKind::None)
        } else {
            let ti = d.texcoord_index[hit.sub as usize];
            let t = |k: usize| d.texcoords[ti[k] as usize];
            (b0 * t(0) + b1 * t(1) + b2 * t(2), UvKind::Barycentric)
        };
        if self.flip {
            (n, shading_n) = (-n, -shading_n);
        }
        SurfaceHit {
            p,
            p_error,
            n,
            shading_n,
            uv,
            uv_kind,
        }
    }

    fn bounds(&self) -> Option<Aabb> {
        Some(self.bounds)
    }
}

mod plugin;

pub use plugin::{MeshPlugin, MeshStats, PlacedMesh, PlacedMeshes};
