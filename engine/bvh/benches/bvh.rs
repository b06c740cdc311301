//! Criterion benches: build over the bunny, closest-hit traversal of camera and
//! random rays. The mesh is read from `RAYSTAGE_BUNNY` or
//! `../../../shared/meshes/stanford-bunny.obj`; rays are generated here like
//! `raybench.py` makes them (fixed seed), 64k per batch, so each bench is short.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use raystage_bvh::{Ray, TriangleBvh, bench};

fn mesh() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let path = std::env::var("RAYSTAGE_BUNNY").unwrap_or_else(|_| {
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/meshes/stanford-bunny.obj"
        )
        .to_string()
    });
    bench::load_obj(&path).unwrap_or_else(|e| panic!("{path}: {e} (set RAYSTAGE_BUNNY)"))
}

fn rays(bounds: raystage_bvh::Aabb, camera: bool, n: usize) -> Vec<Ray> {
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let (c, ext) = (bounds.center(), bounds.extent());
    let side = (n as f32).sqrt() as usize;
    let h = 15f32.to_radians().tan();
    (0..side * side)
        .map(|i| {
            if camera {
                let eye = c + Vec3::new(0.0, 0.0, 2.2 * ext.max_element());
                let (x, y) = ((i % side) as f32, (i / side) as f32);
                let d = Vec3::new(
                    (2.0 * (x + 0.5) / side as f32 - 1.0) * h,
                    (1.0 - 2.0 * (y + 0.5) / side as f32) * h,
                    -1.0,
                );
                Ray::new(eye, d.normalize())
            } else {
                let u = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5).normalize_or(Vec3::X);
                let o = c + u * (1.5 * ext.length());
                let t = bounds.min + Vec3::new(rnd(), rnd(), rnd()) * ext;
                Ray::new(o, (t - o).normalize())
            }
        })
        .collect()
}

fn benches(c: &mut Criterion) {
    let (v, f) = mesh();
    let mut g = c.benchmark_group("bunny");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(2))
        .warm_up_time(Duration::from_millis(500));
    g.throughput(Throughput::Elements(f.len() as u64));
    g.bench_function("build", |b| {
        b.iter(|| TriangleBvh::build(black_box(&v), black_box(&f)).unwrap())
    });
    let bvh = TriangleBvh::build(&v, &f).unwrap();
    for (name, camera) in [("closest_hit_camera", true), ("closest_hit_random", false)] {
        let rays = rays(bvh.bounds(), camera, 1 << 16);
        g.throughput(Throughput::Elements(rays.len() as u64));
        g.bench_function(name, |b| {
            b.iter(|| {
                rays.iter()
                    .filter(|r| bvh.intersect(black_box(r), f32::INFINITY).is_some())
                    .count()
            })
        });
    }
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
