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
        // Runs of rays from one origin (a pinhole camera's samples) go as bundles; written in
        // place: collecting results by value copied each 56-byte hit out of a temporary just
        // written field by field (a store-forwarding stall).
        let start = tile.hits.len();
        tile.hits.resize(start + tile.rays.len(), None);
        let rays = &tile.rays[..];
        let hits = &mut tile.hits[start..];
        let mut k = 0;
        while k < rays.len() {
            let origin = rays[k].origin;
            let mut m = 1;
            while m < LANES && k + m < rays.len() && rays[k + m].origin == origin {
                m += 1;
            }
            if m == 1 {
                geometry.closest_to(&rays[k], f64::INFINITY, &mut hits[k]);
            } else {
                let mut bundle = RayBundle::new(origin, m);
                for (l, r) in rays[k..k + m].iter().enumerate() {
                    bundle.set_dir(l, r.dir);
                }
                geometry.closest_bundle(&bundle, f64::INFINITY, &mut hits[k..k + m]);
            }
            k += m;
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
