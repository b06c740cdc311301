//! The XML document as a tree of elements, with `$name` parameters substituted and byte
//! offsets kept for diagnostics.

use std::collections::{BTreeMap, BTreeSet};

use crate::error::{ErrorKind, MitsubaError, Source};

/// Deepest nesting read (a real scene is a handful deep; this bounds the recursion).
const MAX_DEPTH: usize = 64;

/// An attribute, its value substituted.
#[derive(Debug)]
pub(crate) struct Attr {
    pub name: String,
    pub value: String,
    /// Byte offset of the value in the file.
    pub at: usize,
    /// Byte length of the value as written.
    pub len: usize,
}

/// An element.
#[derive(Debug)]
pub(crate) struct Element {
    pub tag: String,
    /// Byte offset of `<`.
    pub at: usize,
    pub attrs: Vec<Attr>,
    pub children: Vec<Element>,
}

impl Element {
    /// The attribute `name`, if present.
    pub fn attr(&self, name: &str) -> Option<&Attr> {
        self.attrs.iter().find(|a| a.name == name)
    }

    /// Length of `<tag`, for underlining.
    pub fn tag_len(&self) -> usize {
        self.tag.len() + 1
    }

    /// How the element is shown in messages: `<bsdf type="diffuse">`.
    pub fn describe(&self) -> String {
        match self.attr("type") {
            Some(t) => format!("<{} type=\"{}\">", self.tag, t.value),
            None => format!("<{}>", self.tag),
        }
    }

    /// An error pointing at the element's tag.
    pub fn error(
        &self,
        src: &Source<'_>,
        kind: ErrorKind,
        message: impl Into<String>,
        help: Option<String>,
    ) -> MitsubaError {
        src.error(kind, self.at, self.tag_len(), message, help)
    }

    /// The attribute `name`, or an error saying the element needs it.
    pub fn required(&self, src: &Source<'_>, name: &str) -> Result<&Attr, MitsubaError> {
        self.attr(name).ok_or_else(|| {
            self.error(
                src,
                ErrorKind::InvalidValue,
                format!("{} needs a `{name}` attribute", self.describe()),
                None,
            )
        })
    }

    /// Errors on attributes other than `allowed`.
    pub fn check_attrs(&self, src: &Source<'_>, allowed: &[&str]) -> Result<(), MitsubaError> {
        match self
            .attrs
            .iter()
            .find(|a| !allowed.contains(&a.name.as_str()))
        {
            Some(a) => Err(src.error(
                ErrorKind::UnknownProperty,
                a.at.saturating_sub(a.name.len() + 2),
                a.name.len(),
                format!("unknown attribute `{}` on <{}>", a.name, self.tag),
                Some(format!("<{}> takes: {}", self.tag, allowed.join(", "))),
            )),
            None => Ok(()),
        }
    }
}

/// An attribute's error, underlining its value.
pub(crate) fn attr_error(
    src: &Source<'_>,
    a: &Attr,
    kind: ErrorKind,
    message: impl Into<String>,
    help: Option<String>,
) -> MitsubaError {
    src.error(kind, a.at, a.len, message, help)
}

/// A parsed document: the `<scene>` element and the parameters it declared.
pub(crate) struct Document {
    pub root: Element,
}

/// Parses `src`, checks the root and its version, and substitutes parameters: a `-D` value
/// (`defines`) wins over the scene's `<default>`.
pub(crate) fn parse(
    src: &Source<'_>,
    defines: &[(String, String)],
) -> Result<Document, MitsubaError> {
    let doc = roxmltree::Document::parse(src.text).map_err(|e| {
        let p = e.pos();
        src.error(
            ErrorKind::Xml,
            offset_of(src.text, p.row, p.col),
            1,
            format!("malformed XML: {}", xml_message(&e)),
            None,
        )
    })?;
    let root = doc.root_element();
    let at = root.range().start;
    let tag = root.tag_name().name();
    if tag != "scene" {
        return Err(src.error(
            ErrorKind::UnknownElement,
            at,
            tag.len() + 1,
            format!("the root element is <{tag}>, not <scene>"),
            Some("a scene file is `<scene version=\"3.0.0\"> ... </scene>`".into()),
        ));
    }
    check_version(src, root)?;

    // Parameters: `<default>` children of the scene, then -D on top.
    let mut params: BTreeMap<String, String> = BTreeMap::new();
    let mut declared = BTreeSet::new();
    for d in root
        .children()
        .filter(|n| n.is_element() && n.tag_name().name() == "default")
    {
        let name = d.attribute("name");
        let value = d.attribute("value");
        let (Some(name), Some(value)) = (name, value) else {
            return Err(src.error(
                ErrorKind::InvalidValue,
                d.range().start,
                8,
                "<default> needs `name` and `value` attributes",
                None,
            ));
        };
        if !declared.insert(name.to_string()) {
            return Err(src.error(
                ErrorKind::InvalidValue,
                d.range().start,
                8,
                format!("parameter `{name}` has two <default>s"),
                None,
            ));
        }
        params.insert(name.to_string(), value.to_string());
    }
    for (k, v) in defines {
        params.insert(k.clone(), v.clone());
    }
    let mut used = BTreeSet::new();
    let root = build(src, root, &params, &mut used, 0)?;
    for (k, _) in defines {
        if !declared.contains(k) && !used.contains(k) {
            return Err(MitsubaError::Define {
                message: format!(
                    "-D {k}=...: {} has no <default name=\"{k}\"> and uses no `${k}`",
                    src.file.display()
                ),
            });
        }
    }
    Ok(Document { root })
}

fn xml_message(e: &roxmltree::Error) -> String {
    // roxmltree's messages end with "at L:C"; the location is printed separately.
    let s = e.to_string();
    match s.rfind(" at ") {
        Some(i) if s[i + 4..].contains(':') => s[..i].to_string(),
        _ => s,
    }
}

fn check_version(src: &Source<'_>, root: roxmltree::Node<'_, '_>) -> Result<(), MitsubaError> {
    let help = Some("this reader takes Mitsuba 3 scenes: `<scene version=\"3.0.0\">`".to_string());
    let Some(v) = root.attribute_node("version") else {
        return Err(src.error(
            ErrorKind::Version,
            root.range().start,
            6,
            "<scene> has no `version` attribute",
            help,
        ));
    };
    let major = v.value().split('.').next().unwrap_or("").trim();
    if major != "3" {
        return Err(src.error(
            ErrorKind::Version,
            v.range_value().start,
            v.value().len(),
            format!(
                "scene version `{}` is not supported: the subset read is Mitsuba 3's",
                v.value()
            ),
            help,
        ));
    }
    Ok(())
}

fn build(
    src: &Source<'_>,
    node: roxmltree::Node<'_, '_>,
    params: &BTreeMap<String, String>,
    used: &mut BTreeSet<String>,
    depth: usize,
) -> Result<Element, MitsubaError> {
    let tag = node.tag_name().name().to_string();
    if depth > MAX_DEPTH {
        return Err(src.error(
            ErrorKind::Unsupported,
            node.range().start,
            tag.len() + 1,
            format!("elements nested more than {MAX_DEPTH} deep"),
            None,
        ));
    }
    let is_default = tag == "default";
    let mut attrs = Vec::new();
    for a in node.attributes() {
        let r = a.range_value();
        let value = if is_default {
            a.value().to_string()
        } else {
            substitute(src, a.value(), r.start, params, used)?
        };
        attrs.push(Attr {
            name: a.name().to_string(),
            value,
            at: r.start,
            len: r.len(),
        });
    }
    let mut children = Vec::new();
    for c in node.children() {
        if c.is_element() {
            let child_tag = c.tag_name().name();
            if child_tag == "default" {
                if depth > 0 {
                    return Err(src.error(
                        ErrorKind::Unsupported,
                        c.range().start,
                        8,
                        "<default> must be a direct child of <scene>",
                        None,
                    ));
                }
                continue;
            }
            children.push(build(src, c, params, used, depth + 1)?);
        } else if c.is_text() && c.text().is_some_and(|t| !t.trim().is_empty()) {
            let t = c.text().unwrap_or("").trim();
            let lead = c.text().unwrap_or("").len() - c.text().unwrap_or("").trim_start().len();
            return Err(src.error(
                ErrorKind::UnknownElement,
                c.range().start + lead,
                t.len(),
                format!("unexpected text inside <{tag}>"),
                Some("values are written as attributes: `<float name=\"x\" value=\"1\"/>`".into()),
            ));
        }
    }
    Ok(Element {
        tag,
        at: node.range().start,
        attrs,
        children,
    })
}

/// Replaces every `$name` in `value` (at byte `at` of the file).
fn substitute(
    src: &Source<'_>,
    value: &str,
    at: usize,
    params: &BTreeMap<String, String>,
    used: &mut BTreeSet<String>,
) -> Result<String, MitsubaError> {
    if !value.contains('$') {
        return Ok(value.to_string());
    }
    let mut out = String::new();
    let mut rest = value;
    let mut offset = 0;
    while let Some(i) = rest.find('$') {
        out.push_str(&rest[..i]);
        let after = &rest[i + 1..];
        let n = after
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(after.len());
        let name = &after[..n];
        if name.is_empty() {
            out.push('$');
        } else {
            match params.get(name) {
                Some(v) => {
                    out.push_str(v);
                    used.insert(name.to_string());
                }
                None => {
                    return Err(src.error(
                        ErrorKind::Parameter,
                        at + offset + i,
                        n + 1,
                        format!("undefined parameter `${name}`"),
                        Some(format!(
                            "declare it with <default name=\"{name}\" value=\"...\"/> or pass \
                             -D {name}=VALUE"
                        )),
                    ));
                }
            }
        }
        offset += i + 1 + n;
        rest = &after[n..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Byte offset of 1-based (`row`, `col` in characters).
fn offset_of(text: &str, row: u32, col: u32) -> usize {
    let mut start = 0;
    for _ in 1..row {
        match text[start..].find('\n') {
            Some(i) => start += i + 1,
            None => return text.len(),
        }
    }
    let line = &text[start..];
    start
        + line
            .char_indices()
            .nth(col.saturating_sub(1) as usize)
            .map_or(line.len(), |(i, _)| i)
}
