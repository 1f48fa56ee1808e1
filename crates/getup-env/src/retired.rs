//! Settings that were removed (failed experiments, documented in docs/ with the commit that ran
//! them). A config struct keeps each as a [`Retired`] field so that files written while it
//! existed still read: a value that did nothing (absent, null, 0, false) is accepted, any other
//! is refused by the struct's check, naming the setting, since the run it asks for no longer exists.

use serde::de::{self, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use std::fmt;

/// What an older file held for a removed setting.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Retired {
    /// Absent, or the value that did nothing.
    #[default]
    Inert,
    /// A value that changed the run.
    Set,
}

impl Retired {
    /// `Err` naming `name` and where its runs are told when an older file set it.
    pub fn check(self, name: &str, record: &str) -> Result<(), String> {
        match self {
            Retired::Inert => Ok(()),
            Retired::Set => Err(format!(
                "`{name}` was removed (a failed experiment: {record}); delete it from the file"
            )),
        }
    }
}

impl<'de> serde::Deserialize<'de> for Retired {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Retired;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("any value")
            }
            fn visit_none<E: de::Error>(self) -> Result<Retired, E> {
                Ok(Retired::Inert)
            }
            fn visit_unit<E: de::Error>(self) -> Result<Retired, E> {
                Ok(Retired::Inert)
            }
            fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Retired, D::Error> {
                d.deserialize_any(V)
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<Retired, E> {
                Ok(if v { Retired::Set } else { Retired::Inert })
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Retired, E> {
                Ok(if v == 0 { Retired::Inert } else { Retired::Set })
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Retired, E> {
                Ok(if v == 0 { Retired::Inert } else { Retired::Set })
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Retired, E> {
                Ok(if v == 0.0 {
                    Retired::Inert
                } else {
                    Retired::Set
                })
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Retired, E> {
                Ok(if v.is_empty() {
                    Retired::Inert
                } else {
                    Retired::Set
                })
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Retired, A::Error> {
                while a.next_element::<IgnoredAny>()?.is_some() {}
                Ok(Retired::Set)
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Retired, A::Error> {
                while a.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(Retired::Set)
            }
        }
        d.deserialize_any(V)
    }
}

/// For `#[serde(deserialize_with)]`: a removed setting whose value that did nothing was `inert`
/// (1 steps, `"range"`), not 0: [`Retired::Inert`] when absent or `inert`, else [`Retired::Set`].
pub fn retired_unless<'de, D: Deserializer<'de>, T: serde::Deserialize<'de> + PartialEq>(
    d: D,
    inert: T,
) -> Result<Retired, D::Error> {
    Ok(match <Option<T> as serde::Deserialize>::deserialize(d)? {
        Some(v) if v != inert => Retired::Set,
        _ => Retired::Inert,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize)]
    struct File {
        #[serde(default)]
        gone: Retired,
    }

    fn read(text: &str) -> Retired {
        toml::from_str::<File>(text).unwrap().gone
    }

    #[test]
    fn a_removed_setting_reads_inert_unless_an_older_file_set_it() {
        assert_eq!(read(""), Retired::Inert);
        assert_eq!(read("gone = 0"), Retired::Inert);
        assert_eq!(read("gone = 0.0"), Retired::Inert);
        assert_eq!(read("gone = false"), Retired::Inert);
        assert_eq!(read("gone = -4.0"), Retired::Set);
        assert_eq!(read("gone = 40000"), Retired::Set);
        let err = read("gone = 0.3").check("gone", "docs/x.md").unwrap_err();
        assert!(
            err.contains("`gone` was removed") && err.contains("docs/x.md"),
            "{err}"
        );
        assert!(Retired::Inert.check("gone", "").is_ok());
    }
}
