//! A procedural marble texture for raystage, added as a plugin: one crate, one registration
//! line.
//!
//! | component | plugin | stage |
//! |---|---|---|
//! | `Marble` | [`MarblePlugin`] | `gather-marble` |
//!
//! The pattern is built on [`noise::Perlin`], a seeded 3-D gradient noise implemented here
//! (deterministic, no global state), summed into turbulence and bent through a sine.

pub mod marble;
pub mod noise;
pub mod plugin;

pub use marble::{Marble, MarbleTexture};
pub use noise::Perlin;
pub use plugin::MarblePlugin;
