//! Deserializers for option structs whose fields the command line reads as
//! text ([`crate::render::RenderOptions`], [`crate::analyze::AnalyzeRequest`],
//! [`crate::bench::BenchOptions`]): each field takes the text the flag takes
//! and reads it with the same parser (`FromStr` or the flag's own function),
//! so a keyword and a flag accept the same values and fail with the same
//! message. Numbers and booleans are taken as their text (`2` as `"2"`,
//! `0.1` as `"0.1"`), and a list as its items joined by commas where the
//! flag takes a comma-separated list.

use crate::error::{Error, Result};
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;
use std::str::FromStr;

/// A field's value as the text of its flag.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Text(pub String);

struct TextVisitor;

impl<'de> Visitor<'de> for TextVisitor {
    type Value = Text;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("text, a number, or a list of them")
    }

    fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<Text, E> {
        Ok(Text(v.to_string()))
    }

    fn visit_string<E: de::Error>(self, v: String) -> std::result::Result<Text, E> {
        Ok(Text(v))
    }

    fn visit_bool<E: de::Error>(self, v: bool) -> std::result::Result<Text, E> {
        Ok(Text(v.to_string()))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Text, E> {
        Ok(Text(v.to_string()))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Text, E> {
        Ok(Text(v.to_string()))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Text, E> {
        // The shortest text that reads back as the same double.
        Ok(Text(ryu::Buffer::new().format(v).to_string()))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Text, A::Error> {
        let mut parts = Vec::new();
        while let Some(Text(t)) = seq.next_element::<Text>()? {
            parts.push(t);
        }
        Ok(Text(parts.join(",")))
    }
}

impl<'de> Deserialize<'de> for Text {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Text, D::Error> {
        d.deserialize_any(TextVisitor)
    }
}

/// One text, or a list of texts kept apart (for repeatable flags whose
/// values may hold commas, such as `--overlay 'P(1,1,0.1)'`).
struct Texts(Vec<String>);

impl<'de> Deserialize<'de> for Texts {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Texts, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Texts;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("text or a list of texts")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<Texts, E> {
                Ok(Texts(vec![v.to_string()]))
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<Texts, A::Error> {
                let mut out = Vec::new();
                while let Some(Text(t)) = seq.next_element::<Text>()? {
                    out.push(t);
                }
                Ok(Texts(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// Reads `text` with `parse`, the error as the deserializer's.
fn read<T, E: de::Error>(
    text: &str,
    parse: impl FnOnce(&str) -> Result<T>,
) -> std::result::Result<T, E> {
    parse(text).map_err(|e| E::custom(e))
}

/// A number field, read as the flag reads it (Rust's `FromStr`).
pub(crate) fn number<'de, D, T>(d: D) -> std::result::Result<T, D::Error>
where
    D: Deserializer<'de>,
    T: FromStr,
    T::Err: fmt::Display,
{
    with(d, from_str)
}

/// [`number`] for an optional field (`null`: not given).
pub(crate) fn number_opt<'de, D, T>(d: D) -> std::result::Result<Option<T>, D::Error>
where
    D: Deserializer<'de>,
    T: FromStr,
    T::Err: fmt::Display,
{
    with_opt(d, from_str)
}

/// An optional text field (a number given as its text).
pub(crate) fn text_opt<'de, D: Deserializer<'de>>(
    d: D,
) -> std::result::Result<Option<String>, D::Error> {
    Ok(Option::<Text>::deserialize(d)?.map(|t| t.0))
}

/// A field read by `parse` (the flag's own value parser).
pub(crate) fn with<'de, D, T>(
    d: D,
    parse: impl FnOnce(&str) -> Result<T>,
) -> std::result::Result<T, D::Error>
where
    D: Deserializer<'de>,
{
    let Text(t) = Text::deserialize(d)?;
    read(&t, parse)
}

/// [`with`] for an optional field (`null`: not given).
pub(crate) fn with_opt<'de, D, T>(
    d: D,
    parse: impl FnOnce(&str) -> Result<T>,
) -> std::result::Result<Option<T>, D::Error>
where
    D: Deserializer<'de>,
{
    match Option::<Text>::deserialize(d)? {
        None => Ok(None),
        Some(Text(t)) => read(&t, parse).map(Some),
    }
}

/// A repeatable field: one text or a list, each read by `parse`.
pub(crate) fn with_each<'de, D, T>(
    d: D,
    parse: impl Fn(&str) -> Result<T>,
) -> std::result::Result<Vec<T>, D::Error>
where
    D: Deserializer<'de>,
{
    let Texts(all) = Texts::deserialize(d)?;
    all.iter().map(|t| read(t, &parse)).collect()
}

/// `FromStr` of a number, its error naming the text given.
fn from_str<T: FromStr>(s: &str) -> Result<T>
where
    T::Err: fmt::Display,
{
    s.trim().parse::<T>().map_err(|e| {
        Error::Usage(format!(
            "cannot read {} as a number: {e}",
            crate::error::quote(s)
        ))
    })
}
