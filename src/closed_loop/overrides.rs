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

fn literal(v: &str) -> toml::Value {
    // A TOML literal if it is one (number, bool, quoted string, inline table), else a bare string.
    match toml::from_str::<toml::Table>(&format!("x = {v}")) {
        Ok(mut t) => t.remove("x").unwrap_or_else(|| toml::Value::String(v.into())),
        Err(_) => toml::Value::String(v.to_string()),
    }
}

/// The base scenario text with the overrides applied (tables created as needed).
pub fn apply(base: &str, overrides: &[(String, String)]) -> Result<String> {
    let mut doc: toml::Table = toml::from_str(base).context("the base scenario is not valid TOML")?;
    for (key, value) in overrides {
        let parts: Vec<&str> = key.split('.').collect();
        let mut table = &mut doc;
        for p in &parts[..parts.len() - 1] {
            let entry = table.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = match entry {
                toml::Value::Table(t) => t,
                _ => bail!("--set {key}: `{p}` is not a table in the scenario"),
            };
        }
        let last = parts[parts.len() - 1];
        table.insert(last.to_string(), literal(value));
        // A model given by URDF cannot take an element count: say so plainly.
        if key == "model.elements" && doc.get("model").and_then(|m| m.get("urdf")).is_some() {
            bail!("--elements needs a scenario whose [model] is `beam = {{...}}`, not a URDF file");
        }
    }
    Ok(toml::to_string(&doc)?)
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
}
