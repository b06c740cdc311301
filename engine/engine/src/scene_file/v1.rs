//! Scene version 1: the fields version 2 renamed, and a deserializer adapter that reads a
//! version-1 component under its new names.
//!
//! Version 1 kept names from the legacy format that said something else than they meant
//! (`opacity` is the transmitted fraction, 0 being opaque). The adapter renames a component's
//! own field names as they are read, so values, nesting, errors and their positions are those
//! of the ordinary path; only the listed top-level fields of the listed components change.

use std::fmt;

use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, SeqAccess, Visitor};

/// Fields renamed in scene version 2: `(component, version-1 name, version-2 name)`.
pub const RENAMED: &[(&str, &str, &str)] = &[
    ("Surface", "opacity", "transmission"),
    ("Surface", "refraction", "ior"),
    ("Light", "radius", "half_size"),
];

/// The version-2 name of `component`'s version-1 field `old`, if it was renamed.
#[must_use]
pub fn new_name(component: &str, old: &str) -> Option<&'static str> {
    RENAMED
        .iter()
        .find(|(c, o, _)| *c == component && *o == old)
        .map(|(_, _, n)| *n)
}

/// The version-1 name of `component`'s field `new`, if it was renamed.
#[must_use]
pub fn old_name(component: &str, new: &str) -> Option<&'static str> {
    RENAMED
        .iter()
        .find(|(c, _, n)| *c == component && *n == new)
        .map(|(_, o, _)| *o)
}

/// Whether `component` has a renamed field (the others need no adapter).
#[must_use]
pub fn has_renames(component: &str) -> bool {
    RENAMED.iter().any(|(c, _, _)| *c == component)
}

/// Reads a component's struct with its version-1 field names mapped to version 2's.
pub struct Renaming<D> {
    inner: D,
    component: &'static str,
}

impl<D> Renaming<D> {
    /// Wraps the deserializer of one `component` value.
    pub fn new(inner: D, component: &'static str) -> Self {
        Self { inner, component }
    }
}

macro_rules! forward {
    ($($method:ident)*) => {$(
        fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
            self.inner.$method(visitor)
        }
    )*};
}

impl<'de, D: Deserializer<'de>> Deserializer<'de> for Renaming<D> {
    type Error = D::Error;

    forward! {
        deserialize_any deserialize_bool deserialize_i8 deserialize_i16 deserialize_i32
        deserialize_i64 deserialize_i128 deserialize_u8 deserialize_u16 deserialize_u32
        deserialize_u64 deserialize_u128 deserialize_f32 deserialize_f64 deserialize_char
        deserialize_str deserialize_string deserialize_bytes deserialize_byte_buf
        deserialize_option deserialize_unit deserialize_seq deserialize_map
        deserialize_identifier deserialize_ignored_any
    }

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        self.inner.deserialize_unit_struct(name, visitor)
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        self.inner.deserialize_newtype_struct(name, visitor)
    }

    fn deserialize_tuple<V: Visitor<'de>>(
        self,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        self.inner.deserialize_tuple(len, visitor)
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        self.inner.deserialize_tuple_struct(name, len, visitor)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        let visitor = StructVisitor {
            inner: visitor,
            component: self.component,
        };
        self.inner.deserialize_struct(name, fields, visitor)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        self.inner.deserialize_enum(name, variants, visitor)
    }

    fn is_human_readable(&self) -> bool {
        self.inner.is_human_readable()
    }
}

/// The struct's visitor, handed a map whose keys are renamed.
struct StructVisitor<V> {
    inner: V,
    component: &'static str,
}

impl<'de, V: Visitor<'de>> Visitor<'de> for StructVisitor<V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.inner.expecting(f)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        self.inner.visit_map(RenamedKeys {
            inner: map,
            component: self.component,
        })
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
        self.inner.visit_seq(seq)
    }
}

struct RenamedKeys<A> {
    inner: A,
    component: &'static str,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for RenamedKeys<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Self::Error> {
        self.inner.next_key_seed(KeySeed {
            inner: seed,
            component: self.component,
        })
    }

    fn next_value_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<S::Value, Self::Error> {
        self.inner.next_value_seed(seed)
    }

    fn size_hint(&self) -> Option<usize> {
        self.inner.size_hint()
    }
}

struct KeySeed<K> {
    inner: K,
    component: &'static str,
}

impl<'de, K: DeserializeSeed<'de>> DeserializeSeed<'de> for KeySeed<K> {
    type Value = K::Value;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        self.inner.deserialize(KeyDeserializer {
            inner: d,
            component: self.component,
        })
    }
}

/// Deserializes one field name, renaming it on the way to the struct's field visitor.
struct KeyDeserializer<D> {
    inner: D,
    component: &'static str,
}

impl<'de, D: Deserializer<'de>> Deserializer<'de> for KeyDeserializer<D> {
    type Error = D::Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        self.inner.deserialize_any(KeyVisitor {
            inner: visitor,
            component: self.component,
        })
    }

    fn deserialize_identifier<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        self.inner.deserialize_identifier(KeyVisitor {
            inner: visitor,
            component: self.component,
        })
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map struct enum
        ignored_any
    }
}

struct KeyVisitor<V> {
    inner: V,
    component: &'static str,
}

impl<'de, V: Visitor<'de>> Visitor<'de> for KeyVisitor<V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.inner.expecting(f)
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
        match new_name(self.component, v) {
            Some(new) => self.inner.visit_str(new),
            None => self.inner.visit_str(v),
        }
    }

    fn visit_borrowed_str<E: de::Error>(self, v: &'de str) -> Result<Self::Value, E> {
        match new_name(self.component, v) {
            Some(new) => self.inner.visit_str(new),
            None => self.inner.visit_borrowed_str(v),
        }
    }

    fn visit_string<E: de::Error>(self, v: String) -> Result<Self::Value, E> {
        match new_name(self.component, &v) {
            Some(new) => self.inner.visit_str(new),
            None => self.inner.visit_string(v),
        }
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
        self.inner.visit_u64(v)
    }

    fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<Self::Value, E> {
        match std::str::from_utf8(v)
            .ok()
            .and_then(|s| new_name(self.component, s))
        {
            Some(new) => self.inner.visit_str(new),
            None => self.inner.visit_bytes(v),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renames_map_both_ways_and_only_listed_fields() {
        assert_eq!(new_name("Surface", "opacity"), Some("transmission"));
        assert_eq!(new_name("Surface", "refraction"), Some("ior"));
        assert_eq!(new_name("Light", "radius"), Some("half_size"));
        assert_eq!(old_name("Light", "half_size"), Some("radius"));
        assert_eq!(
            new_name("Sphere", "radius"),
            None,
            "a sphere's radius is a radius"
        );
        assert!(has_renames("Surface") && !has_renames("Sphere"));
    }

    #[test]
    fn a_version_1_surface_reads_under_its_new_names() {
        let text = "(reflection: 0.5, opacity: 0.9, refraction: 1.5)";
        let mut de = ron::de::Deserializer::from_str(text).unwrap();
        // The legacy plugin's `Surface` fields, as the renaming sees them.
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Surface {
            reflection: f64,
            transmission: f64,
            ior: f64,
        }
        let s: Surface =
            serde::Deserialize::deserialize(Renaming::new(&mut de, "Surface")).unwrap();
        assert_eq!((s.reflection, s.transmission, s.ior), (0.5, 0.9, 1.5));
    }

    #[test]
    fn nested_fields_of_the_same_name_are_not_renamed() {
        // Only the component's own fields are renamed: a nested struct keeps its names.
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        struct Inner {
            radius: f64,
        }
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        struct Outer {
            half_size: f64,
            inner: Inner,
        }
        let text = "(radius: 2, inner: (radius: 3))";
        let mut de = ron::de::Deserializer::from_str(text).unwrap();
        let o: Outer = serde::Deserialize::deserialize(Renaming::new(&mut de, "Light")).unwrap();
        assert_eq!((o.half_size, o.inner.radius), (2.0, 3.0));
    }
}
