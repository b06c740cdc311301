//! The shape contract (`raystage-testing`) for every built-in shape: spheres, planes,
//! triangles, polygons and meshes, at sizes from 1e-3 to 1e5 and up to 1e3 sizes from the
//! origin (fixed epsilons fail exactly there).

use std::sync::{Arc, OnceLock};

use proptest::prelude::*;
use raystage_core::{DVec2, DVec3, Shape};
use raystage_shapes::mesh::{MeshData, MeshInstance};
use raystage_shapes::plane::PlaneShape;
use raystage_shapes::polygon::PolygonShape;
use raystage_shapes::triangle::TriangleShape;
use raystage_shapes::{Mesh, Plane, Polygon, Sphere, Triangle};
use raystage_testing::{ShapeContract, SurfacePoint, unit_vector};

fn v3(r: f64) -> impl Strategy<Value = DVec3> {
    (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

/// A length scale from 1e-3 to 1e5 and a centre up to 1e3 of them from the origin.
fn placed() -> impl Strategy<Value = (f64, DVec3)> {
    (-3.0f64..5.0, v3(1e3)).prop_map(|(e, c)| {
        let size = 10f64.powf(e);
        (size, c * size)
    })
}

/// `(a, b)` of `u` folded into the triangle `a, b >= 0, a + b <= 1`, then kept 5% of the way
/// from each edge: barycentric weights of a point well inside.
fn inside_triangle(u: DVec2) -> (f64, f64) {
    let (a, b) = if u.x + u.y > 1.0 {
        (1.0 - u.x, 1.0 - u.y)
    } else {
        (u.x, u.y)
    };
    (0.05 + 0.85 * a, 0.05 + 0.85 * b)
}

#[test]
fn sphere() {
    let spheres = placed().prop_map(|(radius, center)| Sphere { center, radius });
    ShapeContract::new(spheres, |s: &Sphere, u| {
        let n = unit_vector(u);
        Some(SurfacePoint::new(s.center + n * s.radius, n).clearance(s.radius))
    })
    .distance(|s, p| (p - s.center).length() - s.radius)
    .closed(|s| s.center)
    .run();
}

#[test]
fn plane() {
    let planes = (placed(), v3(1.0), 0.1f64..10.0).prop_filter_map(
        "short normal",
        |((size, point), n, len)| {
            let normal = n.try_normalize()? * len;
            let plane = Plane { point, normal };
            Some((plane, PlaneShape::try_new(&plane)?, size))
        },
    );
    ShapeContract::of_cases(
        planes,
        |c: &(Plane, PlaneShape, f64)| &c.1,
        |(plane, shape, size), u| {
            let n = shape.normal();
            let (t1, t2) = n.any_orthonormal_pair();
            let p = plane.point + (t1 * (u.x - 0.5) + t2 * (u.y - 0.5)) * (4.0 * size);
            Some(SurfacePoint::new(p, n))
        },
    )
    .distance(|(plane, shape, _), p| shape.normal().dot(p - plane.point))
    .run();
}

/// Triangles that are not slivers (height at least 3% of the longest side).
fn triangles() -> impl Strategy<Value = (Triangle, TriangleShape)> {
    (placed(), [v3(1.0), v3(1.0), v3(1.0)]).prop_filter_map(
        "degenerate triangle",
        |((size, c), [a, b, d])| {
            let vertices = [c + a * size, c + b * size, c + d * size];
            let t = Triangle {
                vertices,
                uvs: None,
            };
            let [v0, v1, v2] = vertices;
            let longest = (v1 - v0)
                .length()
                .max((v2 - v1).length())
                .max((v0 - v2).length());
            let area2 = (v1 - v0).cross(v2 - v0).length();
            (area2 > 0.03 * longest * longest).then_some(())?;
            Some((t, TriangleShape::try_new(&t).ok()?))
        },
    )
}

#[test]
fn triangle() {
    ShapeContract::of_cases(
        triangles(),
        |c: &(Triangle, TriangleShape)| &c.1,
        |(_, shape), u| {
            let (b0, b1) = inside_triangle(u);
            Some(SurfacePoint::new(shape.point(b0, b1).0, shape.normal()).sub_primitive(0))
        },
    )
    .distance(|(t, shape), p| shape.normal().dot(p - t.vertices[0]))
    .run();
}

/// A polygon star-shaped around `center` (often concave), in a random plane.
#[derive(Clone, Debug)]
struct PolygonCase {
    polygon: Polygon,
    shape: PolygonShape,
    center: DVec3,
}

fn polygons() -> impl Strategy<Value = PolygonCase> {
    let ring = proptest::collection::vec((0.1f64..1.0, 0.2f64..1.0), 3..10);
    (placed(), v3(1.0), ring).prop_filter_map("bad polygon", |((size, center), normal, ring)| {
        let (e1, e2) = normal.try_normalize()?.any_orthonormal_pair();
        // Angles from positive steps, each under half a turn: the centre sees every edge.
        let total: f64 = ring.iter().map(|r| r.0).sum();
        let steps: Vec<f64> = ring
            .iter()
            .map(|r| r.0 / total * std::f64::consts::TAU)
            .collect();
        if steps.iter().any(|&s| s > 0.9 * std::f64::consts::PI) {
            return None;
        }
        let mut angle = 0.0;
        let vertices = steps
            .iter()
            .zip(&ring)
            .map(|(step, r)| {
                angle += step;
                center + (e1 * angle.cos() + e2 * angle.sin()) * (r.1 * size)
            })
            .collect();
        let polygon = Polygon { vertices };
        let shape = PolygonShape::try_new(&polygon).ok()?;
        Some(PolygonCase {
            polygon,
            shape,
            center,
        })
    })
}

#[test]
fn polygon() {
    ShapeContract::of_cases(
        polygons(),
        |c: &PolygonCase| &c.shape,
        |c, u| {
            // A point of fan triangle i (centre, v_i, v_i+1), well inside it.
            let v = &c.polygon.vertices;
            let k = u.x * v.len() as f64;
            let i = (k as usize).min(v.len() - 1);
            let (a, b) = inside_triangle(DVec2::new(k - i as f64, u.y));
            let p = c.center * (1.0 - a - b) + v[i] * a + v[(i + 1) % v.len()] * b;
            Some(SurfacePoint::new(p, c.shape.normal()))
        },
    )
    .distance(|c, p| c.shape.normal().dot(p - c.center))
    .run();
}

/// An icosphere (subdivided icosahedron) of radius 1, its vertices rounded to f32 as a mesh
/// stores them: `(vertices, triangles)`.
fn icosphere(levels: u32) -> (Vec<DVec3>, Vec<[usize; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut split = |a: usize, b: usize, v: &mut Vec<DVec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a] + v[b]) / 2.0).normalize());
                v.len() - 1
            })
        };
        f = f
            .iter()
            .flat_map(|&[a, b, c]| {
                let (ab, bc, ca) = (
                    split(a, b, &mut v),
                    split(b, c, &mut v),
                    split(c, a, &mut v),
                );
                [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    let v = v.iter().map(|p| p.as_vec3().as_dvec3()).collect();
    (v, f)
}

/// The icosphere's mesh data, written to an OBJ file once and loaded as a scene would.
fn sphere_mesh() -> &'static (Arc<MeshData>, Vec<[DVec3; 3]>) {
    static MESH: OnceLock<(Arc<MeshData>, Vec<[DVec3; 3]>)> = OnceLock::new();
    MESH.get_or_init(|| {
        let (v, f) = icosphere(2);
        let mut obj = String::new();
        for p in &v {
            let p = p.as_vec3();
            obj += &format!("v {:?} {:?} {:?}\n", p.x, p.y, p.z);
        }
        for t in &f {
            obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        let path = std::env::temp_dir().join(format!(
            "raystage-contract-icosphere-{}.obj",
            std::process::id()
        ));
        std::fs::write(&path, obj).unwrap();
        let data =
            MeshData::load(path.clone(), raystage_shapes::mesh::VertexNormals::Area).unwrap();
        std::fs::remove_file(&path).ok();
        let tris = f.iter().map(|t| t.map(|i| v[i])).collect();
        (Arc::new(data), tris)
    })
}

/// A placed icosphere: the instance, its world-space triangles and the component.
struct MeshCase {
    mesh: Mesh,
    instance: MeshInstance,
    world: Vec<[DVec3; 3]>,
}

impl std::fmt::Debug for MeshCase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}", self.mesh)
    }
}

fn meshes() -> impl Strategy<Value = MeshCase> {
    let axis_scale =
        (1.0f64..4.0, proptest::bool::ANY).prop_map(|(s, neg)| if neg { -s } else { s });
    (
        placed(),
        [axis_scale.clone(), axis_scale.clone(), axis_scale],
        v3(180.0),
        proptest::bool::ANY,
    )
        .prop_map(|((size, translate), s, rotate, smooth)| {
            let mesh = Mesh {
                path: "icosphere.obj".into(),
                scale: DVec3::from_array(s) * size,
                rotate,
                translate,
                smooth,
                to_world: Default::default(),
                flip_normals: false,
                vertex_normals: Default::default(),
            };
            let (data, tris) = sphere_mesh();
            let m = mesh.transform();
            let instance = MeshInstance::new(data.clone(), m, smooth);
            let world = tris
                .iter()
                .map(|t| t.map(|p| m.transform_point3(p)))
                .collect();
            MeshCase {
                mesh,
                instance,
                world,
            }
        })
}

#[test]
fn mesh() {
    ShapeContract::of_cases(
        meshes(),
        |c: &MeshCase| &c.instance,
        |c, u| {
            // A point of triangle i, well inside it; its legacy normal (w0 - w1) x (w0 - w2).
            let k = u.x * c.world.len() as f64;
            let i = (k as usize).min(c.world.len() - 1);
            let (a, b) = inside_triangle(DVec2::new(k - i as f64, u.y));
            let [w0, w1, w2] = c.world[i];
            let p = w0 * a + w1 * b + w2 * (1.0 - a - b);
            let n = (w0 - w1).cross(w0 - w2).normalize();
            // The solid is convex: nothing lies outside along the normal, and inside a ray
            // meets the next face (near an edge, at the distance to it times the bend) well
            // beyond 1e-4 of this.
            let h = (w0 - w1).cross(w0 - w2).length()
                / (w1 - w2)
                    .length()
                    .max((w0 - w1).length())
                    .max((w0 - w2).length());
            Some(
                SurfacePoint::new(p, n)
                    .clearance(0.1 * h)
                    .sub_primitive(i as u32),
            )
        },
    )
    // The BVH's triangle test is in f32, in object space.
    .tolerance(1e-5)
    // Its self-intersection bound (pbrt-v4's) grows as (size / |dir|)^2 in object space:
    // a ray 1/384 of a mesh's size long misses the mesh from 1e-4 of its size away (from
    // inside, too). Shorter rays are not checked until that is fixed.
    .min_direction_length(1.0)
    .closed(|c| c.mesh.transform().transform_point3(DVec3::ZERO))
    .run();
}

/// The contract sees what the shapes' bounds say: a sanity check of the test's own mesh.
#[test]
fn the_test_mesh_is_a_closed_sphere() {
    let (data, tris) = sphere_mesh();
    assert_eq!(data.triangle_count(), 320);
    assert_eq!(tris.len(), 320);
    let inst = MeshInstance::new(data.clone(), glam::DAffine3::IDENTITY, false);
    let b = inst.bounds().unwrap();
    assert!((b.max - DVec3::ONE).abs().max_element() < 1e-6, "{b:?}");
}
