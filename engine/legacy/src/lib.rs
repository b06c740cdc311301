//! The legacy `.nic` scene format of the 2016 C++ course ray tracer: a parser producing a
//! typed, validated [`LegacyScene`] with rustc-style [`Diagnostic`]s, and a Wavefront OBJ
//! reader ([`obj`]) shared with the engine's mesh plugin.
//!
//! The format is specified in `legacy-format.md`; this crate implements its sections 1-3, 5
//! and 7 and parses everything the renderer (section 4) needs. It renders nothing and depends
//! on no other engine crate.
//!
//! Decisions where the spec leaves a choice:
//! - Errors are collected (up to 50, in line order) into [`LegacyError::Parse`]; a missing
//!   `image:`/`obj:` file ([`LegacyError::MissingFile`]) or a broken mesh stops at once.
//! - Numbers: Rust float syntax (`.5`, `-.5e1`, `1e4`, leading `+`), finite, magnitude
//!   <= 1e18. Integers: plain digits only (`2.0`, `1e2` and negatives are rejected).
//!   `soft-shadows:`/`occlusion:` take exactly 0 or 1.
//! - A plane needs a non-zero `normal:`, a sphere a `radius:` > 0; a zero-area triangle or
//!   poly is an **error**, a non-planar poly a warning.
//! - `texture`, `texture-scale`, `color2`, `reflection`, `image`, `opacity`, `refraction`
//!   warn "has no effect" on lights; `color`, `color3`, `intensity` apply to every kind.
//! - `obj:` does not end the current object; the mesh keeps its file coordinates and
//!   [`ObjImport::negate_z`] tells the caller to flip z.
//! - Warnings are capped at 200 (plus one "N more warnings" line).
//!
//! ```
//! use raystage_legacy::{parse_str, SourceInfo, Item};
//! let scene = parse_str(
//!     "resolution: 64 48 256\ncamera-focus: 0 1 0\nobject: sphere\norigin: 0 5 0\nradius: 1\n",
//!     &SourceInfo::new("demo.nic", "."),
//! )
//! .unwrap();
//! assert_eq!(scene.items.len(), 1);
//! assert!(matches!(&scene.items[0], Item::Object(o) if o.radius == 1.0));
//! ```

#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod commands;
mod diagnostic;
mod error;
mod lexer;
pub mod obj;
mod parser;
pub mod paths;
mod scene;

use std::path::Path;

pub use diagnostic::{Diagnostic, Location, MAX_EXCERPT_CHARS, Severity};
pub use error::LegacyError;
pub use obj::{ObjMesh, ObjTriangle, parse_obj_str, read_obj};
pub use scene::{
    Dialect, Item, LegacyCamera, LegacyObject, LegacyScene, ObjImport, ObjectKind, Resolution,
    SampleMethod, SourceInfo, TextureKind,
};

/// Reads and parses a `.nic` file; `image:` and `obj:` paths resolve against its directory
/// first, then the working directory.
pub fn parse_file(path: &Path) -> Result<LegacyScene, LegacyError> {
    let bytes = std::fs::read(path).map_err(|source| LegacyError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_bytes(&bytes, &SourceInfo::for_file(path))
}

/// Parses raw file contents, rejecting binary data (NUL bytes, invalid UTF-8) with a
/// "not a text file" error that names the byte offset.
pub fn parse_bytes(bytes: &[u8], origin: &SourceInfo) -> Result<LegacyScene, LegacyError> {
    let text = lexer::check_text(bytes, &origin.name)?;
    parser::parse(text, origin)
}

/// Parses `.nic` text. `origin` names the text in diagnostics and gives the directory that
/// relative paths resolve against. Text containing NUL bytes is rejected as binary.
pub fn parse_str(text: &str, origin: &SourceInfo) -> Result<LegacyScene, LegacyError> {
    parse_bytes(text.as_bytes(), origin)
}
