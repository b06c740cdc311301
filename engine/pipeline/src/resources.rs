//! Typed resources (one value per type) and the checked views that running stages get.

use std::any::{Any, TypeId, type_name};
use std::collections::HashMap;

use crate::{Resource, Slot, SlotKind};

/// A map from type to one value of that type: what stages write for later stages. The
/// engine holds it; a running stage sees it only through [`StageResources`] or
/// [`SharedResources`], which check every access against the stage's declarations.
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

    /// The value of type `T`, if there is one.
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

/// What one stage may touch in [`Resources`]: it reads what it needs, reads or writes, and
/// writes what it writes. Made from the stage's declarations by the framework.
#[derive(Clone, Debug, Default)]
pub struct StageAccess {
    stage: &'static str,
    reads: Vec<TypeId>,
    writes: Vec<TypeId>,
}

impl StageAccess {
    /// The access of stage `stage` that reads `reads` and writes `writes` (resource slots
    /// only; the others are ignored).
    #[must_use]
    pub fn new<'s>(
        stage: &'static str,
        reads: impl IntoIterator<Item = &'s Slot>,
        writes: impl IntoIterator<Item = &'s Slot>,
    ) -> Self {
        let ids = |s: &mut dyn Iterator<Item = &'s Slot>| -> Vec<TypeId> {
            s.filter(|s| s.kind() == SlotKind::Resource)
                .map(Slot::id)
                .collect()
        };
        let writes = ids(&mut writes.into_iter());
        let mut reads = ids(&mut reads.into_iter());
        reads.extend(&writes);
        Self {
            stage,
            reads,
            writes,
        }
    }

    /// The stage's name.
    #[must_use]
    pub fn stage(&self) -> &'static str {
        self.stage
    }

    // Undeclared access is a bug in the stage's plugin, not bad input: it panics with what
    // to declare, in every build (a few compares per stage call).
    #[track_caller]
    fn check_read<T: 'static>(&self) {
        if !self.reads.contains(&TypeId::of::<T>()) {
            panic!(
                "stage `{}` reads resource `{}` but does not declare it: add \
                 `.needs::<{0}>()` (or `.reads::<{0}>()` if it may be absent) to the stage",
                self.stage,
                crate::slot::short_name::<T>(),
            );
        }
    }

    #[track_caller]
    fn check_write<T: 'static>(&self) {
        if !self.writes.contains(&TypeId::of::<T>()) {
            panic!(
                "stage `{}` writes resource `{}` but does not declare it: add \
                 `.writes::<{}>()` to the stage",
                self.stage,
                crate::slot::short_name::<T>(),
                crate::slot::short_name::<T>(),
            );
        }
    }
}

#[track_caller]
fn planned<T>(value: Option<T>, access: &StageAccess, name: &str) -> T {
    // The plan runs a stage only when everything it needs was written: a miss here is a
    // framework bug, not a state a stage has to handle.
    value.unwrap_or_else(|| {
        panic!(
            "stage `{}` runs without its need `{name}`: the plan should have skipped it",
            access.stage
        )
    })
}

/// A world stage's view of [`Resources`]: reads and writes checked against its declarations.
pub struct StageResources<'a> {
    resources: &'a mut Resources,
    access: &'a StageAccess,
}

impl<'a> StageResources<'a> {
    /// The view of `resources` that `access` allows.
    pub fn new(resources: &'a mut Resources, access: &'a StageAccess) -> Self {
        Self { resources, access }
    }

    /// A resource the stage needs: present, since the plan ran the stage.
    #[must_use]
    #[track_caller]
    pub fn need<T: Resource>(&self) -> &T {
        self.access.check_read::<T>();
        planned(
            self.resources.get::<T>(),
            self.access,
            std::any::type_name::<T>(),
        )
    }

    /// A resource the stage declared it reads (it may be absent).
    #[must_use]
    #[track_caller]
    pub fn get<T: Resource>(&self) -> Option<&T> {
        self.access.check_read::<T>();
        self.resources.get::<T>()
    }

    /// A resource the stage writes, to change in place.
    #[track_caller]
    pub fn get_mut<T: Resource>(&mut self) -> Option<&mut T> {
        self.access.check_write::<T>();
        self.resources.get_mut::<T>()
    }

    /// A resource the stage needs and writes, to change in place.
    #[track_caller]
    pub fn need_mut<T: Resource>(&mut self) -> &mut T {
        self.access.check_write::<T>();
        let access = self.access;
        planned(
            self.resources.get_mut::<T>(),
            access,
            std::any::type_name::<T>(),
        )
    }

    /// Writes a resource the stage declares.
    #[track_caller]
    pub fn insert<T: Resource>(&mut self, value: T) {
        self.access.check_write::<T>();
        self.resources.insert(value);
    }

    /// Takes out a resource the stage writes (to rebuild it or hand its parts on).
    #[track_caller]
    pub fn remove<T: Resource>(&mut self) -> Option<T> {
        self.access.check_write::<T>();
        self.resources.remove::<T>()
    }

    /// The resources as they are, read-only and unchecked: for writing dumps of everything.
    #[must_use]
    pub fn unchecked(&self) -> &Resources {
        self.resources
    }
}

/// A parallel stage's view of [`Resources`]: read-only, checked against its declarations.
#[derive(Clone, Copy)]
pub struct SharedResources<'a> {
    resources: &'a Resources,
    access: &'a StageAccess,
}

impl<'a> SharedResources<'a> {
    /// The view of `resources` that `access` allows.
    #[must_use]
    pub fn new(resources: &'a Resources, access: &'a StageAccess) -> Self {
        Self { resources, access }
    }

    /// A resource the stage needs: present, since the plan ran the stage.
    #[must_use]
    #[track_caller]
    pub fn need<T: Resource>(&self) -> &'a T {
        self.access.check_read::<T>();
        planned(
            self.resources.get::<T>(),
            self.access,
            std::any::type_name::<T>(),
        )
    }

    /// A resource the stage declared it reads (it may be absent).
    #[must_use]
    #[track_caller]
    pub fn get<T: Resource>(&self) -> Option<&'a T> {
        self.access.check_read::<T>();
        self.resources.get::<T>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct A(u32);
    impl Resource for A {}
    struct B;
    impl Resource for B {}

    fn access(reads: &[Slot], writes: &[Slot]) -> StageAccess {
        StageAccess::new("probe", reads, writes)
    }

    #[test]
    fn declared_access_works() {
        let mut r = Resources::default();
        r.insert(A(3));
        let acc = access(&[Slot::of::<A>()], &[Slot::of::<B>()]);
        let mut v = StageResources::new(&mut r, &acc);
        assert_eq!(v.need::<A>().0, 3);
        v.insert(B);
        assert!(v.get::<B>().is_some(), "a stage reads what it writes");
        assert!(v.remove::<B>().is_some());
        let shared = SharedResources::new(&r, &acc);
        assert_eq!(shared.need::<A>().0, 3);
    }

    #[test]
    #[should_panic(expected = "stage `probe` reads resource `B` but does not declare it")]
    fn undeclared_read_panics_naming_stage_and_type() {
        let mut r = Resources::default();
        r.insert(B);
        let acc = access(&[Slot::of::<A>()], &[]);
        let v = StageResources::new(&mut r, &acc);
        let _ = v.get::<B>();
    }

    #[test]
    #[should_panic(expected = "stage `probe` writes resource `A` but does not declare it")]
    fn undeclared_write_panics() {
        let mut r = Resources::default();
        let acc = access(&[Slot::of::<A>()], &[]);
        let mut v = StageResources::new(&mut r, &acc);
        v.insert(A(1));
    }
}
