//! A Wavefront OBJ reader (geometry only), shared by the legacy `obj:` command and the
//! engine's mesh plugin.
//!
//! Supports `v`, `vt`, `vn` and `f` with `a`, `a/b`, `a//c`, `a/b/c` vertices, 1-based and
//! negative (relative) indices. Polygons are triangulated as a fan `(v0, vi, vi+1)` in file
//! order, the same triangle numbering as `reftools/raybench.py`'s `load_obj`. Other
//! statements (`o g s usemtl mtllib l p` ...) are ignored. Coordinates are returned exactly as
//! written: no axis flip (the legacy z negation is the caller's job, see
//! [`crate::ObjImport::negate_z`]).

use std::path::Path;

use crate::diagnostic::{Diagnostic, Severity, quote};
use crate::error::LegacyError;

/// One triangle: 0-based indices into the mesh's arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ObjTriangle {
    /// Indices into [`ObjMesh::positions`].
    pub v: [u32; 3],
    /// Indices into [`ObjMesh::texcoords`], when every vertex of the face had one.
    pub vt: Option<[u32; 3]>,
    /// Indices into [`ObjMesh::normals`], when every vertex of the face had one.
    pub vn: Option<[u32; 3]>,
}

/// A triangulated OBJ mesh.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObjMesh {
    /// `v x y z` (a 4th `w` or colour values are ignored).
    pub positions: Vec<[f64; 3]>,
    /// `vt u [v]` (`v` defaults to 0, a 3rd value is ignored).
    pub texcoords: Vec<[f64; 2]>,
    /// `vn x y z`, as written (not normalised).
    pub normals: Vec<[f64; 3]>,
    /// Triangles in file order, polygons fan-triangulated.
    pub triangles: Vec<ObjTriangle>,
}

/// Reads and parses an OBJ file.
pub fn read_obj(path: &Path) -> Result<ObjMesh, LegacyError> {
    let bytes = std::fs::read(path).map_err(|source| LegacyError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    if let Some(nul) = bytes.iter().position(|&b| b == 0) {
        // Reuse the scene check for its "not a text file" message.
        crate::lexer::check_text(&bytes[..=nul], path)?;
    }
    // OBJ exporters write names in any 8-bit encoding; only geometry matters, so be lenient.
    let text = String::from_utf8_lossy(&bytes);
    parse_obj_str(&text, path)
}

/// Parses OBJ text; `file` names it in diagnostics.
pub fn parse_obj_str(text: &str, file: &Path) -> Result<ObjMesh, LegacyError> {
    let mut p = ObjParser {
        file,
        mesh: ObjMesh::default(),
        errors: Vec::new(),
        forward: Vec::new(),
    };
    for (number, line) in crate::lexer::lines(text) {
        p.line(number, line);
        if p.errors.len() >= MAX_ERRORS {
            break;
        }
    }
    p.check_forward(text);
    if p.errors.is_empty() {
        Ok(p.mesh)
    } else {
        Err(LegacyError::Parse(p.errors))
    }
}

const MAX_ERRORS: usize = 20;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Position,
    Texcoord,
    Normal,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Position => "vertex",
            Kind::Texcoord => "texture coordinate",
            Kind::Normal => "normal",
        }
    }
}

/// A positive index beyond the elements read so far. Valid if the file defines the element
/// later (raybench's reader allows that), so it is checked at the end of the file.
struct Forward {
    kind: Kind,
    index: i64,
    line: u32,
    start: usize,
    len: usize,
}

struct ObjParser<'f> {
    file: &'f Path,
    mesh: ObjMesh,
    errors: Vec<Diagnostic>,
    forward: Vec<Forward>,
}

fn offset_in(line: &str, part: &str) -> usize {
    // `part` is a subslice of `line`: its offset is the pointer difference.
    (part.as_ptr() as usize).saturating_sub(line.as_ptr() as usize)
}

impl ObjParser<'_> {
    fn error(&mut self, number: u32, line: &str, part: &str, message: String) {
        let d = Diagnostic::at(
            Severity::Error,
            self.file,
            number,
            line,
            offset_in(line, part),
            part.len(),
            message,
        );
        self.errors.push(d);
    }

    fn line(&mut self, number: u32, raw: &str) {
        let line = raw.split('#').next().unwrap_or("");
        let mut words = line.split_ascii_whitespace();
        let Some(keyword) = words.next() else { return };
        match keyword {
            "v" => {
                if let Some([x, y, z]) = self.reals::<3>(number, raw, keyword, &mut words, 3) {
                    self.mesh.positions.push([x, y, z]);
                }
            }
            "vt" => {
                if let Some([u, v]) = self.reals::<2>(number, raw, keyword, &mut words, 1) {
                    self.mesh.texcoords.push([u, v]);
                }
            }
            "vn" => {
                if let Some([x, y, z]) = self.reals::<3>(number, raw, keyword, &mut words, 3) {
                    self.mesh.normals.push([x, y, z]);
                }
            }
            "f" => self.face(number, raw, keyword, words),
            _ => {}
        }
    }

    /// Reads up to `N` numbers, at least `required`; missing optional ones are 0.
    fn reals<'a, const N: usize>(
        &mut self,
        number: u32,
        raw: &'a str,
        keyword: &'a str,
        words: &mut impl Iterator<Item = &'a str>,
        required: usize,
    ) -> Option<[f64; N]> {
        let mut out = [0.0; N];
        let mut last = keyword;
        for (i, slot) in out.iter_mut().enumerate() {
            let Some(w) = words.next() else {
                if i < required {
                    let msg = format!("`{keyword}` needs {required} numbers, found {i}");
                    self.error(number, raw, &raw[offset_in(raw, last) + last.len()..], msg);
                    return None;
                }
                break;
            };
            last = w;
            match w.parse::<f64>() {
                Ok(x) if x.is_finite() => *slot = x,
                Ok(_) => {
                    self.error(number, raw, w, format!("number {} is not finite", quote(w)));
                    return None;
                }
                Err(_) => {
                    self.error(number, raw, w, format!("malformed number {}", quote(w)));
                    return None;
                }
            }
        }
        Some(out)
    }

    fn face<'a>(
        &mut self,
        number: u32,
        raw: &'a str,
        keyword: &'a str,
        words: impl Iterator<Item = &'a str>,
    ) {
        let mut v: Vec<u32> = Vec::new();
        let mut vt: Vec<u32> = Vec::new();
        let mut vn: Vec<u32> = Vec::new();
        let (mut all_vt, mut all_vn) = (true, true);
        let mut count = 0usize;
        for w in words {
            count += 1;
            let mut parts = w.split('/');
            let p0 = parts.next().unwrap_or("");
            let p1 = parts.next();
            let p2 = parts.next();
            if parts.next().is_some() || p0.is_empty() || (p1 == Some("") && p2.is_none()) {
                self.error(
                    number,
                    raw,
                    w,
                    format!(
                        "malformed face vertex {}: expected `v`, `v/vt`, `v//vn` or `v/vt/vn`",
                        quote(w)
                    ),
                );
                return;
            }
            let Some(i) = self.index(number, raw, p0, Kind::Position) else {
                return;
            };
            v.push(i);
            match p1.filter(|s| !s.is_empty()) {
                Some(s) => match self.index(number, raw, s, Kind::Texcoord) {
                    Some(i) => vt.push(i),
                    None => return,
                },
                None => all_vt = false,
            }
            match p2.filter(|s| !s.is_empty()) {
                Some(s) => match self.index(number, raw, s, Kind::Normal) {
                    Some(i) => vn.push(i),
                    None => return,
                },
                None => all_vn = false,
            }
        }
        if count < 3 {
            let end = &raw[offset_in(raw, keyword)..];
            self.error(
                number,
                raw,
                end,
                format!("a face needs at least 3 vertices, found {count}"),
            );
            return;
        }
        for k in 1..v.len() - 1 {
            let fan = |a: &[u32]| [a[0], a[k], a[k + 1]];
            self.mesh.triangles.push(ObjTriangle {
                v: fan(&v),
                vt: all_vt.then(|| fan(&vt)),
                vn: all_vn.then(|| fan(&vn)),
            });
        }
    }

    fn count(&self, kind: Kind) -> usize {
        match kind {
            Kind::Position => self.mesh.positions.len(),
            Kind::Texcoord => self.mesh.texcoords.len(),
            Kind::Normal => self.mesh.normals.len(),
        }
    }

    /// Resolves an OBJ index to 0-based. Positive indices past the current count are kept
    /// and checked at end of file.
    fn index(&mut self, number: u32, raw: &str, s: &str, kind: Kind) -> Option<u32> {
        let n = self.count(kind);
        let Ok(i) = s.parse::<i64>() else {
            self.error(
                number,
                raw,
                s,
                format!("malformed {} index {}", kind.name(), quote(s)),
            );
            return None;
        };
        let resolved = if i > 0 {
            if i as u64 > u64::from(u32::MAX) {
                None
            } else {
                if i as usize > n {
                    self.forward.push(Forward {
                        kind,
                        index: i,
                        line: number,
                        start: offset_in(raw, s),
                        len: s.len(),
                    });
                }
                Some(i - 1)
            }
        } else if i < 0 {
            i64::try_from(n).ok().map(|n| n + i).filter(|&r| r >= 0)
        } else {
            None
        };
        match resolved.and_then(|r| u32::try_from(r).ok()) {
            Some(r) => Some(r),
            None => {
                let msg = range_message(kind, i, n);
                self.error(number, raw, s, msg);
                None
            }
        }
    }

    fn check_forward(&mut self, text: &str) {
        let forward = std::mem::take(&mut self.forward);
        let bad: Vec<&Forward> = forward
            .iter()
            .filter(|f| f.index as usize > self.count(f.kind))
            .collect();
        if bad.is_empty() {
            return;
        }
        let lines: Vec<&str> = crate::lexer::lines(text).map(|(_, l)| l).collect();
        for f in bad.into_iter().take(MAX_ERRORS) {
            let line = lines.get(f.line as usize - 1).copied().unwrap_or("");
            let msg = range_message(f.kind, f.index, self.count(f.kind));
            self.errors.push(Diagnostic::at(
                Severity::Error,
                self.file,
                f.line,
                line,
                f.start,
                f.len,
                msg,
            ));
        }
    }
}

fn range_message(kind: Kind, index: i64, n: usize) -> String {
    let name = kind.name();
    if index == 0 {
        format!("{name} index 0 is invalid: OBJ indices start at 1 (or count back from -1)")
    } else if n == 0 {
        format!("{name} index {index} is out of range: no {name}s are defined")
    } else {
        format!(
            "{name} index {index} is out of range: valid are 1..={n} or -{n}..=-1 ({n} {name}s defined so far)"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<ObjMesh, LegacyError> {
        parse_obj_str(s, Path::new("t.obj"))
    }

    #[test]
    fn forms_and_fans() {
        let m = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 2 0\nvt 0 0\nvt 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/1/1 4/2/1 5/1/1\nf 1//1 2//1 3//1\nf 1/2 2/1 3/2\n").unwrap();
        assert_eq!(m.triangles.len(), 5);
        assert_eq!(m.triangles[0].v, [0, 1, 2]);
        assert_eq!(m.triangles[1].v, [0, 2, 3]);
        assert_eq!(m.triangles[2].v, [0, 3, 4]);
        assert_eq!(m.triangles[2].vt, Some([0, 1, 0]));
        assert_eq!(m.triangles[3].vt, None);
        assert_eq!(m.triangles[3].vn, Some([0, 0, 0]));
        assert_eq!(m.triangles[4].vt, Some([1, 0, 1]));
        assert_eq!(m.triangles[4].vn, None);
        assert_eq!(m.texcoords[1], [1.0, 0.0]);
    }

    #[test]
    fn forward_references_are_checked_at_the_end() {
        assert_eq!(
            parse("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n")
                .unwrap()
                .triangles[0]
                .v,
            [0, 1, 2]
        );
        let e = parse("f 1 2 4\nv 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap_err();
        let d = &e.diagnostics()[0];
        assert_eq!((d.location.line, d.location.column), (1, 7));
        assert!(
            d.message.contains("vertex index 4 is out of range"),
            "{}",
            d.message
        );
    }

    #[test]
    fn bad_faces() {
        for (text, col, phrase) in [
            ("v 0 0 0\nf 1 1\n", 1, "at least 3 vertices"),
            ("v 0 0 0\nf 1 1 0\n", 7, "index 0 is invalid"),
            ("v 0 0 0\nf 1 1 -2\n", 7, "valid are 1..=1 or -1..=-1"),
            ("v 0 0 0\nf 1 1 1/\n", 7, "malformed face vertex"),
            ("v 0 0 0\nf 1 1 x\n", 7, "malformed vertex index"),
            (
                "v 0 0 0\nf 1 1 1/1\n",
                9,
                "no texture coordinates are defined",
            ),
        ] {
            let e = parse(text).unwrap_err();
            let d = &e.diagnostics()[0];
            assert_eq!((d.location.line, d.location.column), (2, col), "{text}");
            assert!(d.message.contains(phrase), "{}", d.message);
        }
    }

    #[test]
    fn bad_numbers() {
        let e = parse("v 1 2 nan\n").unwrap_err();
        assert!(e.diagnostics()[0].message.contains("not finite"));
        let e = parse("v 1 2x 3\n").unwrap_err();
        assert_eq!(e.diagnostics()[0].location.column, 5);
        let e = parse("v 1 2\n").unwrap_err();
        assert!(
            e.diagnostics()[0]
                .message
                .contains("needs 3 numbers, found 2")
        );
    }
}
