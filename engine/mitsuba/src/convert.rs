//! The scene: top-level objects, ids and references, files, and the RON text.

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

use glam::DVec3;

use crate::doc::{Document, Element, attr_error};
use crate::error::{ErrorKind, MitsubaError, Source};
use crate::plugin::{CLASSES, Child, Object, Property, Reader, unknown_element};
use crate::ron::{string, vec3};

/// An entity's components: (name, RON value).
pub(crate) type Components = Vec<(&'static str, String)>;

/// What every plugin's conversion reads: the source, the objects by id, where files are.
pub(crate) struct Cx<'r, 'e> {
    pub src: &'r Source<'r>,
    pub ids: HashMap<&'e str, &'r Object<'e>>,
    /// The scene file's directory (relative paths in the scene resolve against it).
    pub scene_dir: PathBuf,
    /// The directory the RON is for (paths are written relative to it); `None`: the scene's.
    pub out_dir: Option<PathBuf>,
}

/// A nested child's element, for messages.
fn child_el<'e>(c: &Child<'e>) -> &'e Element {
    match c {
        Child::Object(o) => o.el,
        Child::Ref { el, .. } => el,
    }
}

impl<'r, 'e> Cx<'r, 'e> {
    /// An error at a nested child.
    pub fn child_error(
        &self,
        c: &Child<'_>,
        kind: ErrorKind,
        message: impl Into<String>,
        help: Option<String>,
    ) -> MitsubaError {
        child_el(c).error(self.src, kind, message, help)
    }

    /// The object a child is or names, which must be of `class`.
    pub fn resolve<'a>(
        &'a self,
        c: &'a Child<'a>,
        class: &str,
    ) -> Result<&'a Object<'a>, MitsubaError> {
        match c {
            Child::Object(o) => Ok(o),
            Child::Ref { id, el, .. } => match self.ids.get(id.as_str()) {
                Some(o) if o.class == class => Ok(o),
                Some(o) => Err(el.error(
                    self.src,
                    ErrorKind::Reference,
                    format!("`{id}` is a {}, not a <{class}>", o.describe()),
                    None,
                )),
                None => Err(self.unknown_id(id, el)),
            },
        }
    }

    fn unknown_id(&self, id: &str, el: &Element) -> MitsubaError {
        let a = el.attr("id").expect("refs have an id");
        let mut known: Vec<&str> = self.ids.keys().copied().collect();
        known.sort_unstable();
        attr_error(
            self.src,
            a,
            ErrorKind::Reference,
            format!("no object has id `{id}`"),
            (!known.is_empty()).then(|| format!("ids in this scene: {}", known.join(", "))),
        )
    }

    /// A colour property, checked to be >= 0.
    pub fn color(
        &self,
        r: &mut Reader<'_, '_>,
        name: &'static str,
    ) -> Result<Option<DVec3>, MitsubaError> {
        let c = r.color(name)?;
        if let Some(c) = c
            && c.min_element() < 0.0
        {
            let p = r.get(name).expect("just read");
            return Err(r.invalid(p, format!("`{name}` must be >= 0 per channel, got {c}")));
        }
        Ok(c)
    }

    /// A colour-or-texture parameter as a raystage `Spectrum` (`Rgb((..))`, `Bitmap(..)`,
    /// `Checkerboard(..)`): a colour property, or a nested or referenced texture filling it.
    /// `max` bounds each channel of a colour (reflectances).
    pub fn spectrum(
        &self,
        r: &mut Reader<'_, '_>,
        kids: &mut Kids<'_, '_>,
        name: &'static str,
        max: Option<f64>,
    ) -> Result<Option<String>, MitsubaError> {
        let color = self.color(r, name)?;
        let tex = kids.take_named(name);
        match (color, tex.as_slice()) {
            (Some(c), []) => {
                if let Some(m) = max
                    && c.max_element() > m
                {
                    let p = r.get(name).expect("just read");
                    return Err(
                        r.invalid(p, format!("`{name}` must be <= {m} per channel, got {c}"))
                    );
                }
                Ok(Some(format!("Rgb({})", vec3(c))))
            }
            (None, []) => Ok(None),
            (None, [one]) => {
                let t = self.resolve(one, "texture")?;
                Ok(Some(crate::material::texture(self, t)?))
            }
            (_, [.., last]) => Err(self.child_error(
                last,
                ErrorKind::InvalidValue,
                format!("`{name}` of {} is given twice", r.obj.describe()),
                None,
            )),
        }
    }

    /// A file named by property `p`: checked to exist beside the scene, and written as the
    /// RON should name it.
    pub fn file(&self, name: &str, p: &Property<'_>, what: &str) -> Result<String, MitsubaError> {
        let path = Path::new(name);
        let full = if path.is_absolute() {
            path.to_path_buf()
        } else {
            self.scene_dir.join(path)
        };
        let a = p.el.attr("value").expect("strings have a value");
        if !full.is_file() {
            return Err(attr_error(
                self.src,
                a,
                ErrorKind::MissingFile,
                format!("{what} `{name}` not found (looked for {})", full.display()),
                Some("paths are relative to the scene file".into()),
            ));
        }
        let Some(out) = &self.out_dir else {
            return Ok(name.to_string());
        };
        if path.is_absolute() || same_dir(out, &self.scene_dir) {
            return Ok(name.to_string());
        }
        let canon = full.canonicalize().unwrap_or(full);
        let rel = out
            .canonicalize()
            .ok()
            .and_then(|o| relative(&canon, &o))
            .unwrap_or(canon);
        Ok(rel.to_string_lossy().into_owned())
    }
}

fn same_dir(a: &Path, b: &Path) -> bool {
    let norm = |p: &Path| {
        if p.as_os_str().is_empty() {
            Path::new(".").canonicalize().ok()
        } else {
            p.canonicalize().ok()
        }
    };
    a == b || (norm(a).is_some() && norm(a) == norm(b))
}

/// `target` relative to directory `base` (both absolute).
fn relative(target: &Path, base: &Path) -> Option<PathBuf> {
    let t: Vec<Component<'_>> = target.components().collect();
    let b: Vec<Component<'_>> = base.components().collect();
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return None;
    }
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    Some(out)
}

/// The nested children of an object, taken by what they fill; [`Kids::finish`] rejects the
/// rest.
pub(crate) struct Kids<'r, 'e> {
    obj: &'r Object<'e>,
    used: Vec<bool>,
}

impl<'r, 'e> Kids<'r, 'e> {
    /// Nothing taken yet.
    pub fn new(obj: &'r Object<'e>) -> Self {
        Self {
            obj,
            used: vec![false; obj.children.len()],
        }
    }

    /// Nested `<class>` objects and references to them (any `name`), in order. References
    /// to unknown ids are left for [`Kids::finish`] to report.
    pub fn take_class_in(&mut self, cx: &Cx<'_, '_>, class: &str) -> Vec<&'r Child<'e>> {
        let mut out = Vec::new();
        for (i, c) in self.obj.children.iter().enumerate() {
            let hit = match c {
                Child::Object(o) => o.class == class,
                Child::Ref { id, .. } => cx.ids.get(id.as_str()).is_some_and(|o| o.class == class),
            };
            if hit && !self.used[i] {
                self.used[i] = true;
                out.push(c);
            }
        }
        out
    }

    /// Children that fill parameter `name` (`name="reflectance"`).
    pub fn take_named(&mut self, name: &str) -> Vec<&'r Child<'e>> {
        let mut out = Vec::new();
        for (i, c) in self.obj.children.iter().enumerate() {
            let n = match c {
                Child::Object(o) => o.name,
                Child::Ref { name, .. } => name.as_deref(),
            };
            if n == Some(name) && !self.used[i] {
                self.used[i] = true;
                out.push(c);
            }
        }
        out
    }

    /// Errors on the first child nobody took.
    pub fn finish(self, cx: &Cx<'_, '_>) -> Result<(), MitsubaError> {
        let Some(i) = self.used.iter().position(|u| !u) else {
            return Ok(());
        };
        let c = &self.obj.children[i];
        let what = match c {
            Child::Ref { id, el, .. } => match cx.ids.get(id.as_str()) {
                None => return Err(cx.unknown_id(id, el)),
                Some(o) => format!("<ref id=\"{id}\"> (a {})", o.describe()),
            },
            Child::Object(o) => match o.name {
                Some(n) => format!("{} named `{n}`", o.describe()),
                None => o.describe(),
            },
        };
        Err(cx.child_error(
            c,
            ErrorKind::Unsupported,
            format!("{what} is not expected inside {}", self.obj.describe()),
            None,
        ))
    }
}

/// Converts the document.
pub(crate) fn scene(
    src: &Source<'_>,
    doc: &Document,
    scene_dir: PathBuf,
    out_dir: Option<PathBuf>,
) -> Result<String, MitsubaError> {
    let mut objects = Vec::new();
    for el in &doc.root.children {
        if CLASSES.contains(&el.tag.as_str()) {
            objects.push(Object::parse(src, el)?);
        } else if el.tag == "ref" || el.attr("name").is_some() {
            return Err(el.error(
                src,
                ErrorKind::Unsupported,
                format!("<{}> directly inside <scene> is not supported", el.tag),
                Some("properties and references go inside an object".into()),
            ));
        } else {
            return Err(unknown_element(src, el, true));
        }
    }
    let mut ids = HashMap::new();
    for o in &objects {
        collect_ids(src, o, &mut ids)?;
    }
    let cx = Cx {
        src,
        ids,
        scene_dir,
        out_dir,
    };

    let mut integrator = None;
    let mut sensor = None;
    let mut entities: Vec<Components> = Vec::new();
    for o in &objects {
        match o.class {
            "integrator" => {
                if integrator.is_some() {
                    return Err(o.error(
                        src,
                        ErrorKind::Unsupported,
                        "a second <integrator>",
                        None,
                    ));
                }
                integrator = Some(crate::sensor::integrator(&cx, o)?);
            }
            "sensor" => {
                if sensor.is_some() {
                    return Err(o.error(
                        src,
                        ErrorKind::Unsupported,
                        "a second <sensor>: raystage renders one camera",
                        None,
                    ));
                }
                sensor = Some(crate::sensor::sensor(&cx, o)?);
            }
            // Declarations: checked here, converted where referenced.
            "bsdf" => {
                crate::material::bsdf(&cx, o)?;
            }
            "texture" => {
                crate::material::texture(&cx, o)?;
            }
            "shape" => entities.push(crate::shape::shape(&cx, o)?),
            "emitter" => entities.push(crate::shape::emitter(&cx, o)?),
            _ => {
                return Err(o.error(
                    src,
                    ErrorKind::Unsupported,
                    format!("<{}> belongs inside a <sensor> (or its <film>)", o.class),
                    None,
                ));
            }
        }
    }
    let Some(sensor) = sensor else {
        return Err(doc.root.error(
            src,
            ErrorKind::Unsupported,
            "the scene has no <sensor>",
            Some("add <sensor type=\"perspective\"> with a <film type=\"hdrfilm\">".into()),
        ));
    };
    let integrator = integrator.unwrap_or_else(crate::sensor::default_integrator);

    let mut out = String::new();
    out.push_str(&format!(
        "// {} as a raystage scene (by raystage's Mitsuba 3 reader).\n",
        src.file.display()
    ));
    out.push_str("Scene(\n    version: 2,\n");
    out.push_str(&format!("    settings: {},\n", sensor.settings));
    out.push_str("    entities: [\n");
    let mut all = vec![
        vec![("PathIntegrator", integrator)],
        vec![("Camera", sensor.camera)],
    ];
    all.extend(entities);
    for e in &all {
        let parts: Vec<String> = e
            .iter()
            .map(|(k, v)| format!("{}: {v}", string(k)))
            .collect();
        out.push_str(&format!("        {{ {} }},\n", parts.join(", ")));
    }
    out.push_str("    ],\n)\n");
    Ok(out)
}

fn collect_ids<'r, 'e>(
    src: &Source<'_>,
    o: &'r Object<'e>,
    ids: &mut HashMap<&'e str, &'r Object<'e>>,
) -> Result<(), MitsubaError> {
    if let Some(id) = o.id
        && ids.insert(id, o).is_some()
    {
        let a = o.el.attr("id").expect("has an id");
        return Err(attr_error(
            src,
            a,
            ErrorKind::InvalidValue,
            format!("id `{id}` is used twice"),
            None,
        ));
    }
    for c in &o.children {
        if let Child::Object(n) = c {
            collect_ids(src, n, ids)?;
        }
    }
    Ok(())
}
