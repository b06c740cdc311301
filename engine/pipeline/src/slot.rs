//! What a stage can declare: resources, components and per-item buffers, named by type.

use std::any::{TypeId, type_name};
use std::fmt;
use std::hash::{Hash, Hasher};
use std::marker::PhantomData;

use hecs::World;

/// What kind of value a [`Slot`] names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SlotKind {
    /// A value in [`crate::Resources`], one per type.
    Resource,
    /// A component of World entities: met when at least one entity has it.
    Component,
    /// A buffer of one work item (an image tile), in [`crate::Buffers`].
    Buffer,
}

/// One declared type: its identity, its short name for people, and its kind.
#[derive(Clone, Copy)]
pub struct Slot {
    id: TypeId,
    name: &'static str,
    kind: SlotKind,
    count: Option<fn(&World) -> usize>,
}

impl Slot {
    /// The slot of `T`, one of [`Resource`] types, [`With<C>`] or [`Buffer<B>`].
    #[must_use]
    pub fn of<T: Declare>() -> Self {
        T::slot()
    }

    /// The type's identity (the resource's, component's or buffer's own type).
    #[must_use]
    pub fn id(&self) -> TypeId {
        self.id
    }

    /// The type's name without its module path (`SceneGeometry`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// What kind of value it is.
    #[must_use]
    pub fn kind(&self) -> SlotKind {
        self.kind
    }

    /// Entities with the component (component slots only; archetype sizes, no borrow).
    #[must_use]
    pub fn count(&self, world: &World) -> Option<usize> {
        self.count.map(|c| c(world))
    }
}

impl PartialEq for Slot {
    fn eq(&self, other: &Self) -> bool {
        self.id == other.id && self.kind == other.kind
    }
}

impl Eq for Slot {}

impl Hash for Slot {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.id.hash(state);
        self.kind.hash(state);
    }
}

impl fmt::Debug for Slot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{self}")
    }
}

impl fmt::Display for Slot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind {
            SlotKind::Resource => f.write_str(self.name),
            SlotKind::Component => write!(f, "entities with {}", self.name),
            SlotKind::Buffer => write!(f, "tile buffer {}", self.name),
        }
    }
}

/// A tag that component registrations carry, so a stage can count entities by it
/// ([`crate::Need::Tagged`]): shapes with bounds, textures looked up per hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Tag(pub &'static str);

impl fmt::Display for Tag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0)
    }
}

/// The short name of `T`: its path's last segment, generic arguments kept short too.
#[must_use]
pub(crate) fn short_name<T: ?Sized>() -> &'static str {
    let full = type_name::<T>();
    let head = full.split('<').next().unwrap_or(full);
    head.rsplit("::").next().unwrap_or(head)
}

/// A type that stages can declare in `needs`, `reads` and `writes`.
pub trait Declare: 'static {
    /// Its slot.
    fn slot() -> Slot;
}

/// A value stages pass to later stages through [`crate::Resources`], one per type. Every
/// resource type says so (`impl Resource for SceneGeometry {}`), so that declaring a
/// non-resource by mistake does not compile.
pub trait Resource: Send + Sync + 'static {}

impl<T: Resource> Declare for T {
    fn slot() -> Slot {
        Slot {
            id: TypeId::of::<T>(),
            name: short_name::<T>(),
            kind: SlotKind::Resource,
            count: None,
        }
    }
}

/// Declares "entities with component `C`": `needs::<With<Sphere>>()`.
pub struct With<C>(PhantomData<C>);

fn count_with<C: hecs::Component>(world: &World) -> usize {
    world
        .archetypes()
        .filter(|a| a.has::<C>())
        .map(|a| a.len() as usize)
        .sum()
}

impl<C: hecs::Component> Declare for With<C> {
    fn slot() -> Slot {
        Slot {
            id: TypeId::of::<C>(),
            name: short_name::<C>(),
            kind: SlotKind::Component,
            count: Some(count_with::<C>),
        }
    }
}

/// Declares the per-item buffer `B`: `writes::<Buffer<PrimaryHits>>()`.
pub struct Buffer<B>(PhantomData<B>);

impl<B: crate::ItemBuffer> Declare for Buffer<B> {
    fn slot() -> Slot {
        Slot {
            id: TypeId::of::<B>(),
            name: short_name::<B>(),
            kind: SlotKind::Buffer,
            count: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Geometry;
    impl Resource for Geometry {}

    #[derive(Default)]
    struct Hits;
    impl crate::ItemBuffer for Hits {
        fn clear(&mut self) {}
    }

    #[test]
    fn slots_name_their_type_and_kind() {
        let r = Slot::of::<Geometry>();
        assert_eq!(r.name(), "Geometry");
        assert_eq!(r.kind(), SlotKind::Resource);
        assert_eq!(r.to_string(), "Geometry");
        let b = Slot::of::<Buffer<Hits>>();
        assert_eq!(b.to_string(), "tile buffer Hits");
        // The same type as a resource and as a buffer are different slots.
        assert_ne!(Slot::of::<Geometry>(), b);
        let c = Slot::of::<With<u32>>();
        assert_eq!(c.to_string(), "entities with u32");
        let mut world = World::new();
        assert_eq!(c.count(&world), Some(0));
        world.spawn((1u32,));
        world.spawn((2u32, 1.0f32));
        assert_eq!(c.count(&world), Some(2));
        assert_eq!(r.count(&world), None);
    }
}
