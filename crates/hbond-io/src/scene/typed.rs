//! Deserialization with typed errors: a deserializer over a
//! [`serde_yaml::Value`] whose error, [`DeError`], keeps what serde reports
//! through the constructors of [`serde::de::Error`] (an unknown field and
//! the valid ones, a missing field, an unexpected value and what was
//! expected) as data, so that the messages of `messages` are built from
//! kinds, not from serde's or serde_yaml's message texts.
//!
//! It is built from serde's own value deserializers
//! ([`serde::de::value`]), which are generic over the error type; the
//! scene's text has been parsed into a `Value` by serde_yaml before, so
//! the locations come from `locate`.

use serde::de::value::{MapAccessDeserializer, MapDeserializer, SeqDeserializer};
use serde::de::{self, IntoDeserializer, Unexpected, Visitor};
use serde_yaml::Value;
use std::fmt;

/// What a value was, when serde found it of the wrong type or out of range.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Found {
    /// `null` or nothing after the colon.
    Null,
    /// A string, as written.
    Str(String),
    /// Anything else (a number, a boolean, a list, a mapping).
    Other,
}

impl Found {
    fn of(u: &Unexpected) -> Found {
        match u {
            Unexpected::Unit | Unexpected::Option => Found::Null,
            Unexpected::Str(s) => Found::Str(s.to_string()),
            _ => Found::Other,
        }
    }
}

/// A deserialization error, by kind, as serde's constructors report it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum DeError {
    /// A value of the wrong type (`invalid_type`) or out of the type's
    /// range (`invalid_value`, e.g. a negative count).
    Unexpected {
        /// `invalid type` or `invalid value`.
        what: &'static str,
        /// What was found, by kind.
        found: Found,
        /// What was found, in serde's words (`string "abc"`, `integer `-3``).
        shown: String,
        /// What serde expected, in Rust's terms (`usize`, `struct Material`).
        expected: String,
    },
    /// A list or a mapping of the wrong length.
    Length {
        /// The length found.
        len: usize,
        /// What serde expected.
        expected: String,
    },
    /// A value not among the variants of an enum.
    UnknownVariant {
        /// The value as written.
        variant: String,
        /// The valid values.
        expected: Vec<String>,
    },
    /// A key not among the fields of a struct.
    UnknownField {
        /// The key as written.
        field: String,
        /// The valid keys (aliases included).
        expected: Vec<String>,
    },
    /// A required key left out.
    MissingField(String),
    /// A key given twice.
    DuplicateField(String),
    /// An error of the core's own deserializers, with its message.
    Custom(String),
}

impl fmt::Display for DeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DeError::Unexpected {
                what,
                shown,
                expected,
                ..
            } => write!(f, "{what}: {shown}, expected {expected}"),
            DeError::Length { len, expected } => {
                write!(f, "invalid length {len}, expected {expected}")
            }
            DeError::UnknownVariant { variant, .. } => write!(f, "unknown variant `{variant}`"),
            DeError::UnknownField { field, .. } => write!(f, "unknown field `{field}`"),
            DeError::MissingField(k) => write!(f, "missing field `{k}`"),
            DeError::DuplicateField(k) => write!(f, "duplicate field `{k}`"),
            DeError::Custom(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for DeError {}

impl de::Error for DeError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        DeError::Custom(msg.to_string())
    }
    fn invalid_type(unexp: Unexpected, exp: &dyn de::Expected) -> Self {
        DeError::Unexpected {
            what: "invalid type",
            found: Found::of(&unexp),
            shown: unexp.to_string(),
            expected: exp.to_string(),
        }
    }
    fn invalid_value(unexp: Unexpected, exp: &dyn de::Expected) -> Self {
        DeError::Unexpected {
            what: "invalid value",
            found: Found::of(&unexp),
            shown: unexp.to_string(),
            expected: exp.to_string(),
        }
    }
    fn invalid_length(len: usize, exp: &dyn de::Expected) -> Self {
        DeError::Length {
            len,
            expected: exp.to_string(),
        }
    }
    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        DeError::UnknownVariant {
            variant: variant.to_string(),
            expected: expected.iter().map(|s| s.to_string()).collect(),
        }
    }
    fn unknown_field(field: &str, expected: &'static [&'static str]) -> Self {
        DeError::UnknownField {
            field: field.to_string(),
            expected: expected.iter().map(|s| s.to_string()).collect(),
        }
    }
    fn missing_field(field: &'static str) -> Self {
        DeError::MissingField(field.to_string())
    }
    fn duplicate_field(field: &'static str) -> Self {
        DeError::DuplicateField(field.to_string())
    }
}

/// What a YAML value is, in serde's words, for an error found without
/// serde (by the schema check of `schema::check`).
pub(crate) fn unexpected(v: &Value) -> Unexpected<'_> {
    match v {
        Value::Null => Unexpected::Unit,
        Value::Bool(b) => Unexpected::Bool(*b),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => Unexpected::Unsigned(u),
            (_, Some(i)) => Unexpected::Signed(i),
            _ => Unexpected::Float(n.as_f64().unwrap_or(f64::NAN)),
        },
        Value::String(s) => Unexpected::Str(s),
        Value::Sequence(_) => Unexpected::Seq,
        Value::Mapping(_) => Unexpected::Map,
        Value::Tagged(_) => Unexpected::Enum,
    }
}

/// A deserializer over a borrowed YAML value, with [`DeError`] errors.
#[derive(Clone, Copy)]
pub(crate) struct ValueDe<'a>(pub &'a Value);

impl<'de> IntoDeserializer<'de, DeError> for ValueDe<'_> {
    type Deserializer = Self;
    fn into_deserializer(self) -> Self {
        self
    }
}

/// The entries of a mapping, for serde's map deserializer.
fn entries(m: &serde_yaml::Mapping) -> impl Iterator<Item = (ValueDe<'_>, ValueDe<'_>)> {
    m.iter().map(|(k, v)| (ValueDe(k), ValueDe(v)))
}

impl<'de> de::Deserializer<'de> for ValueDe<'_> {
    type Error = DeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self.0 {
            Value::Null => visitor.visit_unit(),
            Value::Bool(b) => visitor.visit_bool(*b),
            Value::Number(n) => match (n.as_u64(), n.as_i64()) {
                (Some(u), _) => visitor.visit_u64(u),
                (_, Some(i)) => visitor.visit_i64(i),
                _ => visitor.visit_f64(n.as_f64().unwrap_or(f64::NAN)),
            },
            Value::String(s) => visitor.visit_str(s),
            Value::Sequence(s) => {
                let mut seq = SeqDeserializer::new(s.iter().map(ValueDe));
                let out = visitor.visit_seq(&mut seq)?;
                seq.end()?;
                Ok(out)
            }
            Value::Mapping(m) => {
                let mut map = MapDeserializer::new(entries(m));
                let out = visitor.visit_map(&mut map)?;
                map.end()?;
                Ok(out)
            }
            Value::Tagged(_) => self.deserialize_enum("", &[], visitor),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, DeError> {
        match self.0 {
            Value::Null => visitor.visit_none(),
            _ => visitor.visit_some(self),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, DeError> {
        visitor.visit_newtype_struct(self)
    }

    /// A unit variant is a string; a variant with a value is a mapping of
    /// one key (`{strain: 0.01}`) or a YAML tag (`!strain 0.01`).
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, DeError> {
        match self.0 {
            Value::String(s) => visitor.visit_enum(s.as_str().into_deserializer()),
            Value::Mapping(m) if m.len() == 1 => {
                visitor.visit_enum(MapAccessDeserializer::new(MapDeserializer::new(entries(m))))
            }
            Value::Tagged(t) => {
                let tag = t.tag.to_string().trim_start_matches('!').to_string();
                let one = std::iter::once((tag, ValueDe(&t.value)));
                visitor.visit_enum(MapAccessDeserializer::new(MapDeserializer::new(one)))
            }
            other => Err(de::Error::invalid_type(
                unexpected(other),
                &"a string or a mapping with a single key",
            )),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct seq tuple tuple_struct map struct
        identifier ignored_any
    }
}

/// Deserialize `T` from a YAML value, with the path of the error.
pub(crate) fn from_value<T: de::DeserializeOwned>(
    v: &Value,
) -> Result<T, serde_path_to_error::Error<DeError>> {
    serde_path_to_error::deserialize(ValueDe(v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use hbond_core::params::{Material, Stage};

    fn parse(text: &str) -> Value {
        serde_yaml::from_str(text).unwrap()
    }

    /// The errors are kinds with their data, not texts.
    #[test]
    fn errors_keep_their_kind_and_data() {
        let e = from_value::<Material>(&parse("{radiuss: 1}")).unwrap_err();
        assert_eq!(e.path().to_string(), "radiuss");
        match e.into_inner() {
            DeError::UnknownField { field, expected } => {
                assert_eq!(field, "radiuss");
                assert!(expected.contains(&"radius".to_string()));
            }
            other => panic!("{other:?}"),
        }
        let e = from_value::<Material>(&parse("{radius: abc}")).unwrap_err();
        assert_eq!(e.path().to_string(), "radius");
        assert!(matches!(
            e.into_inner(),
            DeError::Unexpected { found: Found::Str(s), .. } if s == "abc"
        ));
        let e = from_value::<Vec<Stage>>(&parse("[{type: isotropic, steps: 1}]")).unwrap_err();
        assert_eq!(e.into_inner(), DeError::MissingField("pressure".into()));
    }

    /// What serde_yaml's own deserializer accepts, this one accepts alike.
    #[test]
    fn values_read_as_with_serde_yaml() {
        for text in [
            "[{type: general, steps: 2, e11: {strain: 0.01}, s22: {stress: 1.0e5}}]",
            "[{type: cyclic, control: {s11: {amplitude: 1.0e4}}, cycles: 1, steps_per_cycle: 4}]",
            "[{type: isotropic, pressure: 100000, steps: 3, name: a}]",
        ] {
            let v = parse(text);
            let ours: Vec<Stage> = from_value(&v).unwrap();
            let theirs: Vec<Stage> = serde_yaml::from_value(v).unwrap();
            assert_eq!(ours, theirs);
        }
        let v = parse("{bond: null, radius: 2, friction_angle_deg: 25.5}");
        let ours: Material = from_value(&v).unwrap();
        assert_eq!(ours, serde_yaml::from_value::<Material>(v).unwrap());
    }
}
