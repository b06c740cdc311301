//! raystage's integration tests: one binary, one module per concern.

mod common;
mod convergence;
mod debugging;
mod determinism;
mod features;
mod fidelity;
mod golden;
mod integrator_plugin;
mod legacy;
mod mitsuba;
mod pbr;
mod plan;
mod refraction;
mod robustness;
mod ron_errors;
mod ron_versions;
mod shading;
