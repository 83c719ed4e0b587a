//! `petsc:`: PETSc options, an ordered map with normalised keys.

use super::*;
use serde::de::{self, Deserializer, MapAccess, Visitor};

/// PETSc options, in the order given. Keys are normalised to start with `-`; a flag (given as
/// null or "" in the file) has the value "". In YAML: a map `name: value`, the name with or
/// without the leading `-`, the value a string, number or boolean, or null/"" for a flag.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct PetscOptions(pub Vec<(String, String)>);

/// `ksp_type` → `-ksp_type`; `-ksp_type` stays.
pub fn normalise_petsc_key(key: &str) -> String {
    if key.starts_with('-') {
        key.to_string()
    } else {
        format!("-{key}")
    }
}

impl PetscOptions {
    /// The value of option `key` (with or without leading `-`), if set ("" for a flag).
    pub fn get(&self, key: &str) -> Option<&str> {
        let key = normalise_petsc_key(key);
        self.0.iter().find(|(k, _)| *k == key).map(|(_, v)| v.as_str())
    }

    /// Sets option `key` (with or without leading `-`), replacing an earlier value in place.
    pub fn set(&mut self, key: &str, value: &str) {
        let key = normalise_petsc_key(key);
        match self.0.iter_mut().find(|(k, _)| *k == key) {
            Some(slot) => slot.1 = value.to_string(),
            None => self.0.push((key, value.to_string())),
        }
    }

    /// Whether no option is set.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Command-line style arguments: `["-ksp_type", "preonly", "-snes_monitor", ...]`
    /// (a flag contributes only its name).
    pub fn args(&self) -> Vec<String> {
        let mut out = Vec::with_capacity(2 * self.0.len());
        for (k, v) in &self.0 {
            out.push(k.clone());
            if !v.is_empty() {
                out.push(v.clone());
            }
        }
        out
    }

    /// Checks the option names: non-empty, no whitespace, a single leading `-`, no duplicates.
    pub fn validate(&self, key: &str) -> Result<(), CaseError> {
        for (i, (k, v)) in self.0.iter().enumerate() {
            let body = k.strip_prefix('-').unwrap_or(k);
            if body.is_empty()
                || body.starts_with('-')
                || k.chars().any(|c| c.is_whitespace() || c.is_control())
            {
                return Err(CaseError::new(
                    format!("{key}.{k}"),
                    format!(
                        "option name {k:?} is not allowed; must be a non-empty PETSc option \
                         name without whitespace (e.g. `ksp_type` or `-ksp_type`)"
                    ),
                ));
            }
            if v.chars().any(|c| c.is_control()) {
                return Err(CaseError::new(
                    format!("{key}.{k}"),
                    format!("value {v:?} is not allowed; must not contain control characters"),
                ));
            }
            if self.0[..i].iter().any(|(e, _)| e == k) {
                return Err(CaseError::new(
                    format!("{key}.{k}"),
                    "option is given twice; give each option once",
                ));
            }
        }
        Ok(())
    }
}

impl Serialize for PetscOptions {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            if v.is_empty() {
                map.serialize_entry(k, &Option::<&str>::None)?;
            } else {
                map.serialize_entry(k, v)?;
            }
        }
        map.end()
    }
}

/// One PETSc option value: string, number or boolean as text, null → "".
struct PetscValue(String);

impl<'de> Deserialize<'de> for PetscValue {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PetscValue;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a string, number or boolean, or null/\"\" for a flag")
            }
            fn visit_bool<E: de::Error>(self, v: bool) -> Result<PetscValue, E> {
                Ok(PetscValue(v.to_string()))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<PetscValue, E> {
                Ok(PetscValue(v.to_string()))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<PetscValue, E> {
                Ok(PetscValue(v.to_string()))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<PetscValue, E> {
                if v.is_finite() {
                    // Debug is the shortest representation that reads back exactly (1e-8, 0.5).
                    Ok(PetscValue(format!("{v:?}")))
                } else {
                    Err(E::custom(format!("{} is not allowed; numbers must be finite", fmt_num(v))))
                }
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<PetscValue, E> {
                Ok(PetscValue(v.to_string()))
            }
            fn visit_string<E: de::Error>(self, v: String) -> Result<PetscValue, E> {
                Ok(PetscValue(v))
            }
            fn visit_unit<E: de::Error>(self) -> Result<PetscValue, E> {
                Ok(PetscValue(String::new()))
            }
            fn visit_none<E: de::Error>(self) -> Result<PetscValue, E> {
                Ok(PetscValue(String::new()))
            }
        }
        deserializer.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for PetscOptions {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = PetscOptions;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a map of PETSc options (name: value)")
            }
            fn visit_unit<E: de::Error>(self) -> Result<PetscOptions, E> {
                Ok(PetscOptions::default())
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<PetscOptions, A::Error> {
                let mut out: Vec<(String, String)> = Vec::new();
                while let Some(key) = map.next_key::<String>()? {
                    let PetscValue(value) = map.next_value()?;
                    let key = normalise_petsc_key(&key);
                    if out.iter().any(|(k, _)| *k == key) {
                        return Err(de::Error::custom(format!(
                            "option `{key}` is given twice (with and without the leading '-'); \
                             give each option once"
                        )));
                    }
                    out.push((key, value));
                }
                Ok(PetscOptions(out))
            }
        }
        deserializer.deserialize_map(V)
    }
}
