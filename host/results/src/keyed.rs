//! The benchmark's words as they appear in documents. `armbench-core` has no serde: its enums
//! (roles, requirement kinds, scopes, models, verdicts) carry their own keys and labels, and
//! these adapters write and read them through those (`#[serde(with = "keyed")]`), so a
//! document holds the same strings as before while the Rust side holds types.

use schemars::{Schema, SchemaGenerator, json_schema};
use serde::{Deserialize, Deserializer, Serializer, de};

use armbench_core::criteria::Criterion;
use armbench_core::evaluation::{RequirementKind, Roles, Scope, Verdict};
use armbench_core::model::ModelId;

/// A value written as a string and read back from it.
pub trait Keyed: Sized {
    /// What the string names, for error messages (`a verdict`, `a controller role`).
    const WHAT: &'static str;
    /// Every value it can be, in a fixed order (the schema's `enum`, error messages).
    fn all() -> Vec<Self>;
    fn to_key(&self) -> String;
    fn from_key(key: &str) -> Option<Self>;
}

fn expected<T: Keyed>() -> String {
    T::all().iter().map(|v| format!("`{}`", v.to_key())).collect::<Vec<_>>().join(", ")
}

impl Keyed for Verdict {
    const WHAT: &'static str = "a verdict";
    fn all() -> Vec<Self> {
        Verdict::ALL.to_vec()
    }
    fn to_key(&self) -> String {
        self.key().into()
    }
    fn from_key(key: &str) -> Option<Self> {
        Verdict::from_key(key)
    }
}

impl Keyed for Roles {
    const WHAT: &'static str = "a controller role";
    fn all() -> Vec<Self> {
        Roles::ALL.to_vec()
    }
    fn to_key(&self) -> String {
        self.key().into()
    }
    fn from_key(key: &str) -> Option<Self> {
        Roles::from_key(key)
    }
}

impl Keyed for RequirementKind {
    const WHAT: &'static str = "a requirement";
    fn all() -> Vec<Self> {
        RequirementKind::all().collect()
    }
    fn to_key(&self) -> String {
        self.key().into()
    }
    fn from_key(key: &str) -> Option<Self> {
        RequirementKind::from_key(key)
    }
}

impl Keyed for Scope {
    const WHAT: &'static str = "a requirement's scope";
    fn all() -> Vec<Self> {
        Scope::all().collect()
    }
    fn to_key(&self) -> String {
        self.label()
    }
    fn from_key(key: &str) -> Option<Self> {
        Scope::from_label(key)
    }
}

impl Keyed for Criterion {
    const WHAT: &'static str = "a criterion";
    fn all() -> Vec<Self> {
        Criterion::ALL.to_vec()
    }
    fn to_key(&self) -> String {
        self.key().into()
    }
    fn from_key(key: &str) -> Option<Self> {
        Criterion::from_key(key)
    }
}

/// A model by its key: `nom`, `m1.3`, `nom.gain_x2.5`: what every `model` field of a document
/// holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ModelKey(pub ModelId);

impl Keyed for ModelKey {
    const WHAT: &'static str = "a model key";
    fn all() -> Vec<Self> {
        ModelId::all().map(ModelKey).collect()
    }
    fn to_key(&self) -> String {
        self.0.key()
    }
    fn from_key(key: &str) -> Option<Self> {
        ModelId::from_key(key).map(ModelKey)
    }
}

impl std::fmt::Display for ModelKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0.key())
    }
}

/// A model by its label: `M_nom`, `M1 #3`, `M_nom, delay x4`, for people: a document's
/// `model_label`, beside the key in `model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ModelLabel(pub ModelId);

impl Keyed for ModelLabel {
    const WHAT: &'static str = "a model";
    fn all() -> Vec<Self> {
        ModelId::all().map(ModelLabel).collect()
    }
    fn to_key(&self) -> String {
        self.0.to_string()
    }
    fn from_key(key: &str) -> Option<Self> {
        ModelId::from_label(key).map(ModelLabel)
    }
}

impl std::fmt::Display for ModelLabel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

pub fn serialize<T: Keyed, S: Serializer>(value: &T, serializer: S) -> Result<S::Ok, S::Error> {
    serializer.serialize_str(&value.to_key())
}

pub fn deserialize<'de, T: Keyed, D: Deserializer<'de>>(deserializer: D) -> Result<T, D::Error> {
    let key = std::borrow::Cow::<'de, str>::deserialize(deserializer)?;
    T::from_key(&key).ok_or_else(|| {
        de::Error::custom(format_args!("{key:?} is not {} (expected one of {})", T::WHAT, expected::<T>()))
    })
}

/// The JSON Schema of a keyed value: one of its strings.
pub fn schema<T: Keyed>(_: &mut SchemaGenerator) -> Schema {
    let keys: Vec<String> = T::all().iter().map(Keyed::to_key).collect();
    json_schema!({ "type": "string", "enum": keys })
}

/// The JSON Schema of an optional keyed value: one of its strings, or null.
pub fn option_schema<T: Keyed>(_: &mut SchemaGenerator) -> Schema {
    let mut keys: Vec<serde_json::Value> = T::all().iter().map(|v| v.to_key().into()).collect();
    keys.push(serde_json::Value::Null);
    json_schema!({ "type": ["string", "null"], "enum": keys })
}

/// The same for an `Option` (null when absent).
pub mod option {
    use super::*;

    pub fn serialize<T: Keyed, S: Serializer>(value: &Option<T>, serializer: S) -> Result<S::Ok, S::Error> {
        match value {
            Some(v) => serializer.serialize_str(&v.to_key()),
            None => serializer.serialize_none(),
        }
    }

    pub fn deserialize<'de, T: Keyed, D: Deserializer<'de>>(deserializer: D) -> Result<Option<T>, D::Error> {
        match Option::<std::borrow::Cow<'de, str>>::deserialize(deserializer)? {
            None => Ok(None),
            Some(key) => T::from_key(&key).map(Some).ok_or_else(|| {
                de::Error::custom(format_args!("{key:?} is not {} (expected one of {})", T::WHAT, expected::<T>()))
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<T: Keyed + PartialEq + std::fmt::Debug>(value: T) {
        assert_eq!(T::from_key(&value.to_key()), Some(value));
    }

    #[test]
    fn every_word_reads_back_as_itself() {
        Verdict::ALL.into_iter().for_each(round_trip);
        Roles::ALL.into_iter().for_each(round_trip);
        RequirementKind::all().for_each(round_trip);
        Scope::all().for_each(round_trip);
        ModelId::all().map(ModelKey).for_each(round_trip);
        ModelId::all().map(ModelLabel).for_each(round_trip);
        Criterion::ALL.into_iter().for_each(round_trip);
    }

    #[test]
    fn the_strings_are_the_documents_own() {
        assert_eq!(Roles::Both.to_key(), "R1=R2");
        assert_eq!(Scope::Run(ModelId::GainMargin).to_key(), "M_nom, loop gain x2.5");
        assert_eq!(ModelKey(ModelId::M2(9)).to_key(), "m2.10");
        assert_eq!(ModelLabel(ModelId::M1(2)).to_key(), "M1 #3");
        assert_eq!(Verdict::RequirementMissed.to_key(), "requirement_missed");
    }
}
