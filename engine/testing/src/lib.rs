//! Contract tests for raystage plugins: the properties every implementation of a plugin trait
//! must have, checked with proptest on the cases a plugin's test describes.
//!
//! A plugin crate adds `raystage-testing` as a dev-dependency and calls one contract per type
//! from a `#[test]`: a strategy of instances (the sizes, positions and parameters worth
//! testing) and, for shapes, how to pick a point on the surface. The contract generates the
//! rays, hits and lanes, and checks every query the engine makes against the others.
//!
//! From `plugins/shapes/tests/contract.rs` (not compiled here: this crate does not depend on
//! the shapes it tests):
//!
//! ```ignore
//! #[test]
//! fn sphere() {
//!     let spheres = placed().prop_map(|(radius, center)| Sphere { center, radius });
//!     ShapeContract::new(spheres, |s: &Sphere, u| {
//!         let n = unit_vector(u);
//!         Some(SurfacePoint::new(s.center + n * s.radius, n).clearance(s.radius))
//!     })
//!     .distance(|s, p| (p - s.center).length() - s.radius)
//!     .closed(|s| s.center)
//!     .run();
//! }
//! ```
//!
//! One module per contract, each a builder with `run()`:
//!
//! - [`bsdf`]: [`BsdfContract`], for BSDFs behind the minimal [`BsdfUnderTest`] trait
//!   (so that this crate need not depend on the plugin that defines them): Mitsuba's
//!   chi-square test of `sample` against `pdf`, `eval / pdf` against the sample weight,
//!   energy and reciprocity;
//! - [`shape`]: [`ShapeContract`], for [`raystage_core::Shape`];
//! - [`texture`]: [`TextureContract`], for [`raystage_core::Texture`].
//!
//! Contracts for lights, materials and integrators go in their own files the same way
//! (`light.rs`, `integrator.rs`): a builder over a strategy of cases, checks that return
//! [`TestCaseError`](proptest::test_runner::TestCaseError)s, and [`run_cases`] to run them.
//! The BSDF contract is statistical rather than property-based: a list of cases, each tested
//! with a million deterministic samples.

#![warn(missing_docs)]

pub mod bsdf;
pub mod shape;
pub mod texture;

pub use bsdf::{BsdfContract, BsdfUnderTest, Sampled};
pub use shape::{ShapeContract, SurfacePoint};
pub use texture::TextureContract;

use std::fmt::Debug;

use proptest::strategy::Strategy;
use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};
use raystage_core::{DVec2, DVec3};

/// Cases per contract when the test does not say: each case checks some 60 rays, 3 ray
/// groups and their hits, so a contract takes about a second in a release build.
pub const DEFAULT_CASES: u32 = 1024;

/// Runs `test` on `cases` values of `strategy` (or `PROPTEST_CASES` of them when that is
/// set, for a deeper run) and panics with the smallest failing value. Failures are saved
/// next to `source_file` (as `proptest!` does, in `<test file>.proptest-regressions`) and
/// replayed first on the next run.
pub fn run_cases<V: Debug>(
    source_file: &'static str,
    cases: u32,
    strategy: &impl Strategy<Value = V>,
    test: impl Fn(V) -> Result<(), proptest::test_runner::TestCaseError>,
) {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(cases);
    let config = Config {
        cases,
        source_file: Some(source_file),
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    if let Err(e) = runner.run(strategy, test) {
        panic!("{e}\n{runner}");
    }
}

/// The unit vector at `u` in `[0, 1)^2`, uniform over the sphere (`u.x` picks the height,
/// `u.y` the azimuth): a helper for surface samplers.
#[must_use]
pub fn unit_vector(u: DVec2) -> DVec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * u.y;
    DVec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// An ulp-scale unit: `f64::EPSILON` times the largest magnitude among `v` (never zero).
fn ulps(v: &[f64]) -> f64 {
    f64::EPSILON * v.iter().fold(f64::MIN_POSITIVE, |m, x| m.max(x.abs()))
}
