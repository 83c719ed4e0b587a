//! A deserializer over serde_yaml::Value that accepts externally tagged enums in map form
//! (`disc: {..}`, `uniform: [..]`) as well as plain strings for unit variants. serde_yaml 0.9
//! itself only accepts YAML tags (`!disc {..}`) for enums.

use super::*;
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde_yaml::{Mapping, Value};

type DeError = de::value::Error;

fn unexpected(v: &Value) -> de::Unexpected<'_> {
    match v {
        Value::Null => de::Unexpected::Unit,
        Value::Bool(b) => de::Unexpected::Bool(*b),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                de::Unexpected::Unsigned(u)
            } else if let Some(i) = n.as_i64() {
                de::Unexpected::Signed(i)
            } else {
                de::Unexpected::Float(n.as_f64().unwrap_or(f64::NAN))
            }
        }
        Value::String(s) => de::Unexpected::Str(s),
        Value::Sequence(_) => de::Unexpected::Seq,
        Value::Mapping(_) => de::Unexpected::Map,
        Value::Tagged(_) => de::Unexpected::Enum,
    }
}

fn tag_name(t: &serde_yaml::value::TaggedValue) -> String {
    t.tag.to_string().trim_start_matches('!').to_string()
}

pub(super) struct ValueDe(pub(super) Value);

impl<'de> Deserializer<'de> for ValueDe {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self.0 {
            Value::Null => visitor.visit_unit(),
            Value::Bool(b) => visitor.visit_bool(b),
            Value::Number(n) => {
                if let Some(u) = n.as_u64() {
                    visitor.visit_u64(u)
                } else if let Some(i) = n.as_i64() {
                    visitor.visit_i64(i)
                } else {
                    visitor.visit_f64(n.as_f64().unwrap_or(f64::NAN))
                }
            }
            Value::String(s) => visitor.visit_string(s),
            Value::Sequence(s) => {
                let len = s.len();
                let mut seq = SeqDe(s.into_iter());
                let out = visitor.visit_seq(&mut seq)?;
                if seq.0.len() == 0 {
                    Ok(out)
                } else {
                    Err(de::Error::invalid_length(len, &"fewer elements in the list"))
                }
            }
            Value::Mapping(m) => visitor.visit_map(MapDe { iter: m.into_iter(), value: None }),
            Value::Tagged(t) => {
                let mut m = Mapping::new();
                m.insert(Value::String(tag_name(&t)), t.value);
                ValueDe(Value::Mapping(m)).deserialize_any(visitor)
            }
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self.0 {
            Value::Null => visitor.visit_none(),
            other => visitor.visit_some(ValueDe(other)),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, DeError> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, DeError> {
        let one_of = || variants.iter().map(|v| format!("`{v}`")).collect::<Vec<_>>().join(", ");
        match self.0 {
            Value::String(s) => visitor.visit_enum(EnumDe { variant: Value::String(s), value: None }),
            Value::Tagged(t) => {
                visitor.visit_enum(EnumDe { variant: Value::String(tag_name(&t)), value: Some(t.value) })
            }
            Value::Mapping(m) => {
                if m.len() != 1 {
                    let keys: Vec<String> = m.keys().map(short_key).collect();
                    let found = if keys.is_empty() {
                        "an empty mapping".to_string()
                    } else {
                        format!("{} keys ({})", keys.len(), keys.join(", "))
                    };
                    return Err(de::Error::custom(format!(
                        "found {found}; give exactly one of {}",
                        one_of()
                    )));
                }
                let mut it = m.into_iter();
                match it.next() {
                    Some((k, v)) => visitor.visit_enum(EnumDe { variant: k, value: Some(v) }),
                    None => Err(de::Error::custom("found an empty mapping")),
                }
            }
            Value::Null => {
                Err(de::Error::custom(format!("a value is missing (null); give one of {}", one_of())))
            }
            other => Err(de::Error::custom(format!(
                "invalid type: {}, expected one of {} (e.g. `{}: ...`)",
                unexpected(&other),
                one_of(),
                variants.first().copied().unwrap_or("kind")
            ))),
        }
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, len: usize, visitor: V) -> Result<V::Value, DeError> {
        match &self.0 {
            Value::Sequence(s) if s.len() != len => {
                Err(de::Error::invalid_length(s.len(), &format!("a list of {len} entries").as_str()))
            }
            _ => self.deserialize_any(visitor),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        unit unit_struct seq tuple_struct map struct identifier ignored_any
    }
}

fn short_key(k: &Value) -> String {
    match k {
        Value::String(s) => s.clone(),
        other => short(other),
    }
}

struct SeqDe(std::vec::IntoIter<Value>);

impl<'de> de::SeqAccess<'de> for SeqDe {
    type Error = DeError;
    fn next_element_seed<T: de::DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, DeError> {
        match self.0.next() {
            Some(v) => seed.deserialize(ValueDe(v)).map(Some),
            None => Ok(None),
        }
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
}

struct MapDe {
    iter: serde_yaml::mapping::IntoIter,
    value: Option<Value>,
}

impl<'de> MapAccess<'de> for MapDe {
    type Error = DeError;
    fn next_key_seed<K: de::DeserializeSeed<'de>>(&mut self, seed: K) -> Result<Option<K::Value>, DeError> {
        match self.iter.next() {
            Some((k, v)) => {
                self.value = Some(v);
                seed.deserialize(ValueDe(k)).map(Some)
            }
            None => Ok(None),
        }
    }
    fn next_value_seed<T: de::DeserializeSeed<'de>>(&mut self, seed: T) -> Result<T::Value, DeError> {
        match self.value.take() {
            Some(v) => seed.deserialize(ValueDe(v)),
            None => Err(de::Error::custom("a mapping value is missing")),
        }
    }
}

struct EnumDe {
    variant: Value,
    value: Option<Value>,
}

impl<'de> de::EnumAccess<'de> for EnumDe {
    type Error = DeError;
    type Variant = VariantDe;
    fn variant_seed<S: de::DeserializeSeed<'de>>(self, seed: S) -> Result<(S::Value, VariantDe), DeError> {
        let v = seed.deserialize(ValueDe(self.variant))?;
        Ok((v, VariantDe(self.value)))
    }
}

struct VariantDe(Option<Value>);

impl<'de> de::VariantAccess<'de> for VariantDe {
    type Error = DeError;
    fn unit_variant(self) -> Result<(), DeError> {
        match self.0 {
            None | Some(Value::Null) => Ok(()),
            Some(other) => Err(de::Error::invalid_type(unexpected(&other), &"no value")),
        }
    }
    fn newtype_variant_seed<T: de::DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, DeError> {
        match self.0 {
            Some(v) => seed.deserialize(ValueDe(v)),
            None => Err(de::Error::invalid_type(
                de::Unexpected::UnitVariant,
                &"a value after the kind (e.g. `uniform: [0.1, 0]`)",
            )),
        }
    }
    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, visitor: V) -> Result<V::Value, DeError> {
        match self.0 {
            Some(v) => ValueDe(v).deserialize_seq(visitor),
            None => Err(de::Error::invalid_type(de::Unexpected::UnitVariant, &"a list")),
        }
    }
    fn struct_variant<V: Visitor<'de>>(
        self,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, DeError> {
        match self.0 {
            Some(v) => ValueDe(v).deserialize_map(visitor),
            None => Err(de::Error::invalid_type(de::Unexpected::UnitVariant, &"a mapping of keys")),
        }
    }
}
