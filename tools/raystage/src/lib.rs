//! The `raystage` command line: scene loading by format, and the subcommands.

pub mod diagnostics;
pub mod scene_load;

pub use scene_load::{SceneFormat, load_scene};
