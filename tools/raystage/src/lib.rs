//! The `raystage` command line: scene loading by format, and the subcommands.

pub mod converge;
pub mod diagnostics;
pub mod legacy_import;
pub mod scene_load;
pub mod threads;

pub use scene_load::{Loaded, SceneFormat, load_scene};
