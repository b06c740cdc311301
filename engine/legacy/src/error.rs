//! The crate's error type.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::diagnostic::{Diagnostic, Location};

/// Why a scene or mesh could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LegacyError {
    /// A file could not be read.
    #[error("cannot read `{}`: {source}", path.display())]
    Io {
        /// The file that was being read.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The text is invalid. Holds every error found (at least one, at most a few dozen),
    /// in file order; `Display` prints them all rustc-style.
    #[error("{}", render(.0))]
    Parse(Vec<Diagnostic>),
    /// A file named by the scene (texture image, OBJ mesh) exists in none of the places tried.
    #[error("{}", render_missing(what, tried, location.as_ref()))]
    MissingFile {
        /// What was looked for, e.g. "texture image `earth.ppm`".
        what: String,
        /// Every path tried, in the order tried.
        tried: Vec<PathBuf>,
        /// The scene line that names the file.
        location: Option<Location>,
    },
}

impl LegacyError {
    /// The diagnostics of a [`LegacyError::Parse`]; empty for the other kinds.
    #[must_use]
    pub fn diagnostics(&self) -> &[Diagnostic] {
        match self {
            LegacyError::Parse(d) => d,
            _ => &[],
        }
    }
}

fn render(diags: &[Diagnostic]) -> String {
    let mut out = String::new();
    for (i, d) in diags.iter().enumerate() {
        if i > 0 {
            out.push_str("\n\n");
        }
        let _ = write!(out, "{d}");
    }
    if diags.len() > 1 {
        let _ = write!(out, "\n\n{} errors", diags.len());
    }
    out
}

fn render_missing(what: &str, tried: &[PathBuf], location: Option<&Location>) -> String {
    let mut out = String::new();
    if let Some(loc) = location {
        let _ = write!(out, "{loc}: ");
    }
    let _ = write!(out, "{what} not found; tried:");
    for p in tried {
        let _ = write!(out, "\n  {}", p.display());
    }
    out
}
