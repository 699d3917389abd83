//! The one place that applies `key=value` overrides to scenario text (sweeps, Monte Carlo,
//! calibration): the override goes into the TOML document, and the result is loaded and checked like
//! any scenario file.

use anyhow::{bail, Context, Result};

/// The number at a dotted key of a TOML document.
pub fn number_at(doc: &toml::Table, key: &str) -> Option<f64> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = doc;
    for p in &parts[..parts.len() - 1] {
        table = table.get(*p)?.as_table()?;
    }
    match table.get(parts[parts.len() - 1])? {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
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
pub fn apply(base: &str, overrides: &[(String, String)]) -> Result<String> {
    use toml_edit::{Item, Table, Value};
    let mut doc: toml_edit::DocumentMut = base.parse().context("the base scenario is not valid TOML")?;
    for (key, value) in overrides {
        let parts: Vec<&str> = key.split('.').collect();
        let Some((last, path)) = parts.split_last() else { bail!("--set {key:?}: empty key") };
        let not_a_table = |p: &str| anyhow::anyhow!("--set {key}: `{p}` is not a table in the scenario");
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
        let mut new = literal(value);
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
        if key == "model.elements" && doc.get("model").and_then(|m| m.get("urdf")).is_some() {
            bail!("--elements needs a scenario whose [model] is `beam = {{...}}`, not a URDF file");
        }
    }
    Ok(doc.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_keep_types_and_create_tables() {
        let t = apply(
            "seed = 1\n[controller]\nkind = \"pid\"\n",
            &[
                ("controller.kp".into(), "3.5".into()),
                ("sensors.accel.range_g".into(), "4".into()),
                ("model.layout".into(), "naive".into()),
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
                ("actuator.drive.gain_nm_per_u".into(), "9.25".into()),
                ("actuator.dead_band_u".into(), "0.4".into()),
                ("seed".into(), "2".into()),
            ],
        )
        .unwrap();
        assert_eq!(
            t,
            "# my rig\nseed = 2 # lucky\n\n[actuator]\n# the drive\ndrive = { kind = \"linear\", gain_nm_per_u = 9.25, damping_nms_per_rad = 3.5, lag_secs = 5e-4 }\ndead_band_u = 0.4 # measured\n"
        );
        assert!(apply(base, &[("seed.x".into(), "1".into())])
            .unwrap_err()
            .to_string()
            .contains("`seed` is not a table"));
    }
}
