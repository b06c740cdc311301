//! `cast`: the closest hit of every camera ray.

use raystage_core::{BundleHits, LANES, LaneHits, RayBundle};

use crate::{
    Buffer, CameraRays, FrameContext, Phase, PrimaryHits, SceneGeometry, SceneHit, Stage, StageExt,
    TableCull, Tile,
};

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::tile("cast", Phase::Cast, run)
        .about("closest hit of each camera ray")
        .needs::<Buffer<CameraRays>>()
        .needs::<SceneGeometry>()
        .dump(crate::dump::dump_cast)
        .writes::<Buffer<PrimaryHits>>()
}

/// The tables that every camera ray of the tile misses, from the cone of their directions
/// (none when the bundles do not share one origin).
fn tile_cull(geometry: &SceneGeometry, rays: &[RayBundle]) -> TableCull {
    match raystage_core::bundle::common_dir_box(rays) {
        Some((origin, dirs)) => geometry.cone_cull(origin, &dirs, f64::INFINITY),
        None => TableCull::NONE,
    }
}

fn run(frame: &FrameContext<'_>, tile: &mut Tile) {
    let geometry = frame.resources.need::<SceneGeometry>();
    let mut hits = tile.buffers.take::<PrimaryHits>();
    let rays = &tile
        .buffers
        .get::<CameraRays>()
        .expect("planned after camera-rays")
        .0;
    hits.0.set_len(rays.len(), BundleHits::default);
    if frame.modes.detailed_stats {
        let mut cost = raystage_core::TraversalCost::default();
        for (bundle, hits) in rays.iter().zip(hits.0.iter_mut()) {
            hits.found = [false; LANES];
            for l in 0..bundle.len() {
                let h = geometry.closest_counted(&bundle.ray(l), f64::INFINITY, &mut cost);
                SceneHit::to_lane(&h, hits, l);
            }
        }
        tile.counters.bvh_nodes_visited += cost.bvh_nodes;
        tile.counters.primitive_tests += cost.primitives;
    } else {
        // A pixel's samples (one origin: the eye) go as bundles, their hits written in place.
        let mut scratch = LaneHits::default();
        let cull = tile_cull(geometry, rays);
        for (bundle, hits) in rays.iter().zip(hits.0.iter_mut()) {
            geometry.closest_bundle_culled(bundle, f64::INFINITY, cull, hits, &mut scratch);
        }
    }
    tile.buffers.put(hits);
    let pixels = tile.pixel_count();
    if let Some(mut c) = tile.capture.take() {
        // The first sample of each pixel stands for the pixel in the debug images.
        for i in 0..pixels {
            let k = i * frame.spp as usize;
            let (ray, hit) = (tile.ray(k), tile.hit(k));
            match hit {
                Some(h) => {
                    let s = geometry.surface(&ray, &h);
                    c.depth.push((h.hit.t * ray.dir.length()) as f32);
                    c.normal.push(s.n.as_vec3().to_array());
                    c.object.push(h.object as i32);
                }
                None => {
                    c.depth.push(f32::INFINITY);
                    c.normal.push([0.0; 3]);
                    c.object.push(-1);
                }
            }
        }
        tile.capture = Some(c);
    }
}
