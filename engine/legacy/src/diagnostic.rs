//! Diagnostics: positions in source files and rustc-style messages about them.

use std::fmt;
use std::path::Path;

pub use raystage_core::snippet::MAX_EXCERPT_CHARS;
use raystage_core::snippet::{Snippet, excerpt};

/// Longest source token quoted inside a diagnostic *message*, in characters.
const MAX_QUOTED_CHARS: usize = 40;

/// How serious a [`Diagnostic`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Severity {
    /// The file cannot be loaded.
    Error,
    /// The file loads, but something in it is probably not what the author meant.
    Warning,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        })
    }
}

pub use raystage_core::snippet::Location;

/// One message about a source file. `Display` prints it like rustc:
///
/// ```text
/// error: unknown command `camera-zom:`
///   --> scenes/x.nic:4:1
///    |
///  4 | camera-zom: 2
///    | ^^^^^^^^^^^
///    = help: did you mean `camera-zoom:`?
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// Where the problem is.
    pub location: Location,
    /// What is wrong, one line, no trailing period.
    pub message: String,
    /// The source line, or a window of at most [`MAX_EXCERPT_CHARS`] characters of it around
    /// the column (marked with `...` where cut); tabs and control characters become spaces.
    pub line_text: String,
    /// The characters of `line_text` to underline: `(start, len)`, in characters.
    pub highlight: (usize, usize),
    /// An optional hint on how to fix it.
    pub help: Option<String>,
}

impl Diagnostic {
    /// Adds a help line.
    #[must_use]
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }

    /// True for [`Severity::Error`].
    #[must_use]
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// Builds a diagnostic for bytes `start..start+len` of `text` (one source line without
    /// its line terminator). Out-of-range or mid-character offsets are clamped, never panic.
    pub(crate) fn at(
        severity: Severity,
        file: &Path,
        line: u32,
        text: &str,
        start: usize,
        len: usize,
        message: impl Into<String>,
    ) -> Self {
        let start = floor_char_boundary(text, start.min(text.len()));
        let end = floor_char_boundary(text, start.saturating_add(len).min(text.len()));
        let col = text[..start].chars().count();
        let span = text[start..end].chars().count().max(1);
        let (line_text, highlight) = excerpt(text, col, span);
        Diagnostic {
            severity,
            location: Location {
                file: file.to_path_buf(),
                line,
                column: u32::try_from(col + 1).unwrap_or(u32::MAX),
            },
            message: message.into(),
            line_text,
            highlight,
            help: None,
        }
    }
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Quotes a source token for a message, shortened so messages stay short.
pub(crate) fn quote(token: &str) -> String {
    let mut chars = token.chars();
    let head: String = chars.by_ref().take(MAX_QUOTED_CHARS).collect();
    if chars.next().is_some() {
        format!("`{head}...`")
    } else {
        format!("`{head}`")
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        Snippet {
            severity: match self.severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
            },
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_matches_rustc_style() {
        let d = Diagnostic::at(
            Severity::Error,
            Path::new("scenes/x.nic"),
            4,
            "camera-zom: 2",
            0,
            11,
            "unknown command `camera-zom:`",
        )
        .with_help("did you mean `camera-zoom:`?");
        let expected = "error: unknown command `camera-zom:`\n  --> scenes/x.nic:4:1\n   |\n 4 | camera-zom: 2\n   | ^^^^^^^^^^^\n   = help: did you mean `camera-zoom:`?";
        assert_eq!(d.to_string(), expected);
    }

    #[test]
    fn long_lines_are_windowed() {
        let line = format!("{}bad{}", "a ".repeat(5000), " b".repeat(5000));
        let d = Diagnostic::at(Severity::Error, Path::new("f"), 1, &line, 10000, 3, "m");
        assert_eq!(d.location.column, 10001);
        assert!(d.line_text.chars().count() <= MAX_EXCERPT_CHARS + 6);
        let (s, n) = d.highlight;
        let shown: String = d.line_text.chars().skip(s).take(n).collect();
        assert_eq!(shown, "bad");
    }

    #[test]
    fn quote_shortens() {
        assert_eq!(quote("abc"), "`abc`");
        assert!(quote(&"x".repeat(1000)).len() < 50);
    }
}
