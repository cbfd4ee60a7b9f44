//! Typed, documented technique parameters, set from the command line as `KEY=VALUE` and parsed
//! once, before any GPU work, into one checked [`Params`] that the CLI, `compare`, `bench` and
//! the technique's constructor all read.
//!
//! - Like pbrt's `ReportUnused()`, a key a technique does not declare is an error that lists the
//!   keys it does declare: a misspelt parameter never silently falls back to a default.
//! - A choice is an enum declared beside its technique (deriving strum's `VariantArray` and
//!   `VariantNames`, so its words are written once, on its variants); the parsed value is the
//!   variant, read with [`Params::choice`], never matched again as a string.
//! - Rules between parameters ([`Rule`], e.g. PCF's `taps` must be a square) run in
//!   [`Params::parse`], so a bad combination fails with an error naming both parameters before a
//!   device is opened.

use std::collections::BTreeMap;
use std::fmt;
use strum::{VariantArray, VariantNames};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamKind {
    Int { min: i64, max: i64 },
    Float { min: f64, max: f64 },
    Bool,
    /// One of a fixed set of words: a [`Choice`] enum's, from [`words`].
    Choice(&'static [&'static str]),
    /// Free text the technique checks itself against the scene when it is built (mesh names).
    Text,
}

/// An enum whose variants are a parameter's words. Derive `strum::VariantArray` and
/// `strum::VariantNames` (with `#[strum(serialize_all = "snake_case")]`) and it is one.
pub trait Choice: VariantArray + VariantNames + Copy + 'static {}
impl<T: VariantArray + VariantNames + Copy + 'static> Choice for T {}

/// A choice's words, in variant order, for [`ParamKind::Choice`] in a `const` parameter table.
pub const fn words<T: VariantNames>() -> &'static [&'static str] {
    T::VARIANTS
}

/// The word of a choice's variant (its position in [`words`]).
pub fn word<T: Choice + PartialEq>(value: T) -> &'static str {
    <T as VariantNames>::VARIANTS[code(value) as usize]
}

/// A choice's position among its words: the code WGSL reads it as (see
/// [`crate::shaders::choice_constants`]).
pub fn code<T: Choice + PartialEq>(value: T) -> u32 {
    <T as VariantArray>::VARIANTS.iter().position(|v| *v == value).expect("a variant of its own enum") as u32
}

/// A declared parameter: its key, type and range, default (as it would be typed) and doc line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamDesc {
    pub key: &'static str,
    pub kind: ParamKind,
    pub default: &'static str,
    pub doc: &'static str,
}

/// A rule between parameters, checked by [`Params::parse`]: `check` returns why the values of
/// `keys` do not go together. The error names every key with its value.
#[derive(Clone, Copy, Debug)]
pub struct Rule {
    pub keys: &'static [&'static str],
    /// What the rule requires, in one line (for `penumbra techniques`).
    pub doc: &'static str,
    pub check: fn(&Params) -> Result<(), String>,
}

#[derive(Clone, Debug, PartialEq)]
enum Value {
    Int(i64),
    Float(f64),
    Bool(bool),
    /// The index of the word in `words`, the choice's words.
    Choice { index: usize, words: &'static [&'static str] },
    Text(String),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Int(v) => write!(f, "{v}"),
            Value::Float(v) => write!(f, "{v}"),
            Value::Bool(v) => write!(f, "{v}"),
            Value::Choice { index, words } => write!(f, "{}", words[*index]),
            Value::Text(v) => write!(f, "{v}"),
        }
    }
}

impl fmt::Display for ParamKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamKind::Int { min, max } => write!(f, "integer in [{min}, {max}]"),
            ParamKind::Float { min, max } => write!(f, "number in [{min}, {max}]"),
            ParamKind::Bool => write!(f, "true or false"),
            ParamKind::Choice(words) => write!(f, "one of {}", words.join("|")),
            ParamKind::Text => write!(f, "text"),
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ParamError {
    #[error("technique '{technique}' has no parameter '{key}'; known keys: {known}")]
    UnknownKey { technique: String, key: String, known: String },
    #[error("parameter '{key}' of technique '{technique}' expects {expected}, got '{value}'")]
    BadValue { technique: String, key: String, expected: String, value: String },
    #[error("parameter '{key}' is set twice")]
    Repeated { key: String },
    #[error("'{0}' is not KEY=VALUE")]
    Syntax(String),
    #[error("{technique}: {assignments}: {reason}")]
    Rule { technique: String, assignments: String, reason: String },
}

/// Splits `KEY=VALUE`.
pub fn split_assignment(text: &str) -> Result<(String, String), ParamError> {
    match text.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(ParamError::Syntax(text.to_string())),
    }
}

#[derive(Clone, Debug, PartialEq)]
struct Entry {
    value: Value,
    /// Given by the user rather than the default.
    set: bool,
}

/// Every declared parameter of one technique with its checked value: the default unless it was
/// set. Built only by [`Params::parse`].
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    technique: &'static str,
    values: BTreeMap<&'static str, Entry>,
}

impl Params {
    /// Checks `assignments` against `descs` (keys, types, ranges, words) and `rules`, and fills
    /// in defaults.
    pub fn parse(technique: &'static str, descs: &[ParamDesc], rules: &[Rule], assignments: &[(String, String)]) -> Result<Params, ParamError> {
        let mut values = BTreeMap::new();
        for desc in descs {
            let value = parse_value(technique, desc, desc.default)
                .unwrap_or_else(|e| panic!("default of {technique}.{} does not parse: {e}", desc.key));
            values.insert(desc.key, Entry { value, set: false });
        }
        for (key, text) in assignments {
            let desc = descs.iter().find(|d| d.key == key).ok_or_else(|| ParamError::UnknownKey {
                technique: technique.to_string(),
                key: key.clone(),
                known: if descs.is_empty() {
                    format!("none ('{technique}' takes no parameters)")
                } else {
                    descs.iter().map(|d| d.key).collect::<Vec<_>>().join(", ")
                },
            })?;
            let entry = values.get_mut(desc.key).expect("every declared key has a default");
            if entry.set {
                return Err(ParamError::Repeated { key: key.clone() });
            }
            *entry = Entry { value: parse_value(technique, desc, text)?, set: true };
        }
        let params = Params { technique, values };
        for rule in rules {
            (rule.check)(&params).map_err(|reason| ParamError::Rule {
                technique: technique.to_string(),
                assignments: rule.keys.iter().map(|k| format!("{k}={}", params.entry(k).value)).collect::<Vec<_>>().join(" with "),
                reason,
            })?;
        }
        Ok(params)
    }

    /// The technique these parameters were parsed for.
    pub fn technique(&self) -> &'static str {
        self.technique
    }

    fn entry(&self, key: &str) -> &Entry {
        self.values.get(key).unwrap_or_else(|| panic!("{}: '{key}' is not a declared parameter", self.technique))
    }

    /// The value of a declared integer parameter (a technique reading its own declared key).
    pub fn int(&self, key: &str) -> i64 {
        match self.entry(key).value {
            Value::Int(v) => v,
            ref other => panic!("{}: parameter '{key}' is not an integer: {other:?}", self.technique),
        }
    }

    pub fn float(&self, key: &str) -> f64 {
        match self.entry(key).value {
            Value::Float(v) => v,
            ref other => panic!("{}: parameter '{key}' is not a number: {other:?}", self.technique),
        }
    }

    pub fn flag(&self, key: &str) -> bool {
        match self.entry(key).value {
            Value::Bool(v) => v,
            ref other => panic!("{}: parameter '{key}' is not a flag: {other:?}", self.technique),
        }
    }

    /// The variant of a declared choice; `T` must be the enum whose [`words`] the parameter
    /// was declared with.
    pub fn choice<T: Choice>(&self, key: &str) -> T {
        match self.entry(key).value {
            Value::Choice { index, words } => {
                assert!(words == <T as VariantNames>::VARIANTS, "{}: parameter '{key}' is not a choice of {}", self.technique, std::any::type_name::<T>());
                <T as VariantArray>::VARIANTS[index]
            }
            ref other => panic!("{}: parameter '{key}' is not a choice: {other:?}", self.technique),
        }
    }

    pub fn text(&self, key: &str) -> &str {
        match &self.entry(key).value {
            Value::Text(v) => v,
            other => panic!("{}: parameter '{key}' is not text: {other:?}", self.technique),
        }
    }

    /// Whether these parameters declare `key` (a caller reading several kinds of parameters).
    pub fn declares(&self, key: &str) -> bool {
        self.values.contains_key(key)
    }

    /// Whether the user set `key` (rather than leaving its default).
    pub fn is_set(&self, key: &str) -> bool {
        self.entry(key).set
    }

    /// (key, value, set by the user) in key order.
    pub fn entries(&self) -> Vec<(&'static str, String, bool)> {
        self.values.iter().map(|(k, e)| (*k, e.value.to_string(), e.set)).collect()
    }

    /// `key=value` pairs in key order, for reports.
    pub fn describe(&self) -> Vec<(String, String)> {
        self.values.iter().map(|(k, e)| (k.to_string(), e.value.to_string())).collect()
    }
}

fn parse_value(technique: &str, desc: &ParamDesc, text: &str) -> Result<Value, ParamError> {
    let bad = || ParamError::BadValue {
        technique: technique.to_string(),
        key: desc.key.to_string(),
        expected: desc.kind.to_string(),
        value: text.to_string(),
    };
    match desc.kind {
        ParamKind::Int { min, max } => {
            let v: i64 = text.parse().map_err(|_| bad())?;
            if v < min || v > max {
                return Err(bad());
            }
            Ok(Value::Int(v))
        }
        ParamKind::Float { min, max } => {
            let v: f64 = text.parse().map_err(|_| bad())?;
            // Infinity only where the range is open to it (ao.radius=inf: unbounded).
            if v.is_nan() || v < min || v > max || (v.is_infinite() && v != max && v != min) {
                return Err(bad());
            }
            Ok(Value::Float(v))
        }
        ParamKind::Bool => match text {
            "true" | "1" | "on" | "yes" => Ok(Value::Bool(true)),
            "false" | "0" | "off" | "no" => Ok(Value::Bool(false)),
            _ => Err(bad()),
        },
        ParamKind::Choice(words) => words.iter().position(|w| *w == text).map(|index| Value::Choice { index, words }).ok_or_else(bad),
        ParamKind::Text => Ok(Value::Text(text.to_string())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
    #[strum(serialize_all = "snake_case")]
    enum Filter {
        None,
        Pcf,
    }

    const DESCS: &[ParamDesc] = &[
        ParamDesc { key: "taps", kind: ParamKind::Int { min: 1, max: 64 }, default: "16", doc: "taps" },
        ParamDesc { key: "bias", kind: ParamKind::Float { min: 0.0, max: 1.0 }, default: "0.005", doc: "bias" },
        ParamDesc { key: "blur", kind: ParamKind::Bool, default: "false", doc: "blur" },
        ParamDesc { key: "filter", kind: ParamKind::Choice(words::<Filter>()), default: "pcf", doc: "filter" },
    ];

    const RULES: &[Rule] = &[Rule {
        keys: &["filter", "taps"],
        doc: "pcf takes an even number of taps",
        check: |p| if p.choice::<Filter>("filter") == Filter::Pcf && p.int("taps") % 2 == 1 { Err("pcf takes an even number of taps".into()) } else { Ok(()) },
    }];

    fn parse(pairs: &[(&str, &str)]) -> Result<Params, ParamError> {
        let sets: Vec<(String, String)> = pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        Params::parse("t", DESCS, RULES, &sets)
    }

    #[test]
    fn defaults_fill_in_and_assignments_override() {
        let p = parse(&[("taps", "4"), ("filter", "none")]).unwrap();
        assert_eq!(p.int("taps"), 4);
        assert_eq!(p.float("bias"), 0.005);
        assert!(!p.flag("blur"));
        assert_eq!(p.choice::<Filter>("filter"), Filter::None);
        assert!(p.is_set("taps") && !p.is_set("bias"));
        assert_eq!(word(Filter::Pcf), "pcf");
    }

    #[test]
    fn unknown_key_lists_known_keys() {
        let e = parse(&[("tap", "4")]).unwrap_err();
        assert_eq!(e.to_string(), "technique 't' has no parameter 'tap'; known keys: taps, bias, blur, filter");
    }

    #[test]
    fn wrong_types_and_ranges_are_errors() {
        for (k, v) in [("taps", "four"), ("taps", "0"), ("bias", "nan"), ("bias", "2"), ("blur", "maybe"), ("filter", "vsm")] {
            let e = parse(&[(k, v)]).unwrap_err();
            assert!(matches!(e, ParamError::BadValue { .. }), "{k}={v}: {e}");
        }
        assert!(matches!(parse(&[("taps", "4"), ("taps", "8")]), Err(ParamError::Repeated { .. })));
    }

    #[test]
    fn a_broken_rule_names_both_parameters() {
        let e = parse(&[("taps", "5")]).unwrap_err();
        assert_eq!(e.to_string(), "t: filter=pcf with taps=5: pcf takes an even number of taps");
        assert!(parse(&[("taps", "5"), ("filter", "none")]).is_ok());
    }

    #[test]
    #[should_panic(expected = "not a choice of")]
    fn a_choice_read_as_another_enum_panics() {
        #[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
        enum Other {
            A,
            B,
        }
        parse(&[]).unwrap().choice::<Other>("filter");
    }

    #[test]
    fn assignments_split_on_the_first_equals() {
        assert_eq!(split_assignment("a=b=c").unwrap(), ("a".into(), "b=c".into()));
        assert!(split_assignment("novalue").is_err());
        assert!(split_assignment("=3").is_err());
    }
}
