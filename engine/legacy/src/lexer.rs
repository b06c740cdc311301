//! Text checks, line splitting and tokenising of `.nic` files, with comments removed.
//!
//! Comments (ours): `//` and `#` run to the end of the line; `/* ... */` may span lines.
//! Everything here is a single forward scan, so a 10 MB line costs linear time.

use std::path::Path;

use crate::diagnostic::{Diagnostic, Severity};
use crate::error::LegacyError;

/// Checks that `bytes` is text (UTF-8 without NUL bytes) and strips a UTF-8 byte-order mark.
pub(crate) fn check_text<'a>(bytes: &'a [u8], file: &Path) -> Result<&'a str, LegacyError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let bad = |offset: usize, what: &str| {
        let before = &bytes[..offset];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let col = offset
            - before
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |p| p + 1)
            + 1;
        let mut d = Diagnostic::at(
            Severity::Error,
            file,
            u32::try_from(line).unwrap_or(u32::MAX),
            "",
            0,
            0,
            format!("not a text file: {what} at byte offset {offset}"),
        );
        d.location.column = u32::try_from(col).unwrap_or(u32::MAX);
        LegacyError::Parse(vec![
            d.with_help("scene files are plain UTF-8 (or ASCII) text"),
        ])
    };
    // Report whichever problem comes first in the file.
    let nul = bytes.iter().position(|&b| b == 0);
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) if nul.is_none_or(|n| e.valid_up_to() < n) => {
            return Err(bad(e.valid_up_to(), "invalid UTF-8"));
        }
        Err(_) => "",
    };
    if let Some(n) = nul {
        return Err(bad(n, "NUL byte"));
    }
    check_line_lengths(text, file)?;
    Ok(text)
}

/// Longest line a scene may have. The longest real command is a few dozen bytes; a line this
/// long is a wrong file, and quoting it in diagnostics would flood the terminal.
pub const MAX_LINE_BYTES: usize = 64 * 1024;

fn check_line_lengths(text: &str, file: &Path) -> Result<(), LegacyError> {
    for (number, line) in lines(text) {
        if line.len() > MAX_LINE_BYTES {
            let excerpt: String = line.chars().take(60).collect();
            let d = Diagnostic::at(
                Severity::Error,
                file,
                number,
                &excerpt,
                0,
                excerpt.len(),
                format!(
                    "line {number} is {} bytes long; scene lines are at most {MAX_LINE_BYTES} bytes",
                    line.len()
                ),
            );
            return Err(LegacyError::Parse(vec![d.with_help(
                "is this a scene file? every command fits on a short line",
            )]));
        }
    }
    Ok(())
}

/// Splits text into `(line number, line without terminator)`; `\r\n` and `\n` both end a line.
pub(crate) fn lines(text: &str) -> impl Iterator<Item = (u32, &str)> {
    text.split('\n').enumerate().map(|(i, l)| {
        let number = u32::try_from(i + 1).unwrap_or(u32::MAX);
        (number, l.strip_suffix('\r').unwrap_or(l))
    })
}

/// A whitespace-separated word of a line, outside comments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Token<'a> {
    /// The word.
    pub text: &'a str,
    /// Byte offset of the word in its line.
    pub start: usize,
}

/// Where an unterminated `/*` opened.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BlockOpen<'a> {
    pub line: u32,
    pub line_text: &'a str,
    pub start: usize,
}

/// Tokens of one line. Must be run to the end (the parser drains it) so that a `/*` late in
/// the line opens a block comment for the following lines.
pub(crate) struct Cursor<'a, 's> {
    line: &'a str,
    number: u32,
    pos: usize,
    block: &'s mut Option<BlockOpen<'a>>,
}

impl<'a, 's> Cursor<'a, 's> {
    pub(crate) fn new(line: &'a str, number: u32, block: &'s mut Option<BlockOpen<'a>>) -> Self {
        Cursor {
            line,
            number,
            pos: 0,
            block,
        }
    }
}

fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | 0x0b | 0x0c)
}

impl<'a> Iterator for Cursor<'a, '_> {
    type Item = Token<'a>;

    fn next(&mut self) -> Option<Token<'a>> {
        let bytes = self.line.as_bytes();
        loop {
            if self.block.is_some() {
                match self.line[self.pos..].find("*/") {
                    Some(i) => {
                        self.pos += i + 2;
                        *self.block = None;
                    }
                    None => {
                        self.pos = bytes.len();
                        return None;
                    }
                }
            }
            while self.pos < bytes.len() && is_space(bytes[self.pos]) {
                self.pos += 1;
            }
            let rest = &bytes[self.pos..];
            if rest.is_empty() || rest.starts_with(b"//") || rest[0] == b'#' {
                self.pos = bytes.len();
                return None;
            }
            if rest.starts_with(b"/*") {
                *self.block = Some(BlockOpen {
                    line: self.number,
                    line_text: self.line,
                    start: self.pos,
                });
                self.pos += 2;
                continue;
            }
            let start = self.pos;
            while self.pos < bytes.len() {
                let b = bytes[self.pos];
                let next = bytes.get(self.pos + 1).copied();
                if is_space(b) || b == b'#' || (b == b'/' && matches!(next, Some(b'/' | b'*'))) {
                    break;
                }
                self.pos += 1;
            }
            // All delimiters are ASCII, so `start..pos` lies on char boundaries.
            return Some(Token {
                text: &self.line[start..self.pos],
                start,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(text: &str) -> Vec<Vec<String>> {
        let mut block = None;
        lines(text)
            .map(|(n, l)| {
                Cursor::new(l, n, &mut block)
                    .map(|t| t.text.to_string())
                    .collect()
            })
            .collect()
    }

    #[test]
    fn comments_are_removed() {
        assert_eq!(
            words("a b // c\nd#e\n/* x\n y */ f /* g */ h\r\n/*   \r\nz\n*/   \r\n"),
            vec![
                vec!["a", "b"],
                vec!["d"],
                vec![],
                vec!["f", "h"],
                vec![],
                vec![],
                vec![],
                vec![],
            ]
        );
    }

    #[test]
    fn columns_are_byte_offsets() {
        let mut block = None;
        let t: Vec<_> = Cursor::new("  ab\tcd", 1, &mut block).collect();
        assert_eq!(
            t[0],
            Token {
                text: "ab",
                start: 2
            }
        );
        assert_eq!(
            t[1],
            Token {
                text: "cd",
                start: 5
            }
        );
    }

    #[test]
    fn binary_is_rejected() {
        let e = check_text(b"abc\nde\0f", Path::new("x")).unwrap_err();
        let e = &e.diagnostics()[0];
        assert_eq!((e.location.line, e.location.column), (2, 3));
        assert!(e.message.contains("byte offset 6"));
        assert!(check_text(b"ok\n\xff", Path::new("x")).is_err());
        assert_eq!(check_text(b"\xEF\xBB\xBFok", Path::new("x")).unwrap(), "ok");
    }
}
