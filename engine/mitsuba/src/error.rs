//! The crate's error type: every problem in a scene file carries its file, line and column
//! and prints rustc-style, quoting the line.

use std::fmt;
use std::path::PathBuf;

/// Longest excerpt of a source line quoted in a [`Diagnostic`], in characters.
use raystage_core::snippet::{Snippet, excerpt};

/// What kind of problem a [`Diagnostic`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// The text is not well-formed XML.
    Xml,
    /// The root is not `<scene version="3.x">`.
    Version,
    /// An element the subset does not have (`<include>`, `<medium>`, an unknown tag).
    UnknownElement,
    /// A plugin type the subset does not have (`<bsdf type="plastic">`).
    UnknownPlugin,
    /// A property a plugin does not take (Mitsuba's "unreferenced property").
    UnknownProperty,
    /// A property given with the wrong element (`<float name="max_depth">`).
    WrongType,
    /// A value that does not parse or is out of range.
    InvalidValue,
    /// A parameter, combination or structure outside the subset (an `area` emitter outside
    /// a shape, two BSDFs in a `twosided`, a non-uniform scale on a sphere).
    Unsupported,
    /// `$name` without a `<default>` or `-D`, or a `-D` the scene does not use.
    Parameter,
    /// A `<ref id>` naming no object, or an object of the wrong kind.
    Reference,
    /// A file the scene names does not exist.
    MissingFile,
}

pub use raystage_core::snippet::Location;

/// One error in a scene file. `Display` prints it like rustc:
///
/// ```text
/// error: <bsdf type="plastic"> is not supported
///   --> scene.xml:4:5
///    |
///  4 |     <bsdf type="plastic">
///    |     ^^^^^
///    = help: supported BSDFs: diffuse, conductor, roughconductor, ...
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// What kind of problem.
    pub kind: ErrorKind,
    /// Where.
    pub location: Location,
    /// What is wrong, one line.
    pub message: String,
    /// The source line (at most [`raystage_core::snippet::MAX_EXCERPT_CHARS`] characters of
    /// it).
    pub line_text: String,
    /// Characters of `line_text` to underline: `(start, len)`.
    pub highlight: (usize, usize),
    /// What is supported instead, or how to fix it.
    pub help: Option<String>,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Snippet {
            severity: "error",
            message: &self.message,
            location: &self.location,
            line: self.location.line,
            line_text: &self.line_text,
            highlight: self.highlight,
            help: self.help.as_deref(),
        }
        .fmt(f)
    }
}

/// Why a Mitsuba scene could not be converted.
#[derive(Debug, thiserror::Error)]
pub enum MitsubaError {
    /// The scene file could not be read.
    #[error("cannot read `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A problem at a place in the file.
    #[error("{0}")]
    Scene(Box<Diagnostic>),
    /// A `-D name=value` that is malformed or that the scene does not use.
    #[error("{message}")]
    Define {
        /// What is wrong.
        message: String,
    },
}

impl MitsubaError {
    /// The same error with `help` as its help line.
    #[must_use]
    pub(crate) fn with_help(mut self, help: String) -> Self {
        if let Self::Scene(d) = &mut self {
            d.help = Some(help);
        }
        self
    }

    /// The diagnostic's kind, for errors at a place in the file.
    #[must_use]
    pub fn kind(&self) -> Option<ErrorKind> {
        match self {
            Self::Scene(d) => Some(d.kind),
            _ => None,
        }
    }
}

/// The scene text and its name, for turning byte offsets into diagnostics.
pub(crate) struct Source<'a> {
    pub file: PathBuf,
    pub text: &'a str,
}

impl Source<'_> {
    /// An error at byte `at` underlining `len` bytes.
    pub fn error(
        &self,
        kind: ErrorKind,
        at: usize,
        len: usize,
        message: impl Into<String>,
        help: Option<String>,
    ) -> MitsubaError {
        let at = floor_boundary(self.text, at.min(self.text.len()));
        let start = self.text[..at].rfind('\n').map_or(0, |i| i + 1);
        let end = self.text[at..]
            .find('\n')
            .map_or(self.text.len(), |i| at + i);
        let line_no = self.text[..start].matches('\n').count() + 1;
        let full = self.text[start..end].trim_end_matches('\r');
        let col = self.text[start..at].chars().count();
        let span_end = floor_boundary(full, (at - start + len).min(full.len()).max(at - start));
        let span = full[(at - start).min(span_end)..span_end]
            .chars()
            .count()
            .max(1);
        let (shown, highlight) = excerpt(full, col, span);
        MitsubaError::Scene(Box::new(Diagnostic {
            kind,
            location: Location {
                file: self.file.clone(),
                line: u32::try_from(line_no).unwrap_or(u32::MAX),
                column: u32::try_from(col + 1).unwrap_or(u32::MAX),
            },
            message: message.into(),
            line_text: shown,
            highlight,
            help,
        }))
    }
}

fn floor_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prints_like_rustc() {
        let src = Source {
            file: PathBuf::from("s.xml"),
            text: "<scene version=\"3.0.0\">\n    <bsdf type=\"plastic\"/>\n</scene>\n",
        };
        let e = src.error(
            ErrorKind::UnknownPlugin,
            28,
            5,
            "<bsdf type=\"plastic\"> is not supported",
            Some("supported: diffuse".into()),
        );
        assert_eq!(
            e.to_string(),
            "error: <bsdf type=\"plastic\"> is not supported\n  --> s.xml:2:5\n   |\n 2 |     <bsdf type=\"plastic\"/>\n   |     ^^^^^\n   = help: supported: diffuse"
        );
        assert_eq!(e.kind(), Some(ErrorKind::UnknownPlugin));
    }

    #[test]
    fn offsets_past_the_end_and_long_lines_do_not_panic() {
        let long = format!("<a b=\"{}\"/>", "é".repeat(5000));
        let src = Source {
            file: PathBuf::from("s.xml"),
            text: &long,
        };
        let e = src.error(ErrorKind::Xml, 4001, 3, "m", None);
        let MitsubaError::Scene(d) = &e else {
            panic!("{e}")
        };
        assert!(d.line_text.chars().count() <= raystage_core::snippet::MAX_EXCERPT_CHARS + 6);
        let _ = src
            .error(ErrorKind::Xml, usize::MAX, 10, "m", None)
            .to_string();
    }
}
