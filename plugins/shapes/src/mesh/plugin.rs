//! The mesh plugin: `gather-meshes` (load each OBJ once, place instances), its dump, and
//! the placed meshes that surface samplers read.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

use glam::{DAffine3, DVec3};
use raystage_bvh::BvhStats;
use raystage_core::ShapeTable;
use raystage_engine::{
    BOUNDED_SHAPE, EngineBuilder, Phase, Plugin, RegisterComponents as _, Render, SceneSource,
    SceneTables, Stage, StageContext, StageError, StageExt as _, With,
};

use super::{Mesh, MeshData, MeshInstance, VertexNormals};

/// A mesh as placed in the scene: what emitters need to sample its surface.
#[derive(Clone)]
pub struct PlacedMesh {
    /// The shared mesh.
    pub data: Arc<MeshData>,
    /// Object to world.
    pub to_world: DAffine3,
    /// Normals turned the other way.
    pub flip: bool,
}

impl PlacedMesh {
    /// World-space triangles, wound counter-clockwise about the (possibly flipped) normal.
    #[must_use]
    pub fn triangles(&self) -> Vec<[DVec3; 3]> {
        (0..self.data.triangle_count())
            .map(|i| {
                let [a, b, c] = self.data.placed_triangle(i, &self.to_world);
                if self.flip { [a, c, b] } else { [a, b, c] }
            })
            .collect()
    }
}

/// Every placed mesh by object id, written by the mesh gather stages (`Mesh`, `Rectangle`,
/// `Cube`) for the stages that sample surfaces (area emitters).
#[derive(Clone, Default)]
pub struct PlacedMeshes(pub HashMap<u32, PlacedMesh>);

impl raystage_engine::Resource for PlacedMeshes {}

impl PlacedMeshes {
    /// Records a placement (creating the resource on first use).
    pub fn record(cx: &mut StageContext<'_>, object: u32, mesh: PlacedMesh) {
        if cx.resources.get_mut::<Self>().is_none() {
            cx.resources.insert(Self::default());
        }
        cx.resources.need_mut::<Self>().0.insert(object, mesh);
    }
}

/// Per-mesh statistics of the last run (for `--stats` and dumps).
#[derive(Clone, Debug, Default)]
pub struct MeshStats {
    /// `(file, triangles, BVH statistics, build seconds)` per distinct mesh file.
    pub meshes: Vec<(PathBuf, usize, BvhStats, f64)>,
}

impl raystage_engine::Resource for MeshStats {}

/// Registers `Mesh` and the `gather-meshes` stage.
pub struct MeshPlugin;

impl Plugin<Render> for MeshPlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_tagged_component::<Mesh>("Mesh", &[BOUNDED_SHAPE]);
        b.add_stage(
            Stage::world("gather-meshes", Phase::Extract, gather)
                .about("load each OBJ once, build its BVH (bottom level), place instances")
                .needs::<With<Mesh>>()
                .needs::<SceneTables>()
                .dump(dump)
                .reads::<SceneSource>()
                .writes::<SceneTables>()
                .writes::<MeshStats>()
                .writes::<PlacedMeshes>(),
        );
    }
}

/// Dump of `gather-meshes`: each mesh's BVH statistics and the traversal heat map.
fn dump(
    resources: &raystage_engine::Resources,
    dir: &std::path::Path,
) -> Result<Vec<PathBuf>, String> {
    use std::fmt::Write as _;
    let mut out = Vec::new();
    if let Some(stats) = resources.get::<MeshStats>() {
        let mut text = String::new();
        for (path, tris, s, secs) in &stats.meshes {
            let _ = writeln!(text, "mesh {}", path.display());
            let _ = writeln!(
                text,
                "  triangles {tris} (skipped as invalid: {})",
                s.skipped_triangles
            );
            let _ = writeln!(text, "  build {:.3} ms", secs * 1e3);
            let _ = writeln!(
                text,
                "  nodes {} leaves {} max depth {}",
                s.nodes, s.leaves, s.max_depth
            );
            let _ = writeln!(text, "  SAH cost {:.3}", s.sah_cost);
            let _ = writeln!(
                text,
                "  bytes {} ({:.1} per triangle)",
                s.bytes_total, s.bytes_per_triangle
            );
            let sizes: Vec<String> = s
                .leaf_size_histogram
                .iter()
                .enumerate()
                .filter(|(_, n)| **n > 0)
                .map(|(k, n)| format!("{k}:{n}"))
                .collect();
            let _ = writeln!(text, "  leaf sizes (triangles:leaves) {}", sizes.join(" "));
        }
        let p = dir.join("mesh-bvh.txt");
        std::fs::write(&p, text).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
        out.push(p);
    }
    if let Some(size) = resources.get::<raystage_engine::film::ImageSize>() {
        out.extend(raystage_engine::dump::traversal_heat_map(
            resources, dir, size.0, size.1,
        )?);
    }
    Ok(out)
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let source = cx
        .resources
        .get::<SceneSource>()
        .cloned()
        .unwrap_or_default();
    let tables = cx.resources.need_mut::<SceneTables>();
    let mut cache: HashMap<(PathBuf, VertexNormals), Arc<MeshData>> = HashMap::new();
    let mut table = ShapeTable::<MeshInstance>::new("mesh");
    let mut stats = MeshStats::default();
    let mut placed = Vec::new();
    for (e, mesh) in tables.entities_with::<Mesh>(cx.world) {
        let path = source.resolve(&mesh.path).map_err(|tried| {
            let list: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
            StageError::new(format!(
                "mesh `{}` not found; tried {}",
                mesh.path,
                list.join(", then ")
            ))
        })?;
        let key = (
            path.canonicalize().unwrap_or(path.clone()),
            mesh.vertex_normals,
        );
        let data = match cache.get(&key) {
            Some(d) => Arc::clone(d),
            None => {
                let d =
                    Arc::new(MeshData::load(path, mesh.vertex_normals).map_err(StageError::new)?);
                stats.meshes.push((
                    d.path.clone(),
                    d.triangle_count(),
                    d.bvh.stats(),
                    d.build_seconds,
                ));
                cache.insert(key, Arc::clone(&d));
                d
            }
        };
        let m = mesh.transform();
        if !(m.matrix3.determinant().abs() > 0.0) {
            return Err(StageError::new(format!(
                "mesh `{}`: the transform is not invertible",
                mesh.path
            )));
        }
        let object = tables.object_of(e);
        placed.push((
            object,
            PlacedMesh {
                data: Arc::clone(&data),
                to_world: m,
                flip: mesh.flip_normals,
            },
        ));
        table.push(
            MeshInstance::new(data, m, mesh.smooth).flipped(mesh.flip_normals),
            object,
        );
    }
    tables.shape_sets.push(Box::new(table));
    cx.resources.insert(stats);
    for (object, mesh) in placed {
        PlacedMeshes::record(cx, object, mesh);
    }
    Ok(())
}
