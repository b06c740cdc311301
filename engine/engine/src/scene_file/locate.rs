//! Finding a field inside a component's text, so that a validation error points at the field
//! at fault rather than at the end of the component, where the parser stood when it checked.

/// Byte offset of the field key `field` among the top-level fields of the value of the last
/// `"component":` entry before `end` (where that value ends), or `None` if it is not written
/// there (a defaulted field, or text this scanner does not follow).
#[must_use]
pub fn field_in_component(text: &str, end: usize, component: &str, field: &str) -> Option<usize> {
    let end = end.min(text.len());
    let head = text[..end].rfind(&format!("\"{component}\""))?;
    let mut s = Scanner {
        b: text.as_bytes(),
        at: head + component.len() + 2,
        end,
    };
    if s.significant()? != b':' {
        return None;
    }
    s.at += 1;
    let mut depth = 0usize;
    // The last significant byte before this one: keys follow `(` or `,` at depth 1.
    let mut prev = b':';
    while let Some(c) = s.significant() {
        match c {
            b'(' | b'[' | b'{' => depth += 1,
            b')' | b']' | b'}' => {
                depth = depth.checked_sub(1)?;
                if depth == 0 {
                    return None;
                }
            }
            b'"' => {
                s.skip_string();
                prev = c;
                continue;
            }
            c if c == b'_' || c.is_ascii_alphabetic() => {
                let start = s.at;
                while s.at < s.end && (s.b[s.at] == b'_' || s.b[s.at].is_ascii_alphanumeric()) {
                    s.at += 1;
                }
                if s.b.get(s.at) == Some(&b'"') || s.b.get(s.at) == Some(&b'#') {
                    // A raw string `r"..."` or `r#"..."#`.
                    if &s.b[start..s.at] == b"r" {
                        s.skip_raw_string();
                        prev = b'"';
                        continue;
                    }
                }
                let ident = &text[start..s.at];
                let is_key = depth == 1 && matches!(prev, b'(' | b',');
                prev = b'a';
                if is_key && ident == field && s.significant() == Some(b':') {
                    return Some(start);
                }
                continue;
            }
            _ => {}
        }
        prev = c;
        s.at += 1;
    }
    None
}

/// A cursor over RON text that steps over whitespace and comments.
struct Scanner<'a> {
    b: &'a [u8],
    at: usize,
    end: usize,
}

impl Scanner<'_> {
    /// The next byte that is not whitespace or inside a comment (the cursor moves to it).
    fn significant(&mut self) -> Option<u8> {
        loop {
            while self.at < self.end && self.b[self.at].is_ascii_whitespace() {
                self.at += 1;
            }
            if self.at >= self.end {
                return None;
            }
            match (self.b[self.at], self.b.get(self.at + 1)) {
                (b'/', Some(b'/')) => {
                    while self.at < self.end && self.b[self.at] != b'\n' {
                        self.at += 1;
                    }
                }
                (b'/', Some(b'*')) => self.skip_block_comment(),
                (c, _) => return Some(c),
            }
        }
    }

    /// From `/*` past its matching `*/` (RON block comments nest).
    fn skip_block_comment(&mut self) {
        let mut depth = 0usize;
        while self.at + 1 < self.end {
            match (self.b[self.at], self.b[self.at + 1]) {
                (b'/', b'*') => {
                    depth += 1;
                    self.at += 2;
                }
                (b'*', b'/') => {
                    depth -= 1;
                    self.at += 2;
                    if depth == 0 {
                        return;
                    }
                }
                _ => self.at += 1,
            }
        }
        self.at = self.end;
    }

    /// From an opening `"` past the closing one, honouring backslash escapes.
    fn skip_string(&mut self) {
        self.at += 1;
        while self.at < self.end {
            match self.b[self.at] {
                b'\\' => self.at += 2,
                b'"' => {
                    self.at += 1;
                    return;
                }
                _ => self.at += 1,
            }
        }
    }

    /// From the `#`s or `"` after `r` past the raw string's end (`"` and as many `#`s).
    fn skip_raw_string(&mut self) {
        let hashes = self.b[self.at..self.end]
            .iter()
            .take_while(|&&c| c == b'#')
            .count();
        self.at += hashes + 1;
        while self.at < self.end {
            if self.b[self.at] == b'"'
                && self.b[self.at + 1..self.end.min(self.at + 1 + hashes)]
                    .iter()
                    .filter(|&&c| c == b'#')
                    .count()
                    == hashes
            {
                self.at += 1 + hashes;
                return;
            }
            self.at += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::field_in_component;

    fn find(text: &str, component: &str, field: &str) -> Option<usize> {
        field_in_component(text, text.len(), component, field)
    }

    #[test]
    fn finds_a_top_level_key_of_the_last_entry() {
        let t = r#"{ "Sphere": (center: (0, 0, 1), radius: -1) }"#;
        assert_eq!(find(t, "Sphere", "radius"), t.find("radius"));
        assert_eq!(find(t, "Sphere", "center"), t.find("center"));
        assert_eq!(find(t, "Sphere", "scale"), None);
        let two = format!("{t},\n{t}");
        assert_eq!(find(&two, "Sphere", "radius"), two.rfind("radius"));
    }

    #[test]
    fn skips_nested_values_strings_and_comments() {
        let t = "\"Mesh\": Mesh( /* radius: 1 */ path: \"radius: (\", // radius: 2\n \
                 inner: (radius: 3), r#\"radius:\"#: 0, radius: 4)";
        let at = find(t, "Mesh", "radius").unwrap();
        assert!(t[at..].starts_with("radius: 4"), "{}", &t[at..]);
    }

    #[test]
    fn a_value_naming_the_field_is_not_its_key() {
        let t = r#""Name": "x", "Thing": (a: radius, radius: 1)"#;
        let at = find(t, "Thing", "radius").unwrap();
        assert!(t[at..].starts_with("radius: 1"));
    }
}
