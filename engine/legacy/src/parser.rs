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
                    .with_help(format!("`{}` {}: {}", spec.name, spec.form, spec.help)),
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

    // ---- argument conversion -------------------------------------------------------------

    fn real(&mut self, src: &Src<'_>, spec: &CommandSpec, t: Token<'_>) -> Option<f64> {
        let bad = |what: String| {
            src.diag(Severity::Error, t.start, t.text.len(), what)
                .with_help(format!("`{}` {}", spec.name, spec.form))
        };
        let d = match t.text.parse::<f64>() {
            Ok(x) if x.is_finite() && x.abs() <= MAX_MAGNITUDE => return Some(x),
            Ok(x) if x.is_nan() || has_letters(t.text) => bad(format!(
                "`{}`: {} is not a finite number",
                spec.name,
                quote(t.text)
            )),
            Ok(_) => bad(format!(
                "`{}`: {} is too large: numbers are limited to magnitude {MAX_MAGNITUDE:e}",
                spec.name,
                quote(t.text)
            )),
            Err(_) => bad(format!("`{}`: invalid number {}", spec.name, quote(t.text))),
        };
        self.push(d);
        None
    }

    fn reals<const N: usize>(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        args: &[Token<'_>],
    ) -> Option<[f64; N]> {
        let mut out = [0.0; N];
        let mut ok = true;
        for (slot, &t) in out.iter_mut().zip(args) {
            match self.real(src, spec, t) {
                Some(x) => *slot = x,
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    fn int(&mut self, src: &Src<'_>, spec: &CommandSpec, t: Token<'_>) -> Option<u32> {
        let s = t.text.strip_prefix('+').unwrap_or(t.text);
        if !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()) {
            if let Ok(v) = s.parse::<u32>() {
                return Some(v);
            }
            self.error(
                src,
                t.start,
                t.text.len(),
                format!("`{}`: {} is too large", spec.name, quote(t.text)),
            );
            return None;
        }
        let why = match t.text.parse::<f64>() {
            Ok(x) if x < 0.0 => "must not be negative",
            Ok(x) if x.is_finite() && x.fract() != 0.0 => "fractions are not allowed",
            Ok(_) => "write it as plain digits",
            Err(_) => "not a number",
        };
        let d = src
            .diag(
                Severity::Error,
                t.start,
                t.text.len(),
                format!(
                    "`{}` takes whole numbers, found {}: {why}",
                    spec.name,
                    quote(t.text)
                ),
            )
            .with_help(format!("`{}` {}", spec.name, spec.form));
        self.push(d);
        None
    }

    fn ints(&mut self, src: &Src<'_>, spec: &CommandSpec, args: &[Token<'_>]) -> Option<Vec<u32>> {
        let mut out = Vec::with_capacity(args.len());
        for &t in args {
            out.push(self.int(src, spec, t));
        }
        out.into_iter().collect()
    }

    fn flag(&mut self, src: &Src<'_>, spec: &CommandSpec, t: Token<'_>) -> Option<bool> {
        match self.int(src, spec, t)? {
            0 => Some(false),
            1 => Some(true),
            _ => {
                self.error(
                    src,
                    t.start,
                    t.text.len(),
                    format!("`{}` takes 0 or 1, found {}", spec.name, quote(t.text)),
                );
                None
            }
        }
    }

    fn word(&mut self, src: &Src<'_>, spec: &CommandSpec, t: Token<'_>) -> Option<&'static str> {
        let Args::Word(words) = spec.args else {
            return None;
        };
        if let Some(w) = words.iter().find(|w| **w == t.text) {
            return Some(w);
        }
        let mut d = src.diag(
            Severity::Error,
            t.start,
            t.text.len(),
            format!(
                "`{}`: unknown value {}; valid are {}",
                spec.name,
                quote(t.text),
                quote_all(words)
            ),
        );
        if let Some(s) = commands::nearest(t.text, words.iter().copied()) {
            d = d.with_help(format!("did you mean `{s}`?"));
        }
        self.push(d);
        None
    }

    fn positive(&mut self, src: &Src<'_>, spec: &CommandSpec, t: Token<'_>) -> Option<f64> {
        let x = self.real(src, spec, t)?;
        if x > 0.0 {
            Some(x)
        } else {
            self.error(
                src,
                t.start,
                t.text.len(),
                format!("`{}` must be > 0, found {}", spec.name, quote(t.text)),
            );
            None
        }
    }

    fn method(&mut self, src: &Src<'_>, spec: &CommandSpec, t: Token<'_>) -> Option<SampleMethod> {
        Some(match self.word(src, spec, t)? {
            "random" => SampleMethod::Random,
            _ => SampleMethod::Uniform,
        })
    }

    // ---- commands ------------------------------------------------------------------------

    fn command(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        head: Token<'_>,
        args: &[Token<'_>],
    ) -> Result<(), LegacyError> {
        if let Scope::Object(kinds) = spec.scope {
            return self.property(src, spec, kinds, head, args);
        }
        let Some(&a0) = args.first() else {
            return Ok(());
        };
        match spec.cmd {
            Cmd::Resolution => self.resolution(src, spec, head, args),
            Cmd::FileName => self.file_name = Some(a0.text.to_string()),
            Cmd::Output => self.output_log = Some(a0.text.to_string()),
            Cmd::CameraOrigin => {
                if let Some(v) = self.reals::<3>(src, spec, args) {
                    self.camera_origin = v;
                }
            }
            Cmd::CameraFocus => {
                if let Some(v) = self.reals::<3>(src, spec, args) {
                    self.camera_focus(src, head, args, v);
                }
            }
            Cmd::CameraZoom => {
                if let Some(z) = self.positive(src, spec, a0) {
                    self.zoom = z;
                }
            }
            Cmd::Supersample => {
                if let Some(n) = self.int(src, spec, a0) {
                    if n < 1 {
                        self.warn(
                            src,
                            a0.start,
                            a0.text.len(),
                            "`supersample:` below 1 means 1",
                        );
                    }
                    self.supersample = n.max(1);
                }
            }
            Cmd::SampleMethod => {
                if let Some(m) = self.method(src, spec, a0) {
                    self.sample_method = m;
                }
            }
            Cmd::Recursion => {
                if let Some(n) = self.int(src, spec, a0) {
                    self.recursion = n;
                }
            }
            Cmd::Ambient => {
                if let Some(v) = self.reals::<3>(src, spec, args) {
                    self.ambient = v;
                }
            }
            Cmd::SoftShadows => {
                if let Some(on) = self.flag(src, spec, a0) {
                    self.soft_shadows =
                        on.then(|| src.diag(Severity::Warning, head.start, head.text.len(), ""));
                }
            }
            Cmd::Occlusion => {
                if let Some(on) = self.flag(src, spec, a0) {
                    self.occlusion = on;
                }
            }
            Cmd::OcclusionSamples => {
                self.dialect = Dialect::Nic2020;
                if let Some(n) = self.int(src, spec, a0) {
                    if n == 0 {
                        self.error(
                            src,
                            a0.start,
                            a0.text.len(),
                            "`occlusion-samples:` must be at least 1",
                        );
                    } else {
                        self.occlusion_samples = n;
                    }
                }
            }
            Cmd::OcclusionRadius => {
                self.dialect = Dialect::Nic2020;
                if let Some(r) = self.positive(src, spec, a0) {
                    self.occlusion_radius = r;
                }
            }
            Cmd::OcclusionMethod => {
                self.dialect = Dialect::Nic2020;
                if let Some(m) = self.method(src, spec, a0) {
                    self.occlusion_method = m;
                }
            }
            Cmd::ShadowSample => {
                let parsed = self.real(src, spec, a0).is_some();
                if parsed {
                    self.warn(
                        src,
                        head.start,
                        head.text.len(),
                        "`shadow-sample:` has no effect (the original parsed and ignored it)",
                    );
                }
            }
            Cmd::Obj => self.obj(src, a0)?,
            Cmd::Object => self.object(src, spec, head, a0),
            _ => {}
        }
        Ok(())
    }

    fn resolution(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        head: Token<'_>,
        args: &[Token<'_>],
    ) {
        let Some(v) = self.ints(src, spec, args) else {
            return;
        };
        if v.len() == 4 {
            self.dialect = Dialect::Nic2020;
        }
        let (w, h, d, div) = (v[0], v[1], v[2], v.get(3).copied().unwrap_or(1));
        let mut ok = true;
        for (i, name) in [(0, "width"), (1, "height")] {
            if v[i] == 0 {
                self.error(
                    src,
                    args[i].start,
                    args[i].text.len(),
                    format!("`resolution:` {name} must be at least 1"),
                );
                ok = false;
            }
        }
        if !(2..=256).contains(&d) {
            let msg = format!("`resolution:` levels D must be in 2..=256, found {d}");
            self.push(
                src.diag(Severity::Error, args[2].start, args[2].text.len(), msg)
                    .with_help("D is the number of output levels: PPM maxval is D-1, 256 = 8 bit"),
            );
            ok = false;
        }
        if args.len() == 4 && (div == 0 || (w > 0 && w / div == 0) || (h > 0 && h / div == 0)) {
            let msg = format!(
                "`resolution:` divisor {div} must be at least 1 and leave at least 1 pixel ({w}x{h} / {div})"
            );
            self.error(src, args[3].start, args[3].text.len(), msg);
            ok = false;
        }
        let _ = head;
        if ok {
            self.resolution = Some(Resolution {
                width: w,
                height: h,
                levels: d,
                div,
            });
        }
    }

    fn camera_focus(&mut self, src: &Src<'_>, head: Token<'_>, args: &[Token<'_>], v: [f64; 3]) {
        let (start, len) = span(args);
        let horizontal = v[0].hypot(v[1]);
        let length = horizontal.hypot(v[2]);
        let msg = if length == 0.0 {
            "`camera-focus:` is the zero vector: it is a view direction and must not be zero"
        } else if horizontal <= 1e-12 * length {
            "`camera-focus:` is parallel to the z axis: the camera basis is undefined there"
        } else {
            self.focus = Some(v);
            return;
        };
        let _ = head;
        self.push(
            src.diag(Severity::Error, start, len, msg).with_help(
                "the camera has no roll; its left vector is normalize(-y, x, 0), so x and y must not both be 0",
            ),
        );
    }

    fn obj(&mut self, src: &Src<'_>, a0: Token<'_>) -> Result<(), LegacyError> {
        let anchor = src.diag(Severity::Error, a0.start, a0.text.len(), "");
        let path = self.resolve(a0, &anchor, "OBJ mesh")?;
        let mesh = obj::read_obj(&path).map_err(|e| match e {
            LegacyError::Parse(mut diags) => {
                for d in &mut diags {
                    if d.help.is_none() {
                        d.help = Some(format!(
                            "in the mesh imported by `obj:` at {}",
                            anchor.location
                        ));
                    }
                }
                LegacyError::Parse(diags)
            }
            other => other,
        })?;
        self.items.push(Item::Mesh(ObjImport {
            path,
            location: anchor.location,
            mesh,
            negate_z: true,
        }));
        Ok(())
    }

    fn resolve(&self, t: Token<'_>, anchor: &Anchor, what: &str) -> Result<PathBuf, LegacyError> {
        paths::resolve(t.text, &self.source.base_dir).map_err(|tried| LegacyError::MissingFile {
            what: format!("{what} {}", quote(t.text)),
            tried,
            location: Some(anchor.location.clone()),
        })
    }

    fn object(&mut self, src: &Src<'_>, spec: &CommandSpec, head: Token<'_>, a0: Token<'_>) {
        self.end_object();
        let Some(kind) = self.word(src, spec, a0).and_then(ObjectKind::from_keyword) else {
            self.current = Current::Poisoned;
            return;
        };
        let anchor = src.diag(
            Severity::Error,
            head.start,
            a0.start + a0.text.len() - head.start,
            "",
        );
        self.items.push(Item::Object(LegacyObject::new(
            kind,
            anchor.location.clone(),
        )));
        self.current = Current::Object(Box::new(ObjState {
            index: self.items.len() - 1,
            anchor,
            slots: [None; 3],
            vert_lines: 0,
            normal_set: false,
            radius_set: false,
            texture_anchor: None,
            image_anchor: None,
        }));
    }

    fn property(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        kinds: &[ObjectKind],
        head: Token<'_>,
        args: &[Token<'_>],
    ) -> Result<(), LegacyError> {
        let kind = match &self.current {
            Current::None => {
                let d = src
                    .diag(
                        Severity::Error,
                        head.start,
                        head.text.len(),
                        format!("`{}` must follow an `object: TYPE` line", spec.name),
                    )
                    .with_help("start an object first, e.g. `object: sphere`");
                self.push(d);
                return Ok(());
            }
            Current::Poisoned => return Ok(()),
            Current::Object(st) => match &self.items[st.index] {
                Item::Object(o) => o.kind,
                Item::Mesh(_) => return Ok(()),
            },
        };
        if !kinds.contains(&kind) {
            let names: Vec<&str> = kinds.iter().map(|k| k.keyword()).collect();
            let d = src
                .diag(
                    Severity::Warning,
                    head.start,
                    head.text.len(),
                    format!("`{}` has no effect on {}", spec.name, kind.keyword()),
                )
                .with_help(format!("`{}` applies to: {}", spec.name, names.join(", ")));
            self.push(d);
            return Ok(());
        }
        let Some(&a0) = args.first() else {
            return Ok(());
        };
        let whole = span(args);
        // Convert first (needs &mut self), then store.
        let value = match spec.args {
            Args::Reals(_) => {
                let mut v = [0.0; 3];
                let Some(r) = self.reals::<3>(src, spec, args) else {
                    return Ok(());
                };
                v.copy_from_slice(&r[..3]);
                Value::Reals(v)
            }
            Args::Word(_) => match self.word(src, spec, a0) {
                Some(w) => Value::Word(w),
                None => return Ok(()),
            },
            Args::Path => Value::None,
            Args::Ints { .. } => return Ok(()),
        };
        let v = match value {
            Value::Reals(v) => v,
            _ => [0.0; 3],
        };
        let diag = |sev: Severity, msg: String| src.diag(sev, a0.start, a0.text.len(), msg);
        let mut out: Vec<Diagnostic> = Vec::new();
        let Current::Object(st) = &mut self.current else {
            return Ok(());
        };
        let Some(Item::Object(o)) = self.items.get_mut(st.index) else {
            return Ok(());
        };
        match spec.cmd {
            Cmd::Origin => o.origin = v,
            Cmd::Normal => {
                if v == [0.0; 3] {
                    // Counts as given, so the object is not reported again as lacking one.
                    st.normal_set = true;
                    out.push(src.diag(
                        Severity::Error,
                        whole.0,
                        whole.1,
                        "`normal:` is the zero vector; a plane needs a non-zero normal",
                    ));
                } else {
                    o.normal = v;
                    st.normal_set = true;
                }
            }
            Cmd::Radius => {
                let r = v[0];
                st.radius_set = true;
                if r < 0.0 || (r == 0.0 && kind == ObjectKind::Sphere) {
                    let need = if kind == ObjectKind::Sphere {
                        "> 0"
                    } else {
                        ">= 0 (0 = point light)"
                    };
                    out.push(diag(
                        Severity::Error,
                        format!(
                            "`radius:` of a {} must be {need}, found {}",
                            kind.keyword(),
                            quote(a0.text)
                        ),
                    ));
                } else {
                    o.radius = r;
                }
            }
            Cmd::Vert => {
                st.vert_lines += 1;
                if kind == ObjectKind::Poly {
                    o.verts.push(v);
                } else if st.vert_lines > 3 {
                    out.push(
                        src.diag(
                            Severity::Error,
                            head.start,
                            head.text.len(),
                            format!(
                                "a triangle takes 3 `vert:` lines; this is number {}",
                                st.vert_lines
                            ),
                        )
                        .with_help("use `object: poly` for polygons with more vertices"),
                    );
                } else {
                    st.slots = [Some(v), st.slots[0], st.slots[1]];
                }
            }
            Cmd::VertN(i) => st.slots[i] = Some(v),
            Cmd::ImageVert(i) => o.image_verts[i] = [v[0], v[1]],
            Cmd::Texture => {
                o.texture = match value {
                    Value::Word("checker") => Some(TextureKind::Checker),
                    Value::Word("image") => Some(TextureKind::Image),
                    _ => {
                        out.push(diag(
                            Severity::Warning,
                            "`texture: bump` is not supported: treated as no texture".into(),
                        ));
                        None
                    }
                };
                st.texture_anchor = Some(src.diag(
                    Severity::Error,
                    head.start,
                    a0.start + a0.text.len() - head.start,
                    "",
                ));
            }
            Cmd::TextureScale => {
                if v[0] > 0.0 {
                    o.texture_scale = v[0];
                } else {
                    out.push(diag(
                        Severity::Error,
                        format!("`texture-scale:` must be > 0, found {}", quote(a0.text)),
                    ));
                }
            }
            Cmd::Color => o.color = v,
            Cmd::Color2 => o.color2 = v,
            Cmd::Color3 => out.push(src.diag(
                Severity::Warning,
                head.start,
                head.text.len(),
                "`color3:` has no effect (the original parsed and ignored it)",
            )),
            Cmd::Reflection => o.reflection = v[0],
            Cmd::Intensity => o.intensity = Some(v[0]),
            Cmd::Opacity => {
                if (0.0..=1.0).contains(&v[0]) {
                    o.opacity = v[0];
                } else {
                    out.push(diag(
                        Severity::Error,
                        format!("`opacity:` must be in [0, 1], found {}", quote(a0.text)),
                    ));
                }
            }
            Cmd::Refraction => {
                if v[0] > 0.0 {
                    o.refraction = v[0];
                } else {
                    out.push(diag(
                        Severity::Error,
                        format!(
                            "`refraction:` (index of refraction) must be > 0, found {}",
                            quote(a0.text)
                        ),
                    ));
                }
            }
            Cmd::Image => {
                let anchor = src.diag(Severity::Warning, a0.start, a0.text.len(), "");
                match paths::resolve(a0.text, &self.source.base_dir) {
                    Ok(p) => {
                        o.image = Some(p);
                        st.image_anchor = Some(anchor);
                    }
                    Err(tried) => {
                        // Fatal: report it at once (the renderer could not proceed anyway).
                        return Err(LegacyError::MissingFile {
                            what: format!("texture image {}", quote(a0.text)),
                            tried,
                            location: Some(anchor.location),
                        });
                    }
                }
            }
            _ => {}
        }
        for d in out {
            self.push(d);
        }
        Ok(())
    }

    /// Checks the current object when it is complete (next `object:` or end of file).
    fn end_object(&mut self) {
        let Current::Object(st) = std::mem::replace(&mut self.current, Current::None) else {
            return;
        };
        let Some(Item::Object(o)) = self.items.get_mut(st.index) else {
            return;
        };
        let mut out: Vec<Diagnostic> = Vec::new();
        let err = |msg: String, help: &str| {
            let mut d = st.anchor.clone();
            d.message = msg;
            d.help = Some(help.to_string());
            d
        };
        match o.kind {
            ObjectKind::Plane if !st.normal_set => out.push(err(
                "plane has no `normal:`".into(),
                "add e.g. `normal: 0 0 1`",
            )),
            ObjectKind::Sphere if !st.radius_set => out.push(err(
                "sphere has no `radius:`".into(),
                "add e.g. `radius: 1`",
            )),
            ObjectKind::Triangle => {
                let missing: Vec<String> = (0..3)
                    .filter(|&i| st.slots[i].is_none())
                    .map(|i| format!("vertex {}", i + 1))
                    .collect();
                if missing.is_empty() {
                    o.verts = st.slots.iter().flatten().copied().collect();
                    if polygon_area2(&o.verts) == 0.0 {
                        out.push(err(
                            "degenerate triangle: its vertices are collinear (zero area)".into(),
                            "a triangle needs 3 vertices that are not on one line",
                        ));
                    }
                } else {
                    out.push(err(
                        format!("triangle is missing {}", missing.join(", ")),
                        "give 3 `vert:` lines or `vert1:` `vert2:` `vert3:`",
                    ));
                }
            }
            ObjectKind::Poly => {
                if o.verts.len() < 3 {
                    out.push(err(
                        format!(
                            "poly needs at least 3 `vert:` lines, found {}",
                            o.verts.len()
                        ),
                        "add more `vert: x y z` lines",
                    ));
                } else if polygon_area2(&o.verts) == 0.0 {
                    out.push(err(
                        "degenerate poly: its vertices are collinear (zero area)".into(),
                        "a polygon needs vertices that span a plane",
                    ));
                } else if !is_planar(&o.verts) {
                    let mut d = err(
                        "poly is not planar".into(),
                        "all vertices of a poly must lie in one plane",
                    );
                    d.severity = Severity::Warning;
                    out.push(d);
                }
            }
            _ => {}
        }
        if o.texture == Some(TextureKind::Image) && o.image.is_none() {
            let mut d = st
                .texture_anchor
                .clone()
                .unwrap_or_else(|| st.anchor.clone());
            d.message = "`texture: image` without an `image:` file".into();
            d.help = Some("add `image: FILE` to this object".into());
            out.push(d);
        }
        if let (Some(anchor), false) = (&st.image_anchor, o.texture == Some(TextureKind::Image)) {
            let mut d = anchor.clone();
            d.message = "`image:` has no effect without `texture: image`".into();
            d.help = Some("add `texture: image` to this object".into());
            out.push(d);
        }
        for d in out {
            self.push(d);
        }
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
                eof.diag(Severity::Error, end, 1, "missing `resolution:` (required)")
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
                    "missing `camera-focus:` (required)",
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

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Newell's normal: twice the vector area of a (possibly non-convex) polygon.
fn newell(v: &[[f64; 3]]) -> [f64; 3] {
    let mut n = [0.0; 3];
    for (i, &a) in v.iter().enumerate() {
        let b = v[(i + 1) % v.len()];
        let c = cross(a, b);
        n = [n[0] + c[0], n[1] + c[1], n[2] + c[2]];
    }
    n
}

/// Twice the polygon's area; 0 for collinear vertices.
fn polygon_area2(v: &[[f64; 3]]) -> f64 {
    let n = newell(v);
    dot(n, n).sqrt()
}

/// All vertices within a small relative distance of the plane through the first one.
fn is_planar(v: &[[f64; 3]]) -> bool {
    let n = newell(v);
    let len = dot(n, n).sqrt();
    let size = v
        .iter()
        .map(|p| dot(sub(*p, v[0]), sub(*p, v[0])).sqrt())
        .fold(0.0, f64::max);
    v.iter()
        .all(|p| (dot(sub(*p, v[0]), n) / len).abs() <= 1e-9 * size.max(1.0))
}
