//! The one rendering of a message about a place in a source file, rustc style, that every
//! scene format's errors use (legacy `.nic`, RON, Mitsuba XML):
//!
//! ```text
//! error: unknown command `camera-zom:`
//!   --> scenes/x.nic:4:1
//!    |
//!  4 | camera-zom: 2
//!    | ^^^^^^^^^^^
//!    = help: did you mean `camera-zoom:`?
//! ```

use std::fmt;
use std::path::PathBuf;

/// A position in a source file. `line` and `column` are 1-based; the column counts
/// characters (not bytes) of the original line.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Location {
    /// The file, as it was named to the reader (not canonicalised).
    pub file: PathBuf,
    /// 1-based line number.
    pub line: u32,
    /// 1-based character column.
    pub column: u32,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file.display(), self.line, self.column)
    }
}

/// Longest excerpt of a source line shown, in characters: hostile input can have a 10 MB
/// line; no more than this is ever copied or printed.
pub const MAX_EXCERPT_CHARS: usize = 200;

/// A message about a place in a source file, ready to print.
#[derive(Clone, Copy)]
pub struct Snippet<'a> {
    /// `error` or `warning`.
    pub severity: &'a str,
    /// What is wrong, one line.
    pub message: &'a str,
    /// `file:line:column`.
    pub location: &'a dyn fmt::Display,
    /// 1-based line number (the gutter).
    pub line: u32,
    /// The excerpt of the line ([`excerpt`]).
    pub line_text: &'a str,
    /// Characters of `line_text` to underline: `(start, len)`.
    pub highlight: (usize, usize),
    /// How to fix it, if known.
    pub help: Option<&'a str>,
}

impl fmt::Display for Snippet<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let number = self.line.to_string();
        let pad = " ".repeat(number.len() + 1);
        writeln!(f, "{}: {}", self.severity, self.message)?;
        writeln!(f, "{pad}--> {}", self.location)?;
        writeln!(f, "{pad} |")?;
        writeln!(f, " {number} | {}", self.line_text)?;
        write!(
            f,
            "{pad} | {}{}",
            " ".repeat(self.highlight.0),
            "^".repeat(self.highlight.1.max(1))
        )?;
        if let Some(help) = self.help {
            write!(f, "\n{pad} = help: {help}")?;
        }
        Ok(())
    }
}

/// A window of at most [`MAX_EXCERPT_CHARS`] characters of line `text` around character
/// `col` (0-based), `...` marking cuts, control characters as spaces; and where the `span`
/// characters from `col` fall in it: `(start, len)`, at least one character.
#[must_use]
pub fn excerpt(text: &str, col: usize, span: usize) -> (String, (usize, usize)) {
    // Keep some context to the left of the column, the rest to the right.
    let skip = if col + span.min(60) < MAX_EXCERPT_CHARS {
        0
    } else {
        col.saturating_sub(60)
    };
    let mut out = String::new();
    if skip > 0 {
        out.push_str("...");
    }
    let prefix = out.chars().count();
    let mut chars = text.chars().skip(skip);
    for c in chars.by_ref().take(MAX_EXCERPT_CHARS) {
        out.push(if c.is_control() { ' ' } else { c });
    }
    let cut = chars.next().is_some();
    let trimmed = out.trim_end().len();
    out.truncate(trimmed);
    if cut {
        out.push_str("...");
    }
    let shown = out.chars().count();
    let hl_start = (col - skip + prefix).min(shown);
    let hl_len = span.min(shown.saturating_sub(hl_start)).max(1);
    (out, (hl_start, hl_len))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_like_rustc() {
        let s = Snippet {
            severity: "error",
            message: "bad",
            location: &"x.nic:4:1",
            line: 4,
            line_text: "camera-zom: 2",
            highlight: (0, 11),
            help: Some("did you mean `camera-zoom:`?"),
        };
        assert_eq!(
            s.to_string(),
            "error: bad\n  --> x.nic:4:1\n   |\n 4 | camera-zom: 2\n   | ^^^^^^^^^^^\n   = help: did you mean `camera-zoom:`?"
        );
    }

    #[test]
    fn long_lines_are_windowed_around_the_column() {
        let line = "x".repeat(10_000) + "BAD" + &"y".repeat(10_000);
        let (text, (start, len)) = excerpt(&line, 10_000, 3);
        assert!(text.chars().count() <= MAX_EXCERPT_CHARS + 6);
        assert_eq!(
            text.chars().skip(start).take(len).collect::<String>(),
            "BAD"
        );
        let (text, hl) = excerpt("short", 99, 4);
        assert_eq!((text.as_str(), hl), ("short", (5, 1)));
    }
}
