//! `.nic` text to [`LegacyScene`]: one pass over the lines, dispatching on the command table.
//!
//! Errors are collected (up to [`MAX_ERRORS`]) so one run reports several problems; a
//! missing referenced file or a broken OBJ mesh stops parsing at once.

use std::path::PathBuf;

use crate::commands::{self, Args, Cmd, CommandSpec, Scope};
use crate::diagnostic::{Diagnostic, Severity, quote};
use crate::error::LegacyError;
use crate::lexer::{self, BlockOpen, Cursor, Token};
use crate::obj;
use crate::paths;
use crate::scene::{
    Dialect, Item, LegacyCamera, LegacyObject, LegacyScene, ObjImport, ObjectKind, Resolution,
    SampleMethod, SourceInfo, TextureKind,
};

/// Parsing stops after this many errors: later ones are usually consequences.
const MAX_ERRORS: usize = 50;
/// Warnings kept; the rest are counted in one final warning.
const MAX_WARNINGS: usize = 200;
/// Largest magnitude accepted for a number: far beyond any sensible scene, and small enough
/// that squares and products of coordinates stay finite in f64 (and f32 after conversion
/// of squared distances is the renderer's business).
pub(crate) const MAX_MAGNITUDE: f64 = 1e18;

mod args;
mod geometry;
mod globals;
mod objects;

/// Parses checked text. See [`crate::parse_str`].
pub(crate) fn parse(text: &str, source: &SourceInfo) -> Result<LegacyScene, LegacyError> {
    let mut p = Parser::new(source);
    let mut block: Option<BlockOpen<'_>> = None;
    let mut last = (1u32, "");
    for (number, line) in lexer::lines(text) {
        last = (number, line);
        p.line(number, line, &mut block)?;
        if p.errors.len() >= MAX_ERRORS {
            return Err(LegacyError::Parse(p.errors));
        }
    }
    if let Some(open) = block {
        p.error(
            &Src::new(source, open.line, open.line_text),
            open.start,
            2,
            "unterminated block comment: this `/*` has no matching `*/`",
        );
    }
    p.finish(last.0, last.1)
}

/// One source line, for building diagnostics.
struct Src<'a> {
    source: &'a SourceInfo,
    number: u32,
    text: &'a str,
}

impl<'a> Src<'a> {
    fn new(source: &'a SourceInfo, number: u32, text: &'a str) -> Self {
        Src {
            source,
            number,
            text,
        }
    }

    fn diag(
        &self,
        severity: Severity,
        start: usize,
        len: usize,
        msg: impl Into<String>,
    ) -> Diagnostic {
        Diagnostic::at(
            severity,
            &self.source.name,
            self.number,
            self.text,
            start,
            len,
            msg,
        )
    }
}

/// A diagnostic prepared ahead for a check that can only run later (end of object/file).
type Anchor = Diagnostic;

/// The object being edited by property lines.
enum Current {
    /// No `object:` yet: properties are an error.
    None,
    /// The last `object:` line was invalid: its properties are skipped silently.
    Poisoned,
    /// `items[index]` is the current object.
    Object(Box<ObjState>),
}

struct ObjState {
    index: usize,
    anchor: Anchor,
    /// Triangle slots: `vert:` pushes to the front, `vertN:` sets a slot.
    slots: [Option<[f64; 3]>; 3],
    vert_lines: usize,
    normal_set: bool,
    radius_set: bool,
    texture_anchor: Option<Anchor>,
    image_anchor: Option<Anchor>,
}

struct Parser<'s> {
    source: &'s SourceInfo,
    resolution: Option<Resolution>,
    file_name: Option<String>,
    output_log: Option<String>,
    camera_origin: [f64; 3],
    focus: Option<[f64; 3]>,
    zoom: f64,
    supersample: u32,
    sample_method: SampleMethod,
    recursion: u32,
    ambient: [f64; 3],
    soft_shadows: Option<Anchor>,
    occlusion: bool,
    occlusion_samples: u32,
    occlusion_radius: f64,
    occlusion_method: SampleMethod,
    dialect: Dialect,
    items: Vec<Item>,
    current: Current,
    errors: Vec<Diagnostic>,
    warnings: Vec<Diagnostic>,
    dropped_warnings: usize,
}

fn quote_all(words: &[&str]) -> String {
    format!("`{}`", words.join("` `"))
}

impl<'s> Parser<'s> {
    fn new(source: &'s SourceInfo) -> Self {
        Parser {
            source,
            resolution: None,
            file_name: None,
            output_log: None,
            camera_origin: [0.0; 3],
            focus: None,
            zoom: 1.0,
            supersample: 1,
            sample_method: SampleMethod::Uniform,
            recursion: 0,
            ambient: [0.0; 3],
            soft_shadows: None,
            occlusion: false,
            occlusion_samples: 25,
            occlusion_radius: 1.0,
            occlusion_method: SampleMethod::Random,
            dialect: Dialect::Nic2016,
            items: Vec::new(),
            current: Current::None,
            errors: Vec::new(),
            warnings: Vec::new(),
            dropped_warnings: 0,
        }
    }

    fn push(&mut self, d: Diagnostic) {
        match d.severity {
            Severity::Error => self.errors.push(d),
            Severity::Warning if self.warnings.len() < MAX_WARNINGS => self.warnings.push(d),
            Severity::Warning => self.dropped_warnings += 1,
        }
    }

    fn error(&mut self, src: &Src<'_>, start: usize, len: usize, msg: impl Into<String>) {
        self.push(src.diag(Severity::Error, start, len, msg));
    }

    fn warn(&mut self, src: &Src<'_>, start: usize, len: usize, msg: impl Into<String>) {
        self.push(src.diag(Severity::Warning, start, len, msg));
    }

    fn line<'a>(
        &mut self,
        number: u32,
        text: &'a str,
        block: &mut Option<BlockOpen<'a>>,
    ) -> Result<(), LegacyError> {
        let src = Src::new(self.source, number, text);
        let mut cursor = Cursor::new(text, number, block);
        let Some(head) = cursor.next() else {
            return Ok(());
        };
        let Some(spec) = commands::lookup(head.text) else {
            self.unknown(&src, head);
            cursor.for_each(drop);
            return Ok(());
        };
        let mut args: Vec<Token<'a>> = Vec::with_capacity(spec.args.max());
        let mut extra = None;
        for t in cursor.by_ref() {
            if args.len() < spec.args.max() {
                args.push(t);
            } else {
                extra = Some(t);
                break;
            }
        }
        cursor.for_each(drop);
        if let Some(x) = extra {
            let msg = format!("extra text after `{}` {} ignored", spec.name, spec.form);
            self.push(
                src.diag(Severity::Warning, x.start, x.text.len(), msg)
                    .with_help("start comments with `//` or `#`"),
            );
        }
        if args.len() < spec.args.min() {
            let end = args
                .last()
                .map_or(head.start + head.text.len(), |t| t.start + t.text.len());
            let msg = format!(
                "`{}` takes {}: {}, found {}",
                spec.name,
                spec.args.describe(),
                spec.form,
                args.len()
            );
            self.push(
                src.diag(Severity::Error, end, 1, msg)
                    .with_help(spec.usage()),
            );
            return Ok(());
        }
        self.command(&src, spec, head, &args)
    }

    /// A first token that is not a command.
    fn unknown(&mut self, src: &Src<'_>, head: Token<'_>) {
        let t = head.text;
        if t.ends_with(':') {
            let mut d = src.diag(
                Severity::Error,
                head.start,
                t.len(),
                format!("unknown command {}", quote(t)),
            );
            if let Some(s) = commands::suggest_command(t) {
                d = d.with_help(format!("did you mean `{s}`?"));
            }
            self.push(d);
            return;
        }
        // `camera-zoom:2`: a known command glued to its argument.
        if let Some(colon) = t.find(':')
            && let Some(spec) = commands::lookup(&t[..=colon])
        {
            let d = src
                .diag(
                    Severity::Error,
                    head.start,
                    t.len(),
                    format!("missing space after `{}`", spec.name),
                )
                .with_help(format!("write `{} {}`", spec.name, &t[colon + 1..]));
            self.push(d);
            return;
        }
        let mut d = src.diag(
            Severity::Warning,
            head.start,
            t.len(),
            format!("ignored line {}: {} is not a command", src.number, quote(t)),
        );
        let with_colon = format!("{t}:");
        if commands::lookup(&with_colon).is_some() {
            d = d.with_help(format!(
                "did you mean `{with_colon}`? commands end with a colon"
            ));
        } else {
            d = d.with_help("comment it out with `//` or `#`");
        }
        self.push(d);
    }

    fn resolve(&self, t: Token<'_>, anchor: &Anchor, what: &str) -> Result<PathBuf, LegacyError> {
        paths::resolve(t.text, &self.source.base_dir).map_err(|tried| LegacyError::MissingFile {
            what: format!("{what} {}", quote(t.text)),
            tried,
            location: Some(anchor.location.clone()),
        })
    }

    fn finish(mut self, last_line: u32, last_text: &str) -> Result<LegacyScene, LegacyError> {
        self.end_object();
        let eof = Src::new(self.source, last_line, last_text);
        let end = last_text.len();
        if self.resolution.is_none()
            && !self
                .errors
                .iter()
                .any(|e| e.message.starts_with("`resolution:"))
        {
            self.push(
                eof.diag(
                    Severity::Error,
                    end,
                    1,
                    "missing `resolution:` (required): the file ends without one",
                )
                .with_help("add e.g. `resolution: 640 480 256` (width, height, output levels)"),
            );
        }
        if self.focus.is_none()
            && !self
                .errors
                .iter()
                .any(|e| e.message.starts_with("`camera-focus:"))
        {
            self.push(
                eof.diag(
                    Severity::Error,
                    end,
                    1,
                    "missing `camera-focus:` (required): the file ends without one",
                )
                .with_help("add e.g. `camera-focus: 0 1 0` (the view direction)"),
            );
        }
        let any_light_radius = self.items.iter().any(
            |i| matches!(i, Item::Object(o) if o.kind == ObjectKind::Light && o.radius != 0.0),
        );
        if let (Some(anchor), false) = (&self.soft_shadows, any_light_radius) {
            let mut d = anchor.clone();
            d.message = "`soft-shadows: 1` has no effect: no light has a non-zero `radius:`".into();
            self.push(d);
        }
        if self.dropped_warnings > 0 {
            let d = eof.diag(
                Severity::Warning,
                end,
                1,
                format!("{} more warnings not shown", self.dropped_warnings),
            );
            self.warnings.push(d);
        }
        // End-of-object checks ran late: restore file order (stable, so ties keep their order).
        self.errors.sort_by_key(|d| d.location.line);
        let (Some(resolution), Some(focus), true) =
            (self.resolution, self.focus, self.errors.is_empty())
        else {
            return Err(LegacyError::Parse(self.errors));
        };
        Ok(LegacyScene {
            source: self.source.name.clone(),
            dialect: self.dialect,
            resolution,
            file_name: self.file_name,
            output_log: self.output_log,
            camera: LegacyCamera {
                origin: self.camera_origin,
                focus,
                zoom: self.zoom,
            },
            supersample: self.supersample,
            sample_method: self.sample_method,
            recursion: self.recursion,
            ambient: self.ambient,
            soft_shadows: self.soft_shadows.is_some(),
            occlusion: self.occlusion,
            occlusion_samples: self.occlusion_samples,
            occlusion_radius: self.occlusion_radius,
            occlusion_method: self.occlusion_method,
            items: self.items,
            warnings: self.warnings,
        })
    }
}

enum Value {
    Reals([f64; 3]),
    Word(&'static str),
    None,
}

/// Byte range covering all of `args`.
fn span(args: &[Token<'_>]) -> (usize, usize) {
    match (args.first(), args.last()) {
        (Some(a), Some(b)) => (a.start, b.start + b.text.len() - a.start),
        _ => (0, 0),
    }
}

fn has_letters(s: &str) -> bool {
    s.bytes().any(|b| matches!(b, b'i' | b'I' | b'n' | b'N'))
}
