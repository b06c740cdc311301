//! Typed resources: what stages write for later stages (one value per type).

use std::any::{Any, TypeId, type_name};
use std::collections::HashMap;

/// A map from type to one value of that type. Stages talk only through the World and these.
#[derive(Default)]
pub struct Resources {
    map: HashMap<TypeId, (&'static str, Box<dyn Any + Send + Sync>)>,
}

impl Resources {
    /// Inserts or replaces the value of type `T`.
    pub fn insert<T: Any + Send + Sync>(&mut self, value: T) {
        self.map
            .insert(TypeId::of::<T>(), (type_name::<T>(), Box::new(value)));
    }

    /// The value of type `T`, if a stage wrote one.
    #[must_use]
    pub fn get<T: Any + Send + Sync>(&self) -> Option<&T> {
        self.map
            .get(&TypeId::of::<T>())
            .and_then(|(_, b)| b.downcast_ref())
    }

    /// Mutable access to the value of type `T`.
    pub fn get_mut<T: Any + Send + Sync>(&mut self) -> Option<&mut T> {
        self.map
            .get_mut(&TypeId::of::<T>())
            .and_then(|(_, b)| b.downcast_mut())
    }

    /// The value of type `T`, inserting `T::default()` first if missing.
    pub fn get_or_default<T: Any + Send + Sync + Default>(&mut self) -> &mut T {
        self.map
            .entry(TypeId::of::<T>())
            .or_insert_with(|| (type_name::<T>(), Box::new(T::default())))
            .1
            .downcast_mut()
            .expect("entry keyed by TypeId::of::<T>() holds a T")
    }

    /// Removes and returns the value of type `T`.
    pub fn remove<T: Any + Send + Sync>(&mut self) -> Option<T> {
        self.map
            .remove(&TypeId::of::<T>())
            .and_then(|(_, b)| b.downcast().ok())
            .map(|b| *b)
    }

    /// Type names of the stored resources (for dumps), sorted.
    #[must_use]
    pub fn type_names(&self) -> Vec<&'static str> {
        let mut v: Vec<_> = self.map.values().map(|(n, _)| *n).collect();
        v.sort_unstable();
        v
    }
}
