//! Per-item buffers: the typed slots of one work item (an image tile), kept from item to
//! item so their memory is reused.

use std::any::{Any, TypeId};

/// A buffer that stages of one work item fill and read. [`ItemBuffer::clear`] empties it
/// for the next item, keeping its capacity.
pub trait ItemBuffer: Any + Send + Default {
    /// Empties the buffer for the next item.
    fn clear(&mut self);
}

trait Erased: Send {
    fn clear(&mut self);
    fn as_any(&self) -> &dyn Any;
    fn as_any_mut(&mut self) -> &mut dyn Any;
    fn into_any(self: Box<Self>) -> Box<dyn Any>;
}

impl<B: ItemBuffer> Erased for B {
    fn clear(&mut self) {
        ItemBuffer::clear(self);
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
    fn into_any(self: Box<Self>) -> Box<dyn Any> {
        self
    }
}

/// One work item's buffers, one per type. A handful of types per item: a linear search
/// over them is cheaper than hashing.
#[derive(Default)]
pub struct Buffers {
    slots: Vec<(TypeId, Option<Box<dyn Erased>>)>,
}

impl Buffers {
    fn index<B: ItemBuffer>(&self) -> Option<usize> {
        let id = TypeId::of::<B>();
        self.slots.iter().position(|(t, _)| *t == id)
    }

    /// Empties every buffer for the next item (capacity kept).
    pub fn clear(&mut self) {
        for b in self.slots.iter_mut().filter_map(|(_, b)| b.as_mut()) {
            b.clear();
        }
    }

    /// The buffer `B`, if a stage made it.
    #[must_use]
    pub fn get<B: ItemBuffer>(&self) -> Option<&B> {
        let b = self.slots[self.index::<B>()?].1.as_ref()?;
        b.as_any().downcast_ref()
    }

    /// The buffer `B`, made empty (`Default`) on first use.
    pub fn get_mut<B: ItemBuffer>(&mut self) -> &mut B {
        let i = match self.index::<B>() {
            Some(i) => i,
            None => {
                self.slots.push((TypeId::of::<B>(), None));
                self.slots.len() - 1
            }
        };
        self.slots[i]
            .1
            .get_or_insert_with(|| Box::new(B::default()))
            .as_any_mut()
            .downcast_mut()
            .expect("slot keyed by TypeId::of::<B>() holds a B")
    }

    /// Takes `B` out (made on first use), so a stage can write it while it reads the
    /// others; [`Buffers::put`] gives it back.
    pub fn take<B: ItemBuffer>(&mut self) -> Box<B> {
        self.get_mut::<B>();
        let i = self.index::<B>().expect("made above");
        self.slots[i]
            .1
            .take()
            .expect("made above")
            .into_any()
            .downcast()
            .expect("slot keyed by TypeId::of::<B>() holds a B")
    }

    /// Gives back a buffer taken by [`Buffers::take`].
    pub fn put<B: ItemBuffer>(&mut self, buffer: Box<B>) {
        match self.index::<B>() {
            Some(i) => self.slots[i].1 = Some(buffer),
            None => self.slots.push((TypeId::of::<B>(), Some(buffer))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default)]
    struct Numbers(Vec<u32>);
    impl ItemBuffer for Numbers {
        fn clear(&mut self) {
            self.0.clear();
        }
    }

    #[derive(Default)]
    struct Total(u32);
    impl ItemBuffer for Total {
        fn clear(&mut self) {
            self.0 = 0;
        }
    }

    #[test]
    fn buffers_are_typed_taken_and_cleared() {
        let mut b = Buffers::default();
        assert!(b.get::<Numbers>().is_none());
        b.get_mut::<Numbers>().0.extend([1, 2, 3]);
        let mut total = b.take::<Total>();
        total.0 = b.get::<Numbers>().unwrap().0.iter().sum();
        assert!(b.get::<Total>().is_none(), "taken out");
        b.put(total);
        assert_eq!(b.get::<Total>().unwrap().0, 6);
        let cap = b.get::<Numbers>().unwrap().0.capacity();
        b.clear();
        assert!(b.get::<Numbers>().unwrap().0.is_empty());
        assert_eq!(b.get::<Numbers>().unwrap().0.capacity(), cap);
        assert_eq!(b.get::<Total>().unwrap().0, 0);
    }
}
