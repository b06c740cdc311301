//! raystage's integration tests: one binary, one module per concern.

mod common;
mod determinism;
mod golden;
mod plan;
mod ron_errors;
mod shading;
