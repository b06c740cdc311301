//! Mitsuba's built-in shapes as small meshes: `Rectangle` (the square `[-1, 1]^2` at `z = 0`,
//! normal `+z`) and `Cube` (`[-1, 1]^3`, normals outward), each placed by `to_world`. Their
//! vertices, normals, texture coordinates and winding are Mitsuba 3's (read off its
//! `rectangle` and `cube` shapes), so textures and one-sided materials line up with it.

use std::path::PathBuf;
use std::sync::Arc;

use glam::{DVec2, Vec3};
use raystage_core::validate::{InField, Invalid};
use raystage_core::{ShapeTable, Transform, Validate};
use raystage_engine::{
    BOUNDED_SHAPE, EngineBuilder, Phase, Plugin, RegisterComponents as _, Render, SceneTables,
    Slot, Stage, StageContext, StageError, StageExt as _, With,
};
use serde::{Deserialize, Serialize};

use crate::mesh::{MeshArrays, MeshData, MeshInstance, PlacedMesh, PlacedMeshes};

/// Rectangle component: the square `[-1, 1]^2` in the plane `z = 0` with normal `+z` and
/// `uv = ((x + 1) / 2, (y + 1) / 2)`, placed by `to_world` (Mitsuba's `rectangle`).
///
/// ```ron
/// { "Rectangle": (to_world: [Scale((0.23, 0.19, 0.19)), Rotate(axis: (1, 0, 0), angle: 90)]) }
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rectangle {
    /// Placement.
    #[serde(default)]
    pub to_world: Transform,
    /// Normal `-z` instead (one-sided materials and emitters face the other way).
    #[serde(default)]
    pub flip_normals: bool,
}

/// Cube component: `[-1, 1]^3` with outward normals and Mitsuba's per-face texture
/// coordinates, placed by `to_world` (Mitsuba's `cube`).
///
/// ```ron
/// { "Cube": (to_world: [Scale((0.3, 0.3, 0.3)), Translate((0.3, -0.7, 0.4))]) }
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cube {
    /// Placement.
    #[serde(default)]
    pub to_world: Transform,
    /// Normals inward instead.
    #[serde(default)]
    pub flip_normals: bool,
}

impl Validate for Rectangle {
    fn validate(&self) -> Result<(), Invalid> {
        self.to_world.validate().in_field("to_world")
    }
}

impl Validate for Cube {
    fn validate(&self) -> Result<(), Invalid> {
        self.to_world.validate().in_field("to_world")
    }
}

fn rectangle_arrays() -> MeshArrays {
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    MeshArrays {
        positions: corners.iter().map(|&(x, y)| Vec3::new(x, y, 0.0)).collect(),
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        normals: vec![Vec3::Z],
        normal_index: vec![[0; 3]; 2],
        texcoords: corners
            .iter()
            .map(|&(x, y)| DVec2::new(f64::from(x + 1.0) / 2.0, f64::from(y + 1.0) / 2.0))
            .collect(),
        texcoord_index: vec![[0, 1, 2], [0, 2, 3]],
    }
}

fn cube_arrays() -> MeshArrays {
    // Six faces of four vertices each: (outward normal, the four corners in Mitsuba's order).
    const FACES: [([f32; 3], [[f32; 3]; 4]); 6] = [
        (
            [0.0, -1.0, 0.0],
            [
                [1.0, -1.0, -1.0],
                [1.0, -1.0, 1.0],
                [-1.0, -1.0, 1.0],
                [-1.0, -1.0, -1.0],
            ],
        ),
        (
            [0.0, 1.0, 0.0],
            [
                [1.0, 1.0, -1.0],
                [-1.0, 1.0, -1.0],
                [-1.0, 1.0, 1.0],
                [1.0, 1.0, 1.0],
            ],
        ),
        (
            [1.0, 0.0, 0.0],
            [
                [1.0, -1.0, -1.0],
                [1.0, 1.0, -1.0],
                [1.0, 1.0, 1.0],
                [1.0, -1.0, 1.0],
            ],
        ),
        (
            [0.0, 0.0, 1.0],
            [
                [1.0, -1.0, 1.0],
                [1.0, 1.0, 1.0],
                [-1.0, 1.0, 1.0],
                [-1.0, -1.0, 1.0],
            ],
        ),
        (
            [-1.0, 0.0, 0.0],
            [
                [-1.0, -1.0, 1.0],
                [-1.0, 1.0, 1.0],
                [-1.0, 1.0, -1.0],
                [-1.0, -1.0, -1.0],
            ],
        ),
        (
            [0.0, 0.0, -1.0],
            [
                [1.0, 1.0, -1.0],
                [1.0, -1.0, -1.0],
                [-1.0, -1.0, -1.0],
                [-1.0, 1.0, -1.0],
            ],
        ),
    ];
    const UV: [[f64; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
    let mut a = MeshArrays::default();
    for (f, (n, corners)) in FACES.iter().enumerate() {
        let base = 4 * f as u32;
        a.positions
            .extend(corners.iter().map(|c| Vec3::from_array(*c)));
        a.normals.push(Vec3::from_array(*n));
        a.texcoords.extend(UV.iter().map(|t| DVec2::from_array(*t)));
        for t in [[0, 1, 2], [3, 0, 2]] {
            let tri = t.map(|k| base + k);
            a.triangles.push(tri);
            a.texcoord_index.push(tri);
            a.normal_index.push([f as u32; 3]);
        }
    }
    a
}

/// Registers `Rectangle` and `Cube` and their stage, `gather-builtin-meshes`.
pub struct BuiltinMeshPlugin;

impl Plugin<Render> for BuiltinMeshPlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_tagged_component::<Rectangle>("Rectangle", &[BOUNDED_SHAPE])
            .register_tagged_component::<Cube>("Cube", &[BOUNDED_SHAPE]);
        b.add_stage(
            Stage::world("gather-builtin-meshes", Phase::Extract, gather)
                .about("place Rectangle and Cube meshes (one shared mesh each)")
                .needs_any(&[Slot::of::<With<Rectangle>>(), Slot::of::<With<Cube>>()])
                .needs::<SceneTables>()
                .writes::<SceneTables>()
                .writes::<PlacedMeshes>(),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let build = |label: &str, a: MeshArrays| {
        MeshData::from_parts(PathBuf::from(label), a)
            .map(Arc::new)
            .map_err(StageError::new)
    };
    let tables = cx.resources.need_mut::<SceneTables>();
    let mut placed = Vec::new();
    let mut table = ShapeTable::<MeshInstance>::new("builtin-mesh");
    let rectangles = tables.entities_with::<Rectangle>(cx.world);
    let cubes = tables.entities_with::<Cube>(cx.world);
    let mut items: Vec<(u32, Transform, bool, bool)> = rectangles
        .into_iter()
        .map(|(e, r)| (tables.object_of(e), r.to_world, r.flip_normals, false))
        .chain(
            cubes
                .into_iter()
                .map(|(e, c)| (tables.object_of(e), c.to_world, c.flip_normals, true)),
        )
        .collect();
    items.sort_by_key(|i| i.0);
    let (mut rect, mut cube): (Option<Arc<MeshData>>, Option<Arc<MeshData>>) = (None, None);
    for (object, to_world, flip, is_cube) in items {
        let slot = if is_cube { &mut cube } else { &mut rect };
        let data = match slot {
            Some(d) => Arc::clone(d),
            None => {
                let d = if is_cube {
                    build("<cube>", cube_arrays())?
                } else {
                    build("<rectangle>", rectangle_arrays())?
                };
                *slot = Some(Arc::clone(&d));
                d
            }
        };
        let m = to_world.try_affine().map_err(StageError::new)?;
        placed.push((
            object,
            PlacedMesh {
                data: Arc::clone(&data),
                to_world: m,
                flip,
            },
        ));
        table.push(MeshInstance::new(data, m, true).flipped(flip), object);
    }
    tables.shape_sets.push(Box::new(table));
    for (object, mesh) in placed {
        PlacedMeshes::record(cx, object, mesh);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_faces_wind_about_their_normals() {
        let a = cube_arrays();
        for (t, ni) in a.triangles.iter().zip(&a.normal_index) {
            let [p0, p1, p2] = t.map(|i| a.positions[i as usize]);
            let n = (p1 - p0).cross(p2 - p0).normalize();
            assert!((n - a.normals[ni[0] as usize]).length() < 1e-6, "{t:?}");
        }
    }

    #[test]
    fn rectangle_faces_plus_z_with_mitsuba_uv() {
        let a = rectangle_arrays();
        for t in &a.triangles {
            let [p0, p1, p2] = t.map(|i| a.positions[i as usize]);
            assert!((p1 - p0).cross(p2 - p0).z > 0.0);
        }
        assert_eq!(a.texcoords[1], DVec2::new(1.0, 0.0));
    }
}
