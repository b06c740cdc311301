//! Built-in textures, each registered by its own plugin.
//!
//! | component | plugin | stage |
//! |---|---|---|
//! | `Solid` | [`SolidPlugin`] | `gather-solid` |
//! | `Checker` | [`CheckerPlugin`] | `gather-checker` |

pub mod checker;
pub mod solid;

pub use checker::{Checker, CheckerPlugin};
pub use solid::{Solid, SolidPlugin};
