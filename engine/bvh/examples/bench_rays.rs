//! `cargo run --release -p raystage-bvh --example bench_rays -- MESH.obj RAYS.bin
//! [--threads N] [--repeat R] [--hits OUT.bin] [--count]`: build time, bytes/triangle, Mrays/s.

use raystage_bvh::{bench, rayfile};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (mut pos, mut threads, mut repeat, mut hits_out, mut count) =
        (Vec::new(), 1usize, 5usize, None, false);
    let mut cpu = false;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--threads" => threads = args.next().ok_or("--threads N")?.parse()?,
            "--repeat" => repeat = args.next().ok_or("--repeat R")?.parse()?,
            "--count" => count = true,
            "--cpu" => cpu = true,
            "--hits" => hits_out = Some(args.next().ok_or("--hits OUT.bin")?),
            _ => pos.push(a),
        }
    }
    let [mesh, rays] = pos.as_slice() else {
        return Err(
            "usage: bench_rays MESH.obj RAYS.bin [--threads N] [--repeat R] [--hits OUT.bin]"
                .into(),
        );
    };
    let (v, f) = bench::load_obj(mesh)?;
    let rays = rayfile::read_rays(rays)?;
    let r = bench::bench_rays(&v, &f, &rays, threads, repeat)?;
    let s = &r.stats;
    println!(
        "ours: {} triangles ({} skipped); build {:.2} ms (median of {}); {} nodes, {} leaves, depth {}, SAH {:.1}; {:.1} bytes/triangle",
        s.triangles,
        s.skipped_triangles,
        1e3 * r.build_seconds,
        r.build_runs.len(),
        s.nodes,
        s.leaves,
        s.max_depth,
        s.sah_cost,
        s.bytes_per_triangle
    );
    let runs: Vec<String> = r.cast_runs.iter().map(|t| format!("{:.4}", t)).collect();
    println!(
        "ours: {} rays, {} thread(s): {:.2} Mrays/s (median; runs {} s), hit {:.1}%",
        rays.len(),
        threads,
        r.mrays_per_sec,
        runs.join(" "),
        100.0 * r.hit_fraction
    );
    if count {
        use raystage_bvh::{TraversalCounters, TriangleBvh};
        let bvh = TriangleBvh::build(&v, &f)?;
        let mut c = TraversalCounters::default();
        for r in &rays {
            let _ = bvh.intersect_counted(r, f32::INFINITY, &mut c);
        }
        let n = rays.len().max(1) as f64;
        println!(
            "ours: per ray {:.2} nodes visited, {:.2} triangles tested",
            c.nodes_visited as f64 / n,
            c.triangles_tested as f64 / n
        );
    }
    if cpu {
        // CPU time of the casting runs (all threads of the process, from
        // /proc/self/task/*/schedstat): less sensitive than wall time to other
        // processes taking the CPU away, not to their cache and memory traffic.
        use raystage_bvh::TriangleBvh;
        let bvh = TriangleBvh::build(&v, &f)?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        let mut builds = Vec::new();
        for _ in 0..repeat.max(1) {
            let c0 = cpu_ns();
            let b = pool.install(|| TriangleBvh::build(&v, &f))?;
            builds.push((cpu_ns() - c0) as f64 * 1e-6);
            drop(b);
        }
        let s: Vec<String> = builds.iter().map(|t| format!("{t:.2}")).collect();
        println!("ours: build cpu ms {}", s.join(" "));
        let mut runs = Vec::new();
        for _ in 0..repeat.max(1) {
            let c0 = cpu_ns();
            pool.install(|| bench::cast_rays(&bvh, &rays));
            runs.push((cpu_ns() - c0) as f64 * 1e-9);
        }
        let s: Vec<String> = runs.iter().map(|t| format!("{t:.4}")).collect();
        runs.sort_by(f64::total_cmp);
        println!(
            "ours: cpu {:.2} Mrays/CPU-s (median; cpu runs {} s)",
            rays.len() as f64 / runs[runs.len() / 2] / 1e6,
            s.join(" ")
        );
    }
    if let Some(p) = hits_out {
        rayfile::write_hits(&p, &r.hits)?;
    }
    Ok(())
}

/// Sum of the run times of all threads of this process, nanoseconds.
fn cpu_ns() -> u64 {
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return 0;
    };
    dir.filter_map(|e| std::fs::read_to_string(e.ok()?.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .sum()
}
