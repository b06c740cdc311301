//! Plugin objects (`<bsdf>`, `<shape>`, ...) with their typed properties, nested objects
//! and references, and a reader that takes properties by name and rejects the rest.

use std::cell::Cell;

use glam::DVec3;
use raystage_core::transform::Transform;

use crate::doc::{Element, attr_error};
use crate::error::{ErrorKind, MitsubaError, Source};
use crate::values::{boolean, float, integer, triple, xyz};

/// Object classes (their element names).
pub(crate) const CLASSES: &[&str] = &[
    "integrator",
    "sensor",
    "film",
    "sampler",
    "rfilter",
    "bsdf",
    "texture",
    "shape",
    "emitter",
];

/// Property elements.
const PROPERTY_TAGS: &[&str] = &[
    "integer",
    "float",
    "boolean",
    "string",
    "rgb",
    "spectrum",
    "point",
    "vector",
    "transform",
];

/// Every element the subset reads inside an object.
pub(crate) fn supported_children() -> String {
    let mut all: Vec<&str> = PROPERTY_TAGS.to_vec();
    all.extend_from_slice(CLASSES);
    all.push("ref");
    all.join(", ")
}

/// A property's value.
#[derive(Debug)]
pub(crate) enum Value {
    Int(i64),
    Float(f64),
    Bool(bool),
    Str(String),
    Rgb(DVec3),
    /// A `<spectrum>` of one value: the same in every channel.
    Uniform(f64),
    Point(DVec3),
    /// A `<vector>` (no property of the subset takes one; read to check it).
    Vector,
    Transform(Transform),
}

/// A property element.
#[derive(Debug)]
pub(crate) struct Property<'e> {
    pub name: String,
    pub value: Value,
    pub el: &'e Element,
}

/// A nested object or a reference to one.
#[derive(Debug)]
pub(crate) enum Child<'e> {
    Object(Object<'e>),
    Ref {
        id: String,
        /// The parameter it fills (`<ref name="reflectance" id="tex"/>`).
        name: Option<String>,
        el: &'e Element,
    },
}

/// An object element.
#[derive(Debug)]
pub(crate) struct Object<'e> {
    /// Element name (one of [`CLASSES`]).
    pub class: &'e str,
    /// `type` attribute.
    pub ty: &'e str,
    pub id: Option<&'e str>,
    /// `name` attribute: the parameter a nested object fills.
    pub name: Option<&'e str>,
    pub el: &'e Element,
    pub props: Vec<Property<'e>>,
    pub children: Vec<Child<'e>>,
}

impl<'e> Object<'e> {
    /// Parses an object element (its tag is one of [`CLASSES`]).
    pub fn parse(src: &Source<'_>, el: &'e Element) -> Result<Self, MitsubaError> {
        el.check_attrs(src, &["type", "id", "name"])?;
        let ty = el.required(src, "type")?.value.as_str();
        let mut obj = Object {
            class: el.tag.as_str(),
            ty,
            id: el.attr("id").map(|a| a.value.as_str()),
            name: el.attr("name").map(|a| a.value.as_str()),
            el,
            props: Vec::new(),
            children: Vec::new(),
        };
        for c in &el.children {
            let tag = c.tag.as_str();
            if PROPERTY_TAGS.contains(&tag) {
                let p = property(src, c)?;
                if obj.props.iter().any(|q| q.name == p.name) {
                    return Err(c.error(
                        src,
                        ErrorKind::InvalidValue,
                        format!("property `{}` is given twice in {}", p.name, el.describe()),
                        None,
                    ));
                }
                obj.props.push(p);
            } else if CLASSES.contains(&tag) {
                obj.children.push(Child::Object(Object::parse(src, c)?));
            } else if tag == "ref" {
                c.check_attrs(src, &["id", "name"])?;
                obj.children.push(Child::Ref {
                    id: c.required(src, "id")?.value.clone(),
                    name: c.attr("name").map(|a| a.value.clone()),
                    el: c,
                });
            } else {
                return Err(unknown_element(src, c, false));
            }
        }
        Ok(obj)
    }

    /// `<bsdf type="diffuse">`.
    pub fn describe(&self) -> String {
        format!("<{} type=\"{}\">", self.class, self.ty)
    }

    /// An error at the object's tag.
    pub fn error(
        &self,
        src: &Source<'_>,
        kind: ErrorKind,
        message: impl Into<String>,
        help: Option<String>,
    ) -> MitsubaError {
        self.el.error(src, kind, message, help)
    }
}

/// An element that is neither a property, an object nor a reference (`top`: directly in the
/// `<scene>`).
pub(crate) fn unknown_element(src: &Source<'_>, c: &Element, top: bool) -> MitsubaError {
    let why = match c.tag.as_str() {
        "include" | "path" | "alias" | "medium" | "phase" | "volume" => "is not supported",
        "translate" | "rotate" | "scale" | "matrix" | "lookat" => "belongs inside a <transform>",
        _ => "is not a Mitsuba 3 element this reader knows",
    };
    c.error(
        src,
        ErrorKind::UnknownElement,
        format!("<{}> {why}", c.tag),
        Some(if top {
            "elements of a <scene>: default, integrator, sensor, bsdf, texture, shape, emitter"
                .to_string()
        } else {
            format!("elements inside an object: {}", supported_children())
        }),
    )
}

fn property<'e>(src: &Source<'_>, el: &'e Element) -> Result<Property<'e>, MitsubaError> {
    let name = el.required(src, "name")?.value.clone();
    let value_attr = || el.required(src, "value");
    let value = match el.tag.as_str() {
        "integer" => {
            el.check_attrs(src, &["name", "value"])?;
            Value::Int(integer(src, value_attr()?)?)
        }
        "float" => {
            el.check_attrs(src, &["name", "value"])?;
            Value::Float(float(src, value_attr()?)?)
        }
        "boolean" => {
            el.check_attrs(src, &["name", "value"])?;
            Value::Bool(boolean(src, value_attr()?)?)
        }
        "string" => {
            el.check_attrs(src, &["name", "value"])?;
            Value::Str(value_attr()?.value.clone())
        }
        "rgb" => {
            el.check_attrs(src, &["name", "value"])?;
            Value::Rgb(triple(src, value_attr()?, true)?)
        }
        "spectrum" => {
            el.check_attrs(src, &["name", "value"])?;
            let a = value_attr()?;
            let v = float(src, a).map_err(|_| {
                attr_error(
                    src,
                    a,
                    ErrorKind::Unsupported,
                    format!("spectrum `{}` is not supported", a.value),
                    Some(
                        "only a single value (`<spectrum value=\"0.5\">`, the same in every \
                         channel) is read; write colours as `<rgb value=\"r, g, b\">`"
                            .into(),
                    ),
                )
            })?;
            Value::Uniform(v)
        }
        "point" => {
            el.check_attrs(src, &["name", "value", "x", "y", "z"])?;
            Value::Point(xyz(src, el, None)?)
        }
        "vector" => {
            el.check_attrs(src, &["name", "value", "x", "y", "z"])?;
            {
                xyz(src, el, None)?;
                Value::Vector
            }
        }
        "transform" => Value::Transform(crate::transform::parse(src, el)?),
        _ => unreachable!("called for PROPERTY_TAGS only"),
    };
    Ok(Property { name, value, el })
}

/// Reads an object's properties by name; [`Reader::finish`] rejects those nobody asked for.
pub(crate) struct Reader<'r, 'e> {
    pub src: &'r Source<'r>,
    pub obj: &'r Object<'e>,
    used: Vec<Cell<bool>>,
    asked: Vec<&'static str>,
}

/// The tag a property of this kind is written with, for messages.
fn tag_of(v: &Value) -> &'static str {
    match v {
        Value::Int(_) => "integer",
        Value::Float(_) => "float",
        Value::Bool(_) => "boolean",
        Value::Str(_) => "string",
        Value::Rgb(_) => "rgb",
        Value::Uniform(_) => "spectrum",
        Value::Point(_) => "point",
        Value::Vector => "vector",
        Value::Transform(_) => "transform",
    }
}

impl<'r, 'e> Reader<'r, 'e> {
    /// A reader over `obj`'s properties.
    pub fn new(src: &'r Source<'r>, obj: &'r Object<'e>) -> Self {
        Self {
            src,
            obj,
            used: obj.props.iter().map(|_| Cell::new(false)).collect(),
            asked: Vec::new(),
        }
    }

    /// The property `name` (marked as read), if given.
    pub fn get(&mut self, name: &'static str) -> Option<&'r Property<'e>> {
        if !self.asked.contains(&name) {
            self.asked.push(name);
        }
        let i = self.obj.props.iter().position(|p| p.name == name)?;
        self.used[i].set(true);
        Some(&self.obj.props[i])
    }

    /// The property `name`, if given, without marking it read (for messages).
    pub fn get_read(&self, name: &str) -> Option<&'r Property<'e>> {
        self.obj.props.iter().find(|p| p.name == name)
    }

    /// A wrong-type error for `p`, which should have been written as `<want>`.
    pub fn wrong_type(&self, p: &Property<'_>, want: &str) -> MitsubaError {
        p.el.error(
            self.src,
            ErrorKind::WrongType,
            format!(
                "`{}` of {} is {}, not <{}>",
                p.name,
                self.obj.describe(),
                want,
                tag_of(&p.value)
            ),
            None,
        )
    }

    /// An error about property `p`'s value.
    pub fn invalid(&self, p: &Property<'_>, message: impl Into<String>) -> MitsubaError {
        let (at, len) =
            p.el.attr("value")
                .map_or((p.el.at, p.el.tag_len()), |a| (a.at, a.len));
        self.src
            .error(ErrorKind::InvalidValue, at, len, message, None)
    }

    /// An `<integer>`.
    pub fn int(&mut self, name: &'static str) -> Result<Option<i64>, MitsubaError> {
        match self.get(name) {
            None => Ok(None),
            Some(p) => match p.value {
                Value::Int(v) => Ok(Some(v)),
                _ => Err(self.wrong_type(p, "an <integer>")),
            },
        }
    }

    /// A `<float>` (or an `<integer>`, which Mitsuba converts).
    pub fn float(&mut self, name: &'static str) -> Result<Option<f64>, MitsubaError> {
        match self.get(name) {
            None => Ok(None),
            Some(p) => match p.value {
                Value::Float(v) => Ok(Some(v)),
                Value::Int(v) => Ok(Some(v as f64)),
                _ => Err(self.wrong_type(p, "a <float>")),
            },
        }
    }

    /// A `<boolean>`.
    pub fn bool(&mut self, name: &'static str) -> Result<Option<bool>, MitsubaError> {
        match self.get(name) {
            None => Ok(None),
            Some(p) => match p.value {
                Value::Bool(v) => Ok(Some(v)),
                _ => Err(self.wrong_type(p, "a <boolean>")),
            },
        }
    }

    /// A `<string>`, with its property for messages.
    pub fn string(
        &mut self,
        name: &'static str,
    ) -> Result<Option<(&'r str, &'r Property<'e>)>, MitsubaError> {
        match self.get(name) {
            None => Ok(None),
            Some(p) => match &p.value {
                Value::Str(s) => Ok(Some((s.as_str(), p))),
                _ => Err(self.wrong_type(p, "a <string>")),
            },
        }
    }

    /// A `<string>` that must be one of `choices`.
    pub fn choice(
        &mut self,
        name: &'static str,
        choices: &[&str],
    ) -> Result<Option<&'r str>, MitsubaError> {
        let Some((s, p)) = self.string(name)? else {
            return Ok(None);
        };
        if choices.contains(&s) {
            Ok(Some(s))
        } else {
            let a = p.el.attr("value").expect("strings have a value");
            Err(attr_error(
                self.src,
                a,
                ErrorKind::Unsupported,
                format!("`{name}` `{s}` of {} is not supported", self.obj.describe()),
                Some(format!("supported: {}", choices.join(", "))),
            ))
        }
    }

    /// A `<point>`.
    pub fn point(&mut self, name: &'static str) -> Result<Option<DVec3>, MitsubaError> {
        match self.get(name) {
            None => Ok(None),
            Some(p) => match p.value {
                Value::Point(v) => Ok(Some(v)),
                _ => Err(self.wrong_type(p, "a <point>")),
            },
        }
    }

    /// A `<transform>`.
    pub fn transform(&mut self, name: &'static str) -> Result<Option<Transform>, MitsubaError> {
        match self.get(name) {
            None => Ok(None),
            Some(p) => match &p.value {
                Value::Transform(t) => Ok(Some(t.clone())),
                _ => Err(self.wrong_type(p, "a <transform>")),
            },
        }
    }

    /// A colour: `<rgb>`, a one-value `<spectrum>`, or a `<float>` (grey).
    pub fn color(&mut self, name: &'static str) -> Result<Option<DVec3>, MitsubaError> {
        match self.get(name) {
            None => Ok(None),
            Some(p) => match p.value {
                Value::Rgb(c) => Ok(Some(c)),
                Value::Uniform(v) | Value::Float(v) => Ok(Some(DVec3::splat(v))),
                Value::Int(v) => Ok(Some(DVec3::splat(v as f64))),
                _ => Err(self.wrong_type(p, "an <rgb>, <spectrum> or <float>")),
            },
        }
    }

    /// Errors on the first property nobody asked for, listing those asked for.
    pub fn finish(self) -> Result<(), MitsubaError> {
        let Some(i) = self.used.iter().position(|u| !u.get()) else {
            return Ok(());
        };
        let p = &self.obj.props[i];
        let a = p.el.attr("name").expect("properties have a name");
        let help = if self.asked.is_empty() {
            format!("{} takes no parameters", self.obj.describe())
        } else {
            format!("{} takes: {}", self.obj.describe(), self.asked.join(", "))
        };
        Err(attr_error(
            self.src,
            a,
            ErrorKind::UnknownProperty,
            format!("unknown property `{}` of {}", p.name, self.obj.describe()),
            Some(help),
        ))
    }
}
