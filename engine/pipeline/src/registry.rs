//! Things registered by name: components for scene files, and any kind an application
//! adds (integrators, lights...). One mechanism: [`Registry`].

use std::any::{Any, TypeId};
use std::collections::{BTreeMap, HashMap};

use hecs::{Entity, EntityBuilder, World};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::Tag;

/// One registered value with its name and the plugin that registered it.
#[derive(Clone, Debug)]
pub struct Entry<E> {
    /// Registered name (`"Sphere"`, `"legacy"`).
    pub name: &'static str,
    /// Registering plugin.
    pub plugin: &'static str,
    /// The value.
    pub value: E,
}

impl<E> std::ops::Deref for Entry<E> {
    type Target = E;
    fn deref(&self) -> &E {
        &self.value
    }
}

/// Values of one kind by name, in registration order. A name is registered once: a second
/// registration is refused with the plugin that holds the name.
#[derive(Clone, Debug)]
pub struct Registry<E> {
    entries: BTreeMap<&'static str, Entry<E>>,
    order: Vec<&'static str>,
}

impl<E> Default for Registry<E> {
    fn default() -> Self {
        Self {
            entries: BTreeMap::new(),
            order: Vec::new(),
        }
    }
}

impl<E> Registry<E> {
    /// Registers `value` as `name` for `plugin`; `Err` names the plugin that already has it.
    pub fn try_register(
        &mut self,
        name: &'static str,
        plugin: &'static str,
        value: E,
    ) -> Result<(), &'static str> {
        if let Some(e) = self.entries.get(name) {
            return Err(e.plugin);
        }
        self.order.push(name);
        self.entries.insert(
            name,
            Entry {
                name,
                plugin,
                value,
            },
        );
        Ok(())
    }

    /// The entry for `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&Entry<E>> {
        self.entries.get(name)
    }

    /// Entries in registration order.
    pub fn iter(&self) -> impl Iterator<Item = &Entry<E>> {
        self.order.iter().filter_map(|n| self.entries.get(n))
    }

    /// Registered names, sorted (for "did you mean" and error messages).
    #[must_use]
    pub fn names(&self) -> Vec<&'static str> {
        self.entries.keys().copied().collect()
    }

    /// Whether nothing is registered.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

/// The application's registries of other kinds, one per value type.
#[derive(Default)]
pub struct Registries {
    map: HashMap<TypeId, Box<dyn Any + Send + Sync>>,
}

impl Registries {
    /// The registry of `E` values, if anything registered one.
    #[must_use]
    pub fn get<E: Send + Sync + 'static>(&self) -> Option<&Registry<E>> {
        self.map.get(&TypeId::of::<E>())?.downcast_ref()
    }

    /// The registry of `E` values, made empty on first use.
    pub fn get_mut<E: Send + Sync + 'static>(&mut self) -> &mut Registry<E> {
        self.map
            .entry(TypeId::of::<E>())
            .or_insert_with(|| Box::new(Registry::<E>::default()))
            .downcast_mut()
            .expect("entry keyed by TypeId::of::<E>() holds a Registry<E>")
    }
}

/// Adds a deserialised component to an entity under construction.
pub type Insert = Box<dyn FnOnce(&mut EntityBuilder) + Send>;

/// Deserialises and validates one component value.
pub type DeserializeFn =
    fn(&mut dyn erased_serde::Deserializer<'_>) -> Result<Insert, ComponentError>;

/// Why a component value could not be read.
#[derive(Debug)]
pub enum ComponentError {
    /// It does not parse as the component (syntax, unknown field, wrong type).
    Parse(erased_serde::Error),
    /// It parses, and the component's validation rejects it.
    Invalid {
        /// The field at fault, when one is (the scene loader points there).
        field: Option<&'static str>,
        /// What is wrong and what would be right.
        message: String,
    },
}
type SerializeFn = fn(&World, Entity) -> Option<Result<String, ron::Error>>;

/// One registered component type.
#[derive(Clone)]
pub struct ComponentEntry {
    /// Rust type name.
    pub type_name: &'static str,
    /// Tags stages can count entities by, see [`crate::Need::Tagged`].
    pub tags: &'static [Tag],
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

/// All component types known to an engine, by scene-file name.
#[derive(Clone, Default)]
pub struct ComponentRegistry {
    entries: Registry<ComponentEntry>,
    by_type: HashMap<TypeId, &'static str>,
}

impl ComponentRegistry {
    /// Registers `T` as `name`, read by `deserialize` (which also validates); `Err` names
    /// the plugin that already has the name.
    pub fn try_register<T>(
        &mut self,
        name: &'static str,
        plugin: &'static str,
        tags: &'static [Tag],
        deserialize: DeserializeFn,
    ) -> Result<(), &'static str>
    where
        T: Serialize + DeserializeOwned + Send + Sync + 'static,
    {
        self.entries.try_register(
            name,
            plugin,
            ComponentEntry {
                type_name: std::any::type_name::<T>(),
                tags,
                deserialize,
                serialize: serialize_as::<T>,
                count: count_of::<T>,
            },
        )?;
        self.by_type.insert(TypeId::of::<T>(), name);
        Ok(())
    }

    /// Entities with any component tagged `tag`, and the names of those components present.
    #[must_use]
    pub fn count_tagged(&self, world: &World, tag: Tag) -> (usize, Vec<&'static str>) {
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

    /// The scene-file name of the component type with this id.
    #[must_use]
    pub fn name_of(&self, id: TypeId) -> Option<&'static str> {
        self.by_type.get(&id).copied()
    }

    /// The entry for `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&Entry<ComponentEntry>> {
        self.entries.get(name)
    }

    /// Entries in registration order.
    pub fn iter(&self) -> impl Iterator<Item = &Entry<ComponentEntry>> {
        self.entries.iter()
    }

    /// Registered names, sorted.
    #[must_use]
    pub fn names(&self) -> Vec<&'static str> {
        self.entries.names()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_is_registered_once() {
        let mut r = Registry::default();
        r.try_register("legacy", "LegacyShadingPlugin", 1).unwrap();
        r.try_register("normals", "NormalsPlugin", 2).unwrap();
        assert_eq!(
            r.try_register("legacy", "Other", 3),
            Err("LegacyShadingPlugin")
        );
        assert_eq!(r.get("legacy").map(|e| e.value), Some(1));
        let order: Vec<_> = r.iter().map(|e| e.name).collect();
        assert_eq!(order, ["legacy", "normals"]);
    }
}
