//! Sweep tables: CSV at full precision (a merged table equals the unsharded one), Markdown for
//! reading, and the merge of shard tables.

use anyhow::{bail, Context, Result};

use super::sweep::Row;
use crate::closed_loop::metrics::COLUMNS;

/// A number for a Markdown table: four decimals, or four significant digits when it is small
/// (modal energies in J).
pub(crate) fn short(v: f64) -> String {
    if v != 0.0 && v.abs() < 0.01 {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

fn header(axes: &[String]) -> Vec<String> {
    let mut h = vec!["index".to_string()];
    h.extend(axes.iter().cloned());
    h.push("elements".into());
    h.extend(COLUMNS.iter().map(|(name, _)| name.to_string()));
    h.extend(["f1_hz", "f2_hz", "f3_hz", "beam_f1_hz", "beam_f2_hz", "beam_f3_hz", "error"].map(String::from));
    h
}

fn keys(rows: &[Row]) -> Vec<String> {
    rows.first().map(|r| r.overrides.iter().map(|(k, _)| k.clone()).collect()).unwrap_or_default()
}

fn cells(r: &Row) -> Vec<String> {
    let mut c = vec![r.index.to_string()];
    c.extend(r.overrides.iter().map(|(_, v)| v.clone()));
    c.push(r.elements.map_or(String::new(), |n| n.to_string()));
    for (_, metric) in COLUMNS {
        c.push(r.summary.as_ref().map_or(String::new(), |s| format!("{}", metric(s))));
    }
    for list in [&r.modes_hz, &r.beam_hz] {
        for i in 0..3 {
            c.push(list.get(i).map_or(String::new(), |v| format!("{v}")));
        }
    }
    c.push(r.error.clone().unwrap_or_default());
    c
}

fn csv_escape(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The table as CSV (full precision: a merged table equals the unsharded one).
pub fn to_csv(rows: &[Row]) -> String {
    let mut out = header(&keys(rows)).join(",") + "\n";
    for r in rows {
        out += &(cells(r).iter().map(|c| csv_escape(c)).collect::<Vec<_>>().join(",") + "\n");
    }
    out
}

/// The table as Markdown (4 significant digits).
pub fn to_markdown(rows: &[Row]) -> String {
    let h = header(&keys(rows));
    let mut out = format!("| {} |\n|{}|\n", h.join(" | "), vec!["---"; h.len()].join("|"));
    for r in rows {
        let c: Vec<String> = cells(r)
            .into_iter()
            .map(|c| match c.parse::<f64>() {
                Ok(v) if c.contains('.') || c.contains('e') => short(v),
                _ => c.replace('|', "\\|"),
            })
            .collect();
        out += &format!("| {} |\n", c.join(" | "));
    }
    out
}

fn split_csv_line(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(ch) = chars.next() {
        match (ch, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Joins shard tables (CSV text, each with its header) into one, sorted by point index; refuses
/// tables with different columns or a point that appears twice.
pub fn merge(tables: &[(String, String)]) -> Result<String> {
    let mut header: Option<String> = None;
    let mut rows: Vec<(usize, String)> = Vec::new();
    for (name, text) in tables {
        let mut lines = text.lines();
        let h = lines.next().with_context(|| format!("{name}: empty table"))?.to_string();
        match &header {
            None => header = Some(h),
            Some(prev) if *prev != h => bail!("{name}: its columns differ from the first table's"),
            _ => {}
        }
        for (n, line) in lines.enumerate() {
            if line.is_empty() {
                continue;
            }
            let idx: usize =
                split_csv_line(line)[0].parse().with_context(|| format!("{name}:{}: no point index", n + 2))?;
            if rows.iter().any(|(i, _)| *i == idx) {
                bail!("{name}:{}: point {idx} appears in two tables", n + 2);
            }
            rows.push((idx, line.to_string()));
        }
    }
    rows.sort_by_key(|r| r.0);
    let mut out = header.context("no tables")? + "\n";
    for (_, l) in rows {
        out += &l;
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_through_the_splitter() {
        assert_eq!(split_csv_line("1,\"a,b\",\"say \"\"x\"\"\",3"), vec!["1", "a,b", "say \"x\"", "3"]);
    }
}
