//! The study file (YAML), read through serde.
//!
//! The file is parsed into a YAML tree (malformed YAML and duplicate keys are refused there),
//! then deserialised into [`StudyFile`] through `serde_path_to_error`, so that every error
//! carries its key path (`ladders[0].values`). Unknown keys are refused with a "did you mean"
//! suggestion ([`crate::case::suggest`]) and the allowed keys. A key given as `null` is an error,
//! not an absent key. Errors read `<file>: <key path>: <message>`.
//!
//! Flexible values (a string or a list, a command-line form or a mapping) are read by the
//! visitors below rather than by untagged enums, so that an error inside a mapping keeps its
//! own message and path.
use super::quantity::{parse_scale, Quantity, Scale, Stat, STATS};
use super::spec::{default_name, expand_keys, Ladder, Reference, Study};
use crate::case;
use serde::de::{self, DeserializeOwned, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use serde_yaml::Value;
use std::fmt;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

/// The top-level keys of a study file (as [`StudyFile`] has them; a unit test checks).
const STUDY_KEYS: &[&str] =
    &["case", "set", "ladders", "quantities", "reference", "out", "ranks", "mpirun", "timeout_s", "petsc"];

/// A study file. Every key is optional; the command line adds to it or overrides it.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    /// The case file.
    #[serde(default, deserialize_with = "present")]
    case: Option<String>,
    /// `--set`s of every run: a mapping `{key.path: value}`, a list of `key=value`, or one.
    #[serde(default, deserialize_with = "sets")]
    set: Option<Vec<String>>,
    /// The ladders, each `"[NAME:]KEY=V1,V2,..."` or `{name, key, values}`.
    #[serde(default, deserialize_with = "ladders")]
    ladders: Option<Vec<Item<Ladder>>>,
    /// The quantities, each `"COLUMN[:STAT|@T][=EXACT][/SCALE]"` or `{column, stat|at, exact, scale}`.
    #[serde(default, deserialize_with = "quantities")]
    quantities: Option<Vec<Item<Quantity>>>,
    /// `finest` or a results directory.
    #[serde(default, deserialize_with = "present")]
    reference: Option<String>,
    /// The study directory.
    #[serde(default, deserialize_with = "present")]
    out: Option<String>,
    /// MPI ranks per run.
    #[serde(default, deserialize_with = "ranks")]
    ranks: Option<u32>,
    /// The MPI launcher, split at spaces.
    #[serde(default, deserialize_with = "present")]
    mpirun: Option<String>,
    /// Seconds after which a run is stopped.
    #[serde(default, deserialize_with = "timeout")]
    timeout_s: Option<f64>,
    /// PETSc options of every run: a list, or one string split at spaces.
    #[serde(default, deserialize_with = "petsc")]
    petsc: Option<Vec<String>>,
}

/// A ladder given as a mapping.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct LadderMap {
    /// The ladder's name (default: from its key).
    #[serde(default, deserialize_with = "present")]
    name: Option<String>,
    /// A `--set` key path (or a shorthand), or a list of them set together.
    #[serde(default, deserialize_with = "keys")]
    key: Option<Vec<String>>,
    /// The values, coarse to fine, each any YAML value.
    #[serde(default, deserialize_with = "values")]
    values: Option<Vec<String>>,
}

/// A quantity given as a mapping.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct QuantityMap {
    /// A diagnostics.csv column.
    #[serde(default, deserialize_with = "column")]
    column: Option<String>,
    /// The statistic (default `final`).
    #[serde(default, deserialize_with = "stat")]
    stat: Option<Stat>,
    /// The value at this time (instead of `stat`).
    #[serde(default, deserialize_with = "finite")]
    at: Option<f64>,
    /// The exact value to measure the error against.
    #[serde(default, deserialize_with = "finite")]
    exact: Option<f64>,
    /// `change` or a number > 0: adds relative errors and recommendations.
    #[serde(default, deserialize_with = "scale")]
    scale: Option<Scale>,
}

/// Reads a study file into `s` (its keys replace what `s` has).
pub(super) fn read(file: &Path, s: &mut Study) -> Result<(), String> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| format!("cannot read study file `{}`: {e}", file.display()))?;
    let root: Value =
        serde_yaml::from_str(&text).map_err(|e| format!("{}: malformed YAML: {e}", file.display()))?;
    let f = parse(root).map_err(|e| format!("{}: {e}", file.display()))?;
    if let Some(c) = f.case {
        s.case = PathBuf::from(c);
    }
    if let Some(v) = f.set {
        s.sets = v;
    }
    if let Some(v) = f.ladders {
        s.ladders = v.into_iter().map(|i| i.0).collect();
    }
    if let Some(v) = f.quantities {
        s.quantities = v.into_iter().map(|i| i.0).collect();
    }
    if let Some(r) = f.reference {
        s.reference = Reference::parse(&r);
    }
    if let Some(o) = f.out {
        s.out = Some(PathBuf::from(o));
    }
    if let Some(n) = f.ranks {
        s.ranks = n;
    }
    if let Some(m) = f.mpirun {
        s.mpirun = Some(m.split_whitespace().map(String::from).collect());
    }
    if f.timeout_s.is_some() {
        s.timeout_s = f.timeout_s;
    }
    if let Some(p) = f.petsc {
        s.petsc = p;
    }
    Ok(())
}

/// The study file from its YAML tree, or `<key path>: <message>`.
fn parse(root: Value) -> Result<StudyFile, String> {
    if !root.is_mapping() {
        return Err(format!(
            "expected a mapping with keys {}, found `{}`",
            STUDY_KEYS.join(", "),
            yaml_text(&root)
        ));
    }
    serde_path_to_error::deserialize(root).map_err(|e| {
        let path = e.path().to_string();
        let msg = e.into_inner().to_string();
        let msg = unknown_key(&msg).or_else(|| invalid_type(&msg)).unwrap_or(msg);
        // `?`: a key that is not a string (the message says which)
        let path = path.trim_end_matches('?').trim_end_matches('.');
        if path.is_empty() || path == "." {
            msg
        } else {
            format!("{path}: {msg}")
        }
    })
}

/// serde's "unknown field `x`, expected one of `a`, `b`" as
/// "unknown key `x`; did you mean `a`? allowed: a, b" (None for any other message).
fn unknown_key(msg: &str) -> Option<String> {
    let (given, tail) = msg.strip_prefix("unknown field `")?.split_once('`')?;
    let allowed: Vec<&str> = tail.split('`').skip(1).step_by(2).collect();
    let hint = case::suggest(given, &allowed).map(|h| format!(" did you mean `{h}`?")).unwrap_or_default();
    Some(format!("unknown key `{given}`;{hint} allowed: {}", allowed.join(", ")))
}

/// serde's "invalid type: integer `5`, expected a string" as
/// "expected a string, found integer `5`" (None for any other message).
fn invalid_type(msg: &str) -> Option<String> {
    let (found, expected) = msg.strip_prefix("invalid type: ")?.split_once(", expected ")?;
    let found = match found {
        "unit value" => "null",
        "map" => "a mapping",
        "sequence" => "a list",
        f => f,
    };
    let expected = if expected == "field identifier" { "a key (a string)" } else { expected };
    Some(format!("expected {expected}, found {found}"))
}

/// A YAML value as command-line text: strings as they are, others as flow YAML (JSON).
fn yaml_text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => serde_json::to_string(other).unwrap_or_default(),
    }
}

/// An optional key that, when given, must hold a value (`null` is refused, not "absent").
fn present<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    T::deserialize(d).map(Some)
}

/// Any YAML value, accepted when `ok` turns it into a `T`, else "`VALUE` is not allowed; RULE".
fn checked<'de, D: Deserializer<'de>, T>(
    d: D,
    ok: impl FnOnce(&Value) -> Option<T>,
    rule: &str,
) -> Result<Option<T>, D::Error> {
    let v = Value::deserialize(d)?;
    ok(&v).map(Some).ok_or_else(|| de::Error::custom(format!("`{}` is not allowed; {rule}", yaml_text(&v))))
}

fn ranks<'de, D: Deserializer<'de>>(d: D) -> Result<Option<u32>, D::Error> {
    let ok = |v: &Value| v.as_u64().filter(|n| (1..=1 << 20).contains(n)).map(|n| n as u32);
    checked(d, ok, "must be a whole number >= 1")
}

fn timeout<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    checked(d, |v| v.as_f64().filter(|t| t.is_finite() && *t > 0.0), "must be a number of seconds > 0")
}

fn finite<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    checked(d, |v| v.as_f64().filter(|t| t.is_finite()), "must be a finite number")
}

/// `change` or a number > 0 (given as a number or a string).
fn scale<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Scale>, D::Error> {
    let v = Value::deserialize(d)?;
    parse_scale(&yaml_text(&v)).map(Some).map_err(de::Error::custom)
}

fn stat<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Stat>, D::Error> {
    let s = String::deserialize(d)?;
    Stat::parse(&s).map(Some).ok_or_else(|| {
        let hint = case::suggest(&s, STATS).map(|h| format!("did you mean `{h}`? ")).unwrap_or_default();
        de::Error::custom(format!("`{s}` is not allowed; {hint}allowed: {} (or `at: T`)", STATS.join(", ")))
    })
}

/// A column name (checked as a quantity spec would be; only its column part is kept).
fn column<'de, D: Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    let s = String::deserialize(d)?;
    Quantity::parse(&s).map(|q| Some(q.column)).map_err(de::Error::custom)
}

/// Strings, given as one string (made a list by `one`), a list of strings, or (when `map`) a
/// mapping whose entries become `key=value`.
struct Strings {
    expecting: &'static str,
    one: fn(&str) -> Vec<String>,
    map: bool,
}

impl<'de> Visitor<'de> for Strings {
    type Value = Vec<String>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.expecting)
    }

    fn visit_str<E: de::Error>(self, s: &str) -> Result<Vec<String>, E> {
        Ok((self.one)(s))
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<String>, A::Error> {
        let mut out = Vec::new();
        while let Some(s) = seq.next_element::<String>()? {
            out.push(s);
        }
        Ok(out)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<Vec<String>, A::Error> {
        if !self.map {
            return Err(de::Error::invalid_type(de::Unexpected::Map, &self));
        }
        let mut out = Vec::new();
        while let Some((k, v)) = m.next_entry::<Value, Value>()? {
            out.push(format!("{}={}", yaml_text(&k), yaml_text(&v)));
        }
        Ok(out)
    }
}

fn strings<'de, D: Deserializer<'de>>(d: D, v: Strings) -> Result<Option<Vec<String>>, D::Error> {
    d.deserialize_any(v).map(Some)
}

fn sets<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<String>>, D::Error> {
    let one = |s: &str| vec![s.to_string()];
    strings(
        d,
        Strings {
            expecting: "a mapping {key.path: value}, a list of key=value or one key=value",
            one,
            map: true,
        },
    )
}

fn petsc<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<String>>, D::Error> {
    let one = |s: &str| s.split_whitespace().map(String::from).collect();
    strings(d, Strings { expecting: "a string or a list of strings", one, map: false })
}

fn keys<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<String>>, D::Error> {
    let one = |s: &str| vec![s.to_string()];
    strings(d, Strings { expecting: "a key path or a list of key paths", one, map: false })
}

/// A list of `T` (`null` is not an empty list).
struct List<T>(&'static str, PhantomData<T>);

impl<'de, T: Deserialize<'de>> Visitor<'de> for List<T> {
    type Value = Vec<T>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.0)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
        let mut out = Vec::new();
        while let Some(x) = seq.next_element()? {
            out.push(x);
        }
        Ok(out)
    }
}

fn list<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
    expecting: &'static str,
) -> Result<Option<Vec<T>>, D::Error> {
    d.deserialize_any(List(expecting, PhantomData)).map(Some)
}

fn ladders<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<Item<Ladder>>>, D::Error> {
    list(d, "a list of ladders ({key: KEY, values: [...]} or \"KEY=V1,V2\")")
}

fn quantities<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<Item<Quantity>>>, D::Error> {
    list(d, "a list of quantities (\"COLUMN[:STAT|@T][=EXACT][/SCALE]\" or {column: COLUMN, ...})")
}

/// A ladder's values, each any YAML value, as `--set` text.
fn values<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<String>>, D::Error> {
    let v: Option<Vec<Value>> = list(d, "a list of values, coarse to fine")?;
    Ok(v.map(|v| v.iter().map(yaml_text).collect()))
}

/// A ladder or quantity: its command-line form (a string) or a mapping.
#[derive(Debug)]
struct Item<T>(T);

/// What can be given either way.
trait Spec: Sized {
    /// The mapping form.
    type Map: DeserializeOwned;
    const EXPECTING: &'static str;
    fn parse(spec: &str) -> Result<Self, String>;
    fn from_map(m: Self::Map) -> Result<Self, String>;
}

impl<'de, T: Spec> Deserialize<'de> for Item<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(PhantomData<T>);
        impl<'de, T: Spec> Visitor<'de> for V<T> {
            type Value = T;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(T::EXPECTING)
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<T, E> {
                T::parse(s).map_err(E::custom)
            }
            fn visit_map<A: MapAccess<'de>>(self, m: A) -> Result<T, A::Error> {
                let m = T::Map::deserialize(de::value::MapAccessDeserializer::new(m))?;
                T::from_map(m).map_err(de::Error::custom)
            }
        }
        d.deserialize_any(V(PhantomData)).map(Item)
    }
}

impl Spec for Ladder {
    type Map = LadderMap;
    const EXPECTING: &'static str =
        "a ladder: \"[NAME:]KEY=V1,V2,...\" or a mapping with keys name, key, values";

    fn parse(spec: &str) -> Result<Ladder, String> {
        Ladder::parse(spec)
    }

    fn from_map(m: LadderMap) -> Result<Ladder, String> {
        let keys = m.key.ok_or("`key` is missing (a --set key path, or a list of them set together)")?;
        let values = m.values.ok_or("`values` is missing (a list, coarse to fine)")?;
        let keys: Vec<String> = if keys.len() == 1 { expand_keys(&keys[0]) } else { keys };
        let name = m.name.unwrap_or_else(|| default_name(&keys.join("+")));
        Ladder::new(name, keys, values)
    }
}

impl Spec for Quantity {
    type Map = QuantityMap;
    const EXPECTING: &'static str =
        "a quantity: \"COLUMN[:STAT|@T][=EXACT][/SCALE]\" or a mapping with keys \
         column, stat, at, exact, scale";

    fn parse(spec: &str) -> Result<Quantity, String> {
        Quantity::parse(spec)
    }

    fn from_map(m: QuantityMap) -> Result<Quantity, String> {
        let column = m.column.ok_or("`column` is missing (a diagnostics.csv column)")?;
        let stat = match (m.stat, m.at) {
            (Some(_), Some(_)) => return Err("give `stat` or `at`, not both".into()),
            (Some(s), None) => s,
            (None, Some(t)) => Stat::At(t),
            (None, None) => Stat::Final,
        };
        Ok(Quantity { column, stat, exact: m.exact, scale: m.scale })
    }
}

#[cfg(test)]
mod tests;
