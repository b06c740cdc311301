//! RON scene files: `Scene(version: 2, settings: (...), entities: [{ "Name": value, ... }])`.
//!
//! Components are looked up by name in the [`ComponentRegistry`] while the file is parsed, so
//! every error (syntax, unknown component, unknown field, wrong type) carries the line and
//! column where the parser stood; an invalid value points at its field.
//!
//! Version 1 files still load: their renamed fields ([`v1::RENAMED`]) are read under the new
//! names, and the loaded scene carries a deprecation warning.

mod locate;
pub mod v1;

use std::cell::Cell;
use std::fmt;
use std::path::Path;

use hecs::{EntityBuilder, World};
use raystage_core::RenderSettings;
use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};

use crate::{ComponentRegistry, SceneError};

/// The scene-file format version this build writes.
pub const SCENE_VERSION: u32 = 2;

/// The oldest version this build still reads (with a deprecation warning).
pub const OLDEST_VERSION: u32 = 1;

/// A loaded scene.
pub struct LoadedScene {
    /// Entities with their components.
    pub world: World,
    /// The `settings` block.
    pub settings: RenderSettings,
    /// The file's `version`.
    pub version: u32,
    /// Things the user should know that did not stop loading (a deprecated version), one line
    /// each, without a `warning:` label or the file name: the caller adds those.
    pub warnings: Vec<String>,
}

/// The one-line note a version-1 file loads with.
#[must_use]
pub fn version_1_note(path: &Path) -> String {
    let renamed: Vec<String> = v1::RENAMED
        .iter()
        .map(|(c, old, new)| format!("{c} `{old}` is `{new}`"))
        .collect();
    format!(
        "scene version 1 is deprecated (read with its old names: {}); \
         rewrite it as version 2 with `raystage convert {} -o NEW.ron`",
        renamed.join(", "),
        path.display()
    )
}

/// A validation failure seen while parsing: which component, which field.
#[derive(Clone, Copy)]
struct Fault {
    component: &'static str,
    field: &'static str,
}

/// Parses RON scene text. `path` is used in messages only.
pub fn load(
    text: &str,
    path: &Path,
    registry: &ComponentRegistry,
) -> Result<LoadedScene, SceneError> {
    let mut world = World::new();
    let fault = Cell::new(None);
    // Optional values may be written bare (`samples: 64`) or as `Some(64)`.
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let mut de = ron::de::Deserializer::from_str_with_options(text, options)
        .map_err(|e| spanned(path, e))?;
    let (settings, version) = SceneSeed {
        registry,
        world: &mut world,
        fault: &fault,
    }
    .deserialize(&mut de)
    .map_err(|e| positioned(path, text, &de, e, fault.get()))?;
    de.end().map_err(|e| positioned(path, text, &de, e, None))?;
    let warnings = if version < SCENE_VERSION {
        vec![version_1_note(path)]
    } else {
        Vec::new()
    };
    Ok(LoadedScene {
        world,
        settings,
        version,
        warnings,
    })
}

fn spanned(path: &Path, e: ron::error::SpannedError) -> SceneError {
    SceneError::Parse {
        path: path.to_path_buf(),
        line: e.position.line,
        column: e.position.col,
        message: describe(&e.code),
    }
}

fn positioned(
    path: &Path,
    text: &str,
    de: &ron::de::Deserializer<'_>,
    e: ron::Error,
    fault: Option<Fault>,
) -> SceneError {
    // The deserializer's remaining input tells where parsing stopped. Values are checked
    // once they are read whole, so point at the field at fault (or the block's `settings:`
    // key) instead of the end of the value.
    let mut consumed = text.len() - de.remainder().len();
    if let Some(f) = fault {
        // A version-1 file spells a renamed field the old way.
        let spellings = [Some(f.field), v1::old_name(f.component, f.field)];
        if let Some(at) = spellings
            .into_iter()
            .flatten()
            .find_map(|name| locate::field_in_component(text, consumed, f.component, name))
        {
            consumed = at;
        }
    } else if e.to_string().contains("invalid settings")
        && let Some(at) = find_key(&text[..consumed.min(text.len())], "settings")
    {
        consumed = at;
    }
    let before = &text[..consumed.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    SceneError::Parse {
        path: path.to_path_buf(),
        line,
        column,
        message: describe(&e),
    }
}

/// Byte offset of the last `key:` (outside comments, roughly) in `text`.
fn find_key(text: &str, key: &str) -> Option<usize> {
    let mut found = None;
    let mut from = 0;
    while let Some(i) = text[from..].find(key) {
        let at = from + i;
        let rest = text[at + key.len()..].trim_start();
        let line_start = text[..at].rfind('\n').map_or(0, |p| p + 1);
        if rest.starts_with(':') && !text[line_start..at].contains("//") {
            found = Some(at);
        }
        from = at + key.len();
    }
    found
}

fn describe(e: &ron::Error) -> String {
    match e {
        ron::Error::NoSuchStructField {
            expected,
            found,
            outer,
        } => format!(
            "unknown field `{found}`{}; expected one of: {}",
            outer
                .as_ref()
                .map(|o| format!(" in `{o}`"))
                .unwrap_or_default(),
            expected.join(", ")
        ),
        other => other.to_string(),
    }
}

struct SceneSeed<'a> {
    registry: &'a ComponentRegistry,
    world: &'a mut World,
    fault: &'a Cell<Option<Fault>>,
}

impl<'de> DeserializeSeed<'de> for SceneSeed<'_> {
    type Value = (RenderSettings, u32);
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_struct("Scene", &["version", "settings", "entities"], self)
    }
}

impl<'de> Visitor<'de> for SceneSeed<'_> {
    type Value = (RenderSettings, u32);
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a scene: Scene(version: 2, settings: (...), entities: [...])")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut version = None;
        let mut settings = None;
        let mut entities = false;
        while let Some(Ident(key)) = map.next_key::<Ident>()? {
            match key.as_str() {
                "version" => {
                    let v: u32 = map.next_value()?;
                    if !(OLDEST_VERSION..=SCENE_VERSION).contains(&v) {
                        return Err(de::Error::custom(format!(
                            "scene version {v} is not supported; this raystage reads versions \
                             {OLDEST_VERSION} to {SCENE_VERSION} and writes {SCENE_VERSION}"
                        )));
                    }
                    version = Some(v);
                }
                "settings" => {
                    let value = map.next_value::<RenderSettings>()?;
                    crate::engine::validate_settings(&value)
                        .map_err(|m| de::Error::custom(format!("invalid settings: {m}")))?;
                    settings = Some(value);
                }
                "entities" => {
                    let Some(version) = version else {
                        return Err(de::Error::custom(format!(
                            "`version: {SCENE_VERSION}` must come before `entities` (it says how to read them)"
                        )));
                    };
                    map.next_value_seed(EntitiesSeed {
                        ctx: Ctx {
                            registry: self.registry,
                            version,
                            fault: self.fault,
                        },
                        world: self.world,
                    })?;
                    entities = true;
                }
                other => {
                    return Err(de::Error::custom(format!(
                        "unknown field `{other}` in `Scene`; expected one of: version, settings, entities"
                    )));
                }
            }
        }
        let Some(version) = version else {
            return Err(de::Error::custom(format!(
                "missing `version: {SCENE_VERSION}` in `Scene`"
            )));
        };
        if !entities {
            return Err(de::Error::custom("missing `entities: [...]` in `Scene`"));
        }
        Ok((settings.unwrap_or_default(), version))
    }
}

/// A struct field name (RON identifiers are not strings).
struct Ident(String);

impl<'de> de::Deserialize<'de> for Ident {
    fn deserialize<D: de::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Ident;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a field name")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Ident, E> {
                Ok(Ident(v.to_string()))
            }
        }
        d.deserialize_identifier(V)
    }
}

/// What reading an entity needs to know.
#[derive(Clone, Copy)]
struct Ctx<'a> {
    registry: &'a ComponentRegistry,
    /// The file's format version.
    version: u32,
    /// Set when a component fails validation, for [`positioned`].
    fault: &'a Cell<Option<Fault>>,
}

struct EntitiesSeed<'a> {
    ctx: Ctx<'a>,
    world: &'a mut World,
}

impl<'de> DeserializeSeed<'de> for EntitiesSeed<'_> {
    type Value = ();
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for EntitiesSeed<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a list of entities: [{ \"Component\": (...), ... }, ...]")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        while let Some(mut builder) = seq.next_element_seed(EntitySeed { ctx: self.ctx })? {
            self.world.spawn(builder.build());
        }
        Ok(())
    }
}

struct EntitySeed<'a> {
    ctx: Ctx<'a>,
}

impl<'de> DeserializeSeed<'de> for EntitySeed<'_> {
    type Value = EntityBuilder;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<EntityBuilder, D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for EntitySeed<'_> {
    type Value = EntityBuilder;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("an entity: a map from component names to values, { \"Sphere\": (...) }")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<EntityBuilder, A::Error> {
        let mut builder = EntityBuilder::new();
        let mut seen: Vec<String> = Vec::new();
        while let Some(name) = map.next_key::<String>()? {
            let Some(entry) = self.ctx.registry.get(&name) else {
                return Err(de::Error::custom(unknown_component(
                    &name,
                    self.ctx.registry,
                )));
            };
            if seen.contains(&name) {
                return Err(de::Error::custom(format!(
                    "component `{name}` appears twice in one entity"
                )));
            }
            let insert = map.next_value_seed(ComponentSeed {
                entry,
                ctx: self.ctx,
            })?;
            insert(&mut builder);
            seen.push(name);
        }
        Ok(builder)
    }
}

struct ComponentSeed<'a> {
    entry: &'a raystage_pipeline::Entry<raystage_pipeline::ComponentEntry>,
    ctx: Ctx<'a>,
}

impl<'de> DeserializeSeed<'de> for ComponentSeed<'_> {
    type Value = raystage_pipeline::Insert;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        use raystage_pipeline::ComponentError;
        let name = self.entry.name;
        // Version 1 spelt some fields differently ([`v1::RENAMED`]).
        let read = if self.ctx.version < 2 && v1::has_renames(name) {
            let mut erased =
                <dyn erased_serde::Deserializer<'de>>::erase(v1::Renaming::new(d, name));
            self.entry.deserialize(&mut erased)
        } else {
            let mut erased = <dyn erased_serde::Deserializer<'de>>::erase(d);
            self.entry.deserialize(&mut erased)
        };
        read.map_err(|e| match e {
            ComponentError::Parse(e) => {
                let e = e.to_string();
                de::Error::custom(format!("in `{name}`: {e}{}", renamed_hint(name, &e)))
            }
            ComponentError::Invalid { field, message } => {
                if let Some(field) = field {
                    self.ctx.fault.set(Some(Fault {
                        component: name,
                        field,
                    }));
                }
                de::Error::custom(format!("in `{name}`: {message}"))
            }
        })
    }
}

/// For an unknown-field error naming a field that version 2 renamed: the new name.
fn renamed_hint(component: &str, message: &str) -> String {
    v1::RENAMED
        .iter()
        .filter(|(c, _, _)| *c == component)
        .find(|(_, old, _)| message.contains(&format!("field named `{old}`")))
        .map(|(_, old, new)| format!(" (scene version 2 renamed `{old}` to `{new}`)"))
        .unwrap_or_default()
}

fn unknown_component(name: &str, registry: &ComponentRegistry) -> String {
    let names = registry.names();
    let suggestion = names
        .iter()
        .map(|n| (edit_distance(&n.to_lowercase(), &name.to_lowercase()), n))
        .filter(|(d, _)| *d <= 2.max(name.len() / 3))
        .min()
        .map(|(_, n)| format!(" (did you mean `{n}`?)"))
        .unwrap_or_default();
    format!(
        "unknown component `{name}`{suggestion}; known components: {}",
        names.join(", ")
    )
}

/// Levenshtein distance, for "did you mean" suggestions.
#[must_use]
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Adds a space after `,` and `:` outside strings: compact RON made readable on one line.
fn spaced(compact: &str) -> String {
    let mut out = String::with_capacity(compact.len() * 5 / 4);
    let mut in_string = false;
    let mut escaped = false;
    for c in compact.chars() {
        out.push(c);
        if in_string {
            match (escaped, c) {
                (false, '\\') => escaped = true,
                (false, '"') => in_string = false,
                _ => escaped = false,
            }
        } else if c == '"' {
            in_string = true;
        } else if c == ',' || c == ':' {
            out.push(' ');
        }
    }
    out
}

/// Writes a world and settings as scene text that [`load`] reads back to the same values.
/// `comments` are placed above the entity with the same index.
pub fn write(
    world: &World,
    settings: &RenderSettings,
    registry: &ComponentRegistry,
    header: &str,
    comments: &[(usize, String)],
) -> Result<String, ron::Error> {
    use std::fmt::Write as _;
    let mut out = String::new();
    for line in header.lines() {
        let _ = writeln!(out, "// {line}");
    }
    let pretty = ron::ser::PrettyConfig::new()
        .depth_limit(1)
        .indentor("    ".into());
    let settings_text = ron::ser::to_string_pretty(settings, pretty)?;
    let _ = writeln!(out, "Scene(\n    version: {SCENE_VERSION},");
    let _ = writeln!(
        out,
        "    settings: {},",
        settings_text.replace('\n', "\n    ")
    );
    let _ = writeln!(out, "    entities: [");
    let mut entities: Vec<hecs::Entity> = world.iter().map(|e| e.entity()).collect();
    entities.sort_by_key(|e| e.id());
    for (i, e) in entities.iter().enumerate() {
        for (_, c) in comments.iter().filter(|(k, _)| *k == i) {
            for line in c.lines() {
                let _ = writeln!(out, "        // {line}");
            }
        }
        let mut parts = Vec::new();
        // Name first, then what the entity is (plugin components), then core properties.
        let ordered = registry
            .iter()
            .filter(|c| c.name == "Name")
            .chain(registry.iter().filter(|c| c.plugin != "core"))
            .chain(
                registry
                    .iter()
                    .filter(|c| c.plugin == "core" && c.name != "Name"),
            );
        for entry in ordered {
            if let Some(v) = entry.serialize(world, *e) {
                parts.push(format!("\"{}\": {}", entry.name, spaced(&v?)));
            }
        }
        let _ = writeln!(out, "        {{ {} }},", parts.join(", "));
    }
    let _ = writeln!(out, "    ],\n)");
    Ok(out)
}
