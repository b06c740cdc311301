//! Numerical robustness: the catalog in `/work/shared/spec/robustness.md` (Part A) as tests.
//!
//! Every test is named `case_NN_...` after its catalog case, uses a fixed seed, and states what
//! it measures, the threshold and why. Geometry goes through the engine's own `SceneGeometry`
//! (built by running the pipeline up to `link`) with the engine's spawn rule
//! (`offset_ray_origin` with the hit's error bound, as `stages/shade.rs` does), so the tests
//! check what renders actually do. Results are summarised in `docs/robustness.md`.
//!
//! The geometric property tests use a small seeded generator ([`check_prop`]); the loaders'
//! fuzz properties use proptest (`prop_fuzz.rs`).

mod bvh;
mod fuzz;
mod input;
mod planes;
mod prop_fuzz;
mod props;
mod scenes;
mod shading;
mod spawn;
mod spheres;
mod triangles;

use hecs::World;
use raystage_core::float::offset_ray_origin;
use raystage_core::{Camera, DVec3, Ray, RenderSettings, SurfaceHit};
use raystage_engine::{Counters, Engine, Film, SceneGeometry, SceneHit};

/// The position Embree's watertightness tests use (catalog case 3): ulp here is 0.0156 in f32.
pub const FAR: DVec3 = DVec3::new(148_376.0, 1234.0, -223_423.0);

/// SplitMix64: a tiny deterministic generator for test inputs.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn f(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f()
    }
    /// Uniform on the unit sphere.
    pub fn dir(&mut self) -> DVec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f64::consts::TAU);
        let s = (1.0 - z * z).max(0.0).sqrt();
        DVec3::new(s * phi.cos(), s * phi.sin(), z)
    }
    /// Uniform in the cube [-1, 1]^3.
    pub fn cube(&mut self) -> DVec3 {
        DVec3::new(
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
        )
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Runs `prop` on `cases` inputs drawn by `gen` from a fixed seed; panics with the first failing
/// input (no shrinking: the seed and case index reproduce it).
pub fn check_prop<T: std::fmt::Debug>(
    name: &str,
    seed: u64,
    cases: usize,
    mut generate: impl FnMut(&mut Rng) -> T,
    mut prop: impl FnMut(&T) -> Result<(), String>,
) {
    let mut rng = Rng(seed);
    for i in 0..cases {
        let input = generate(&mut rng);
        if let Err(msg) = prop(&input) {
            panic!("{name}: case {i} of {cases} (seed {seed}) failed: {msg}\ninput: {input:?}");
        }
    }
}

/// A camera somewhere harmless (the `link` stage does not need one, rendering does).
pub fn camera() -> Camera {
    Camera::legacy(DVec3::new(0.0, -10.0, 1.0), DVec3::Y, 1.0)
}

/// Runs the pipeline up to `link`, and on through `build-bvh` when the plan builds a
/// top-level BVH (8 or more bounded primitives), on `world`; returns the engine holding the
/// geometry, so that queries go through whatever acceleration renders use.
pub fn linked(mut world: World) -> Engine {
    world.spawn((camera(),));
    let mut e = raystage_plugins::default_engine();
    e.set_scene(world, small(4, 4), None);
    let bvh = e.plan().entry("build-bvh").is_some_and(|p| p.run);
    e.run_until(if bvh { "build-bvh" } else { "link" })
        .expect("link");
    e
}

/// The engine's scene geometry.
pub fn geometry(e: &Engine) -> &SceneGeometry {
    e.resources().get::<SceneGeometry>().expect("linked")
}

/// Settings for a small render.
pub fn small(w: u32, h: u32) -> RenderSettings {
    RenderSettings {
        width: w,
        height: h,
        output: None,
        ..RenderSettings::default()
    }
}

/// Renders; returns the float film and the counters.
pub fn render(world: World, settings: RenderSettings) -> (Film, Counters) {
    let mut e = raystage_plugins::default_engine();
    e.set_scene(world, settings, None);
    let report = e.run().expect("render");
    let film = e.resources().get::<Film>().expect("film").clone();
    (film, report.counters)
}

/// Panics unless every pixel of the film is finite.
pub fn assert_finite(film: &Film, what: &str) {
    let bad = film.pixels.iter().filter(|p| !p.is_finite()).count();
    assert_eq!(bad, 0, "{what}: {bad} non-finite pixels in the film");
}

/// The engine's spawn rule (`stages/shade.rs::spawn`).
pub fn spawn(s: &SurfaceHit, dir: DVec3) -> Ray {
    Ray::new(offset_ray_origin(s.p, s.p_error, s.n, dir), dir)
}

/// Whether `ray` hits the very primitive of `hit` again (any `t > 0`).
pub fn rehits(g: &SceneGeometry, hit: &SceneHit, ray: &Ray) -> bool {
    g.sets()[hit.set as usize]
        .intersect_prim(hit.prim, ray, f64::INFINITY)
        .is_some()
}

/// Closest hit by brute force over every primitive of every table (the reference that any
/// acceleration structure must reproduce): `(t, set, prim)`.
pub fn brute_closest(g: &SceneGeometry, ray: &Ray) -> Option<(f64, u32, u32)> {
    let mut best: Option<(f64, u32, u32)> = None;
    for (si, set) in g.sets().iter().enumerate() {
        for p in 0..set.len() as u32 {
            if let Some(h) = set.intersect_prim(p, ray, f64::INFINITY)
                && best.is_none_or(|b| h.t < b.0)
            {
                best = Some((h.t, si as u32, p));
            }
        }
    }
    best
}
