//! `cast`: the closest hit of every camera ray.

use raystage_core::{LANES, RayBundle};

use crate::{FrameContext, Need, Phase, SceneGeometry, Stage, Tile};

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::tile("cast", Phase::Cast, run)
        .about("closest hit of each camera ray")
        .needs(Need::Resource("camera-rays"))
        .needs(Need::Resource("scene-geometry"))
        .dump(crate::dump::dump_cast)
        .writes(&["primary-hits"])
}

fn run(frame: &FrameContext<'_>, tile: &mut Tile) {
    let geometry = frame
        .resources
        .get::<SceneGeometry>()
        .expect("planned after link");
    if frame.modes.detailed_stats {
        let mut cost = raystage_core::TraversalCost::default();
        let hits = tile
            .rays
            .iter()
            .map(|r| geometry.closest_counted(r, f64::INFINITY, &mut cost));
        tile.hits.extend(hits);
        tile.counters.bvh_nodes_visited += cost.bvh_nodes;
        tile.counters.primitive_tests += cost.primitives;
    } else {
        // Chunks of rays from one origin (a pinhole camera's samples) go as bundles. Single
        // rays' hits are written in place: collecting them by value copied each 56-byte hit
        // out of a temporary just written field by field (a store-forwarding stall).
        for rays in tile.rays.chunks(LANES) {
            match RayBundle::try_from_rays(rays) {
                Some(bundle) => geometry.closest_bundle(&bundle, f64::INFINITY, &mut tile.hits),
                None => {
                    for r in rays {
                        tile.hits.push(None);
                        let slot = tile.hits.last_mut().expect("just pushed");
                        geometry.closest_to(r, f64::INFINITY, slot);
                    }
                }
            }
        }
    }
    let pixels = tile.pixel_count();
    if let Some(c) = &mut tile.capture {
        // The first sample of each pixel stands for the pixel in the debug images.
        for i in 0..pixels {
            let k = i * frame.spp as usize;
            let ray = &tile.rays[k];
            match &tile.hits[k] {
                Some(h) => {
                    let s = geometry.surface(ray, h);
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
    }
}
