//! `cargo run --release -p raystage-bvh --example vs_obvhs -- MESH.obj RAYS.bin [--repeat R]`:
//! build time and closest-hit throughput of raystage-bvh and obvhs 0.4 (CWBVH,
//! its own Möller-Trumbore triangle test) on the same rays, 1 and 2 threads, in one run.

use std::time::{Duration, Instant};

use glam034::Vec3A;
use obvhs::{
    BvhBuildParams, cwbvh::builder::build_cwbvh_from_tris, ray::RayHit, triangle::Triangle,
};
use rayon::prelude::*;
use raystage_bvh::{TriangleBvh, bench, rayfile, rayfile::HitRecord};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn time<T>(repeat: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut runs = Vec::new();
    let mut out = None;
    for _ in 0..repeat {
        let t0 = Instant::now();
        out = Some(f());
        runs.push(t0.elapsed().as_secs_f64());
    }
    (median(runs), out.unwrap())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let repeat = args
        .iter()
        .position(|a| a == "--repeat")
        .map_or(5, |i| args[i + 1].parse().unwrap());
    let (mesh, rays) = (&args[0], &args[1]);
    let (v, f) = bench::load_obj(mesh)?;
    let rays = rayfile::read_rays(rays)?;
    let n = rays.len() as f64;
    let v3a = |p: glam::Vec3| Vec3A::new(p.x, p.y, p.z);
    let tris: Vec<Triangle> = f
        .iter()
        .map(|t| Triangle {
            v0: v3a(v[t[0] as usize]),
            v1: v3a(v[t[1] as usize]),
            v2: v3a(v[t[2] as usize]),
        })
        .collect();
    let orays: Vec<obvhs::ray::Ray> = rays
        .iter()
        .map(|r| obvhs::ray::Ray::new_inf(v3a(r.origin), v3a(r.dir)))
        .collect();
    println!(
        "{} triangles, {} rays, median of {repeat}",
        f.len(),
        rays.len()
    );
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        pool.install(|| -> Result<(), raystage_bvh::BuildError> {
            let (tb, bvh) = time(repeat, || TriangleBvh::build(&v, &f));
            let bvh = bvh?;
            let (tc, ours) = time(repeat, || bench::cast_rays(&bvh, &rays));
            println!(
                "[{threads} thr] ours         build {:7.2} ms  {:6.2} Mrays/s  {:.1} B/tri",
                tb * 1e3,
                n / tc / 1e6,
                bvh.stats().bytes_per_triangle
            );
            for (name, params) in [
                ("obvhs fast  ", BvhBuildParams::fast_build()),
                ("obvhs medium", BvhBuildParams::medium_build()),
            ] {
                let (tb, cw) = time(repeat, || build_cwbvh_from_tris(&tris, params, &mut Duration::default()));
                // Triangles in leaf order, as obvhs's own examples do for speed.
                let leaf_tris: Vec<Triangle> = cw.primitive_indices.iter().map(|&i| tris[i as usize]).collect();
                let (tc, hits) = time(repeat, || {
                    orays
                        .par_iter()
                        .with_min_len(bench::CHUNK)
                        .map(|r| {
                            let mut hit = RayHit::none();
                            if cw.ray_traverse(*r, &mut hit, |ray, id| leaf_tris[id].intersect(ray)) {
                                HitRecord {
                                    prim: cw.primitive_indices[hit.primitive_id as usize] as i32,
                                    t: hit.t,
                                }
                            } else {
                                HitRecord::MISS
                            }
                        })
                        .collect::<Vec<_>>()
                });
                let c = rayfile::compare_hits(&hits, &ours);
                println!(
                    "[{threads} thr] {name} build {:7.2} ms  {:6.2} Mrays/s  agree with ours {:.5}%, same tri {:.5}%, max rel dt {:.2e}",
                    tb * 1e3,
                    n / tc / 1e6,
                    100.0 * c.hit_miss_agree,
                    100.0 * c.same_triangle,
                    c.max_rel_t_diff
                );
            }
            Ok(())
        })?;
    }
    Ok(())
}
