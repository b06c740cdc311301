//! Built-in textures, each registered by its own plugin.
//!
//! | component | plugin | stage |
//! |---|---|---|
//! | `Solid` | [`SolidPlugin`] | `gather-solid` |
//! | `Checker` | [`CheckerPlugin`] | `gather-checker` |
//! | `Image` | [`ImagePlugin`] | `gather-images` |

pub mod checker;
pub mod image;
pub mod image_data;
pub mod solid;

pub use checker::{Checker, CheckerPlugin};
pub use image::{Image, ImagePlugin};
pub use solid::{Solid, SolidPlugin};
