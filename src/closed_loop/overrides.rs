//! The one place that applies `key=value` overrides to scenario text (`run --set`, sweeps, Monte
//! Carlo, calibration): an [`Override`] is a dotted key and a typed TOML value; it goes into the TOML
//! document, and the result is loaded and checked like any scenario file.

/// The scenario key of the element count: a model given by URDF has its own, so an override of
/// it is refused there; sweeps take it as their outermost axis.
pub const ELEMENTS_KEY: &str = "model.elements";

/// The value at a dotted key of a TOML document.
pub fn value_at<'a>(doc: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = doc;
    for p in &parts[..parts.len() - 1] {
        table = table.get(*p)?.as_table()?;
    }
    table.get(parts[parts.len() - 1])
}

/// The number at a dotted key of a TOML document.
pub fn number_at(doc: &toml::Table, key: &str) -> Option<f64> {
    match value_at(doc, key)? {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Why an override was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum OverrideError {
    /// Not `KEY=VALUE`.
    #[error("{0:?}: expected KEY=VALUE")]
    Syntax(String),
    /// The key is empty or has an empty part.
    #[error("{0:?}: the key must be a dotted scenario key such as controller.varphi")]
    Key(String),
    /// A part of the key's path is a value in the scenario, not a table.
    #[error("{key}: `{part}` is not a table in the scenario")]
    NotATable {
        /// The override's key.
        key: String,
        /// The part that is not a table.
        part: String,
    },
    /// An element count asked of a scenario whose model is a URDF file.
    #[error(
        "`model.elements` needs a scenario whose [model] is `beam = {{...}}`, not a URDF file (its chain is its own)"
    )]
    ElementsOfUrdf,
    /// The base is not TOML.
    #[error("the base scenario is not valid TOML: {0}")]
    Base(String),
}

/// One `key = value` override of a scenario: a dotted key and a TOML value.
#[derive(Clone, Debug)]
pub struct Override {
    /// Dotted key, e.g. `controller.varphi`.
    pub key: String,
    /// The value.
    pub value: toml_edit::Value,
}

impl PartialEq for Override {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key && self.value_text() == other.value_text()
    }
}

impl Override {
    /// `key` set to the TOML literal `v` (a number, bool, quoted string, inline table), or to the
    /// bare string `v` if it is none.
    pub fn literal(key: &str, v: &str) -> Result<Self, OverrideError> {
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
            return Err(OverrideError::Key(key.to_string()));
        }
        Ok(Self { key: key.to_string(), value: literal(v.trim()) })
    }

    /// `key` set to the number `v`, written as its shortest literal that reads back to the same
    /// number (`3.2e-5`, `0.1`).
    pub fn number(key: &str, v: f64) -> Self {
        Self { key: key.to_string(), value: literal(&format!("{v:?}")) }
    }

    /// Parses `KEY=VALUE`.
    pub fn parse(s: &str) -> Result<Self, OverrideError> {
        let (k, v) = s.split_once('=').ok_or_else(|| OverrideError::Syntax(s.to_string()))?;
        Self::literal(k, v)
    }

    /// The value as a TOML literal.
    pub fn value_text(&self) -> String {
        let mut v = self.value.clone();
        v.decor_mut().clear();
        v.to_string()
    }

    /// The value as a table shows it: a string bare (`intelligent`, as on the command line), any
    /// other value as its TOML literal.
    pub fn value_display(&self) -> String {
        match self.value.as_str() {
            Some(s) => s.to_string(),
            None => self.value_text(),
        }
    }
}

fn literal(v: &str) -> toml_edit::Value {
    // A TOML literal if it is one (number, bool, quoted string, inline table), else a bare string.
    let parsed = format!("x = {v}").parse::<toml_edit::DocumentMut>();
    match parsed.ok().and_then(|d| d.get("x").and_then(|x| x.as_value().cloned())) {
        Some(mut x) => {
            x.decor_mut().clear();
            x
        }
        None => toml_edit::Value::from(v),
    }
}

/// The base scenario text with the overrides applied, everything else as written: comments,
/// order, inline tables. A missing table is created (as a `[section]`); a value that replaces
/// another keeps the spacing around it and its trailing comment.
pub fn apply(base: &str, overrides: &[Override]) -> Result<String, OverrideError> {
    let mut doc: toml_edit::DocumentMut = base.parse().map_err(|e| OverrideError::Base(format!("{e}")))?;
    for o in overrides {
        set(&mut doc, o)?;
    }
    Ok(doc.to_string())
}

/// Sets one override in a document.
fn set(doc: &mut toml_edit::DocumentMut, o: &Override) -> Result<(), OverrideError> {
    use toml_edit::{Item, Table, Value};
    let key = &o.key;
    let parts: Vec<&str> = key.split('.').collect();
    let Some((last, path)) = parts.split_last() else { return Err(OverrideError::Key(key.clone())) };
    let not_a_table = |p: &str| OverrideError::NotATable { key: key.clone(), part: p.to_string() };
    let mut item: &mut Item = doc.as_item_mut();
    for p in path {
        match item {
            Item::Table(t) if !t.contains_key(p) => {
                let mut new = Table::new();
                new.set_implicit(true);
                t.insert(p, Item::Table(new));
            }
            Item::Value(Value::InlineTable(t)) if !t.contains_key(p) => {
                t.insert(*p, Value::InlineTable(Default::default()));
            }
            _ => {}
        }
        item = match item.get_mut(*p) {
            Some(next) if next.is_table_like() => next,
            _ => return Err(not_a_table(p)),
        };
    }
    let mut new = o.value.clone();
    new.decor_mut().clear();
    match item {
        // Replacing in place keeps the key, and the comment above it.
        Item::Table(t) => match t.get_mut(last) {
            Some(slot) => {
                if let Some(old) = slot.as_value() {
                    *new.decor_mut() = old.decor().clone();
                }
                *slot = Item::Value(new);
            }
            None => {
                t.insert(last, Item::Value(new));
            }
        },
        Item::Value(Value::InlineTable(t)) => match t.get_mut(last) {
            Some(slot) => {
                *new.decor_mut() = slot.decor().clone();
                *slot = new;
            }
            None => {
                new.decor_mut().set_prefix(" ");
                t.insert(*last, new);
            }
        },
        _ => return Err(not_a_table(path.last().copied().unwrap_or(""))),
    }
    // A model given by URDF cannot take an element count: say so plainly.
    if key == ELEMENTS_KEY && doc.get("model").and_then(|m| m.get("urdf")).is_some() {
        return Err(OverrideError::ElementsOfUrdf);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_keep_types_and_create_tables() {
        let t = apply(
            "seed = 1\n[controller]\nkind = \"pid\"\n",
            &[
                Override::parse("controller.kp=3.5").unwrap(),
                Override::parse("sensors.accel.range_g=4").unwrap(),
                Override::parse("model.layout=naive").unwrap(),
            ],
        )
        .unwrap();
        let v: toml::Table = toml::from_str(&t).unwrap();
        assert_eq!(v["controller"]["kp"].as_float(), Some(3.5));
        assert_eq!(v["sensors"]["accel"]["range_g"].as_integer(), Some(4));
        assert_eq!(v["model"]["layout"].as_str(), Some("naive"));
    }

    #[test]
    fn overrides_keep_the_users_file_as_written() {
        // Comments, order and inline tables stay; only the values change (a replaced value keeps
        // its trailing comment), and a key new to an inline table goes into it.
        let base = "# my rig\nseed = 1 # lucky\n\n[actuator]\n# the drive\ndrive = { kind = \"linear\", gain_nm_per_u = 9.0, damping_nms_per_rad = 3.5, lag_secs = 5e-4 }\ndead_band_u = 0.43 # measured\n";
        let t = apply(
            base,
            &[
                Override::number("actuator.drive.gain_nm_per_u", 9.25),
                Override::parse("actuator.dead_band_u = 0.4").unwrap(),
                Override::parse("seed=2").unwrap(),
            ],
        )
        .unwrap();
        assert_eq!(
            t,
            "# my rig\nseed = 2 # lucky\n\n[actuator]\n# the drive\ndrive = { kind = \"linear\", gain_nm_per_u = 9.25, damping_nms_per_rad = 3.5, lag_secs = 5e-4 }\ndead_band_u = 0.4 # measured\n"
        );
        assert_eq!(
            apply(base, &[Override::parse("seed.x=1").unwrap()]),
            Err(OverrideError::NotATable { key: "seed.x".into(), part: "seed".into() })
        );
    }
}
