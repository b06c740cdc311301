//! raystage's integration tests: one binary, one module per concern.

mod common;
mod convergence;
mod debugging;
mod determinism;
mod features;
mod golden;
mod legacy;
mod plan;
mod robustness;
mod ron_errors;
mod ron_versions;
mod shading;
