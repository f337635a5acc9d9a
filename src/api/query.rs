//! Query strings read into a handler's parameter struct (a derived
//! `Deserialize` with `Option` fields), in the words of the parameters:
//! an unknown or repeated name is refused, not ignored; a value that does not
//! parse says which parameter needs what ("every must be a whole number, got
//! \"ten\"", not "invalid digit found in string"); an enum value matches its
//! names without regard to case (`format=CSV`).

use std::fmt;

use serde::de::value::{MapDeserializer, StrDeserializer};
use serde::de::{self, DeserializeOwned, IntoDeserializer, Visitor};
use serde::forward_to_deserialize_any;

/// Why a query string was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum QueryError {
    /// A name the resource does not take (HTTP 400).
    Unknown {
        name: String,
        known: &'static [&'static str],
    },
    /// A name given twice (HTTP 400).
    Repeated(String),
    /// A value that does not parse (HTTP 422).
    Invalid(String),
}

impl fmt::Display for QueryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            QueryError::Unknown { name, known: [] } => {
                write!(
                    f,
                    "unknown query parameter {name:?}: this resource takes none"
                )
            }
            QueryError::Unknown { name, known } => write!(
                f,
                "unknown query parameter {name:?}: this resource takes {}",
                known.join(", ")
            ),
            QueryError::Repeated(name) => {
                write!(f, "query parameter {name:?} is given more than once")
            }
            QueryError::Invalid(detail) => f.write_str(detail),
        }
    }
}

impl std::error::Error for QueryError {}

impl de::Error for QueryError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        QueryError::Invalid(msg.to_string())
    }
}

/// Reads the decoded `name=value` pairs of a query string into `T`.
pub(super) fn from_pairs<T: DeserializeOwned>(
    pairs: Vec<(String, String)>,
) -> Result<T, QueryError> {
    T::deserialize(Pairs(pairs))
}

/// The whole query: a struct of parameters.
struct Pairs(Vec<(String, String)>);

impl<'de> de::Deserializer<'de> for Pairs {
    type Error = QueryError;

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, QueryError> {
        for (i, (name, _)) in self.0.iter().enumerate() {
            if !fields.contains(&name.as_str()) {
                return Err(QueryError::Unknown {
                    name: name.clone(),
                    known: fields,
                });
            }
            if self.0[..i].iter().any(|(earlier, _)| earlier == name) {
                return Err(QueryError::Repeated(name.clone()));
            }
        }
        visitor.visit_map(MapDeserializer::new(self.0.into_iter().map(
            |(name, value)| {
                let text = Text {
                    name: name.clone(),
                    value,
                };
                (name, text)
            },
        )))
    }

    /// Only structs are parameter sets.
    fn deserialize_any<V: Visitor<'de>>(self, _visitor: V) -> Result<V::Value, QueryError> {
        Err(QueryError::Invalid(
            "query parameters are read into a struct".to_owned(),
        ))
    }

    forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf option unit unit_struct newtype_struct seq tuple
        tuple_struct map enum identifier ignored_any
    }
}

/// One parameter's value, parsed as the field's type asks.
struct Text {
    name: String,
    value: String,
}

impl Text {
    fn invalid(&self, needs: &str) -> QueryError {
        QueryError::Invalid(format!(
            "{} must be {needs}, got {:?}",
            self.name, self.value
        ))
    }
}

impl<'de> IntoDeserializer<'de, QueryError> for Text {
    type Deserializer = Self;
    fn into_deserializer(self) -> Self {
        self
    }
}

/// `deserialize_<int>`: the value as that integer type.
macro_rules! integers {
    ($($method:ident $visit:ident $t:ty;)*) => {$(
        fn $method<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, QueryError> {
            match self.value.parse::<$t>() {
                Ok(n) => visitor.$visit(n),
                Err(_) if <$t>::MIN == 0 => Err(self.invalid(&format!(
                    "a whole number from 0 to {}",
                    <$t>::MAX
                ))),
                Err(_) => Err(self.invalid("a whole number")),
            }
        }
    )*};
}

impl<'de> de::Deserializer<'de> for Text {
    type Error = QueryError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, QueryError> {
        visitor.visit_string(self.value)
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, QueryError> {
        visitor.visit_some(self)
    }

    fn deserialize_bool<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, QueryError> {
        match self.value.to_ascii_lowercase().as_str() {
            "true" => visitor.visit_bool(true),
            "false" => visitor.visit_bool(false),
            _ => Err(self.invalid("true or false")),
        }
    }

    integers! {
        deserialize_u8 visit_u8 u8;
        deserialize_u16 visit_u16 u16;
        deserialize_u32 visit_u32 u32;
        deserialize_u64 visit_u64 u64;
        deserialize_i8 visit_i8 i8;
        deserialize_i16 visit_i16 i16;
        deserialize_i32 visit_i32 i32;
        deserialize_i64 visit_i64 i64;
    }

    /// A finite number (Rust also parses "NaN" and "inf").
    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, QueryError> {
        match self.value.parse::<f64>() {
            Ok(x) if x.is_finite() => visitor.visit_f64(x),
            _ => Err(self.invalid("a finite number")),
        }
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, QueryError> {
        self.deserialize_f64(visitor)
    }

    /// One of the variant names, in any case.
    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, QueryError> {
        match variants
            .iter()
            .find(|v| v.eq_ignore_ascii_case(&self.value))
        {
            Some(variant) => {
                let access: StrDeserializer<'_, QueryError> = variant.into_deserializer();
                visitor.visit_enum(access)
            }
            None => Err(self.invalid(&format!("one of {}", variants.join(", ")))),
        }
    }

    forward_to_deserialize_any! {
        i128 u128 char str string bytes byte_buf unit unit_struct newtype_struct
        seq tuple tuple_struct map struct identifier ignored_any
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, PartialEq, Deserialize)]
    #[serde(rename_all = "lowercase")]
    enum Format {
        Json,
        Csv,
    }

    #[derive(Debug, PartialEq, Deserialize)]
    struct Params {
        format: Option<Format>,
        every: Option<usize>,
        from: Option<f64>,
        limit: Option<u32>,
    }

    fn read(query: &[(&str, &str)]) -> Result<Params, QueryError> {
        from_pairs(
            query
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect(),
        )
    }

    fn invalid(query: &[(&str, &str)]) -> String {
        match read(query) {
            Err(QueryError::Invalid(detail)) => detail,
            other => panic!("{query:?}: {other:?}"),
        }
    }

    #[test]
    fn values_parse_as_their_fields() {
        assert_eq!(
            read(&[("format", "CSV"), ("every", "3"), ("from", "-1.5")]).unwrap(),
            Params {
                format: Some(Format::Csv),
                every: Some(3),
                from: Some(-1.5),
                limit: None,
            }
        );
        assert_eq!(
            read(&[("format", "Json")]).unwrap().format,
            Some(Format::Json)
        );
        assert_eq!(read(&[]).unwrap().every, None);
    }

    #[test]
    fn bad_values_say_what_the_parameter_needs() {
        assert_eq!(
            invalid(&[("every", "ten")]),
            format!(
                "every must be a whole number from 0 to {}, got \"ten\"",
                u64::MAX
            )
        );
        assert!(invalid(&[("every", "-1")]).starts_with("every must be a whole number"));
        assert_eq!(
            invalid(&[("limit", "99999999999")]),
            "limit must be a whole number from 0 to 4294967295, got \"99999999999\""
        );
        for x in ["abc", "NaN", "inf", ""] {
            assert_eq!(
                invalid(&[("from", x)]),
                format!("from must be a finite number, got {x:?}")
            );
        }
        assert_eq!(
            invalid(&[("format", "xml")]),
            "format must be one of json, csv, got \"xml\""
        );
    }

    #[test]
    fn unknown_and_repeated_names_are_refused() {
        assert_eq!(
            read(&[("every", "1"), ("evry", "2")]).unwrap_err(),
            QueryError::Unknown {
                name: "evry".into(),
                known: &["format", "every", "from", "limit"],
            }
        );
        assert_eq!(
            read(&[("every", "1"), ("every", "2")]).unwrap_err(),
            QueryError::Repeated("every".into())
        );
        #[derive(Debug, Deserialize)]
        struct None {}
        let e = from_pairs::<None>(vec![("x".into(), "1".into())]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown query parameter \"x\": this resource takes none"
        );
    }
}
