//! Components registered by name, so scene files can use any plugin's component.

use std::collections::BTreeMap;

use hecs::{Entity, EntityBuilder, World};
use raystage_core::Validate;
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Adds a deserialised component to an entity under construction.
pub type Insert = Box<dyn FnOnce(&mut EntityBuilder) + Send>;

type DeserializeFn = fn(&mut dyn erased_serde::Deserializer<'_>) -> Result<Insert, ComponentError>;

/// Why a component value could not be read.
#[derive(Debug)]
pub enum ComponentError {
    /// It does not parse as the component (syntax, unknown field, wrong type).
    Parse(erased_serde::Error),
    /// It parses, and [`Validate`] rejects it.
    Invalid(raystage_core::Invalid),
}
type SerializeFn = fn(&World, Entity) -> Option<Result<String, ron::Error>>;

/// One registered component type.
#[derive(Clone)]
pub struct ComponentEntry {
    /// Name in scene files (`"Sphere"`).
    pub name: &'static str,
    /// Registering plugin.
    pub plugin: &'static str,
    /// Rust type name.
    pub type_name: &'static str,
    /// Tags stages can count entities by (`"bounded-shape"`), see [`crate::Need::Tagged`].
    pub tags: &'static [&'static str],
    deserialize: DeserializeFn,
    serialize: SerializeFn,
    count: fn(&World) -> usize,
}

impl ComponentEntry {
    /// Deserialises and validates one value of this component.
    pub fn deserialize(
        &self,
        de: &mut dyn erased_serde::Deserializer<'_>,
    ) -> Result<Insert, ComponentError> {
        (self.deserialize)(de)
    }

    /// Number of entities with this component (archetype sizes: no borrow).
    #[must_use]
    pub fn count(&self, world: &World) -> usize {
        (self.count)(world)
    }

    /// The entity's value of this component as compact RON, if it has one.
    #[must_use]
    pub fn serialize(&self, world: &World, entity: Entity) -> Option<Result<String, ron::Error>> {
        (self.serialize)(world, entity)
    }
}

/// All component types known to an engine, by scene-file name.
#[derive(Clone, Default)]
pub struct ComponentRegistry {
    entries: BTreeMap<&'static str, ComponentEntry>,
    order: Vec<&'static str>,
}

fn deserialize_as<T>(de: &mut dyn erased_serde::Deserializer<'_>) -> Result<Insert, ComponentError>
where
    T: DeserializeOwned + Validate + Send + Sync + 'static,
{
    let value: T = erased_serde::deserialize(de).map_err(ComponentError::Parse)?;
    value.validate().map_err(ComponentError::Invalid)?;
    Ok(Box::new(move |b: &mut EntityBuilder| {
        b.add(value);
    }))
}

fn serialize_as<T>(world: &World, entity: Entity) -> Option<Result<String, ron::Error>>
where
    T: Serialize + Send + Sync + 'static,
{
    let c = world.get::<&T>(entity).ok()?;
    Some(ron::to_string(&*c))
}

fn count_of<T: Send + Sync + 'static>(world: &World) -> usize {
    world
        .archetypes()
        .filter(|a| a.has::<T>())
        .map(|a| a.len() as usize)
        .sum()
}

impl ComponentRegistry {
    /// Entities with any component tagged `tag`, and the names of those components present.
    #[must_use]
    pub fn count_tagged(&self, world: &World, tag: &str) -> (usize, Vec<&'static str>) {
        let mut total = 0;
        let mut names = Vec::new();
        for e in self.iter().filter(|e| e.tags.contains(&tag)) {
            let n = e.count(world);
            if n > 0 {
                total += n;
                names.push(e.name);
            }
        }
        (total, names)
    }

    /// Registers `T` under `name`. Registering a name twice replaces the earlier entry only in
    /// debug-free release builds; in debug builds it asserts, since two plugins fighting over a
    /// name is a bug.
    pub fn register<T>(
        &mut self,
        name: &'static str,
        plugin: &'static str,
        tags: &'static [&'static str],
    ) where
        T: Serialize + DeserializeOwned + Validate + Send + Sync + 'static,
    {
        debug_assert!(
            !self.entries.contains_key(name),
            "component `{name}` registered twice"
        );
        if !self.entries.contains_key(name) {
            self.order.push(name);
        }
        self.entries.insert(
            name,
            ComponentEntry {
                name,
                plugin,
                type_name: std::any::type_name::<T>(),
                tags,
                deserialize: deserialize_as::<T>,
                serialize: serialize_as::<T>,
                count: count_of::<T>,
            },
        );
    }

    /// The entry for `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&ComponentEntry> {
        self.entries.get(name)
    }

    /// Entries in registration order.
    pub fn iter(&self) -> impl Iterator<Item = &ComponentEntry> {
        self.order.iter().filter_map(|n| self.entries.get(n))
    }

    /// Registered names, sorted (for "did you mean" and error messages).
    #[must_use]
    pub fn names(&self) -> Vec<&'static str> {
        self.entries.keys().copied().collect()
    }
}
