//! Sweep tables: CSV at full precision (a merged table equals the unsharded one), Markdown for
//! reading, and the merge of shard tables, each with the manifest that says which shard it is.

use super::error::{Result, StudyError};
use serde::{Deserialize, Serialize};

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
    h.extend(COLUMNS.iter().map(|m| m.name.to_string()));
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
    for metric in COLUMNS.iter().map(|m| m.of) {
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

/// What a shard table is: written beside it (`sweep.shard-I-of-N.json`) so that the merge can
/// tell a missing, repeated or foreign shard from a complete set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShardManifest {
    /// This shard's number, 0..shards.
    pub shard: usize,
    /// How many shards the sweep was cut into.
    pub shards: usize,
    /// Points in the whole sweep.
    pub points: usize,
    /// The points this shard ran (index mod shards == shard).
    pub indices: Vec<usize>,
    /// The sweep's definition (scenario and its text's fingerprint, axes, Monte Carlo draws): every
    /// shard of one sweep has the same.
    pub sweep: String,
}

/// A 64-bit FNV-1a fingerprint of `bytes`, as hex: stable across machines and builds.
pub fn fingerprint(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Checks that `shards` (table name, manifest, the indices its rows carry) are one complete sweep:
/// the same sweep and shard count in every manifest, each shard exactly once, each table holding
/// exactly the points its manifest names, and together every point of the sweep.
pub fn check_shards(shards: &[(String, ShardManifest, Vec<usize>)]) -> Result<()> {
    let Some((first_name, first, _)) = shards.first() else { return Err(StudyError::shards("no shard tables".into())) };
    let mut seen: Vec<Option<&str>> = vec![None; first.shards];
    for (name, m, rows) in shards {
        if m.sweep != first.sweep || m.shards != first.shards || m.points != first.points {
            return Err(StudyError::shards(format!(
                "{name} is from another sweep than {first_name} ({} of {} shards, {} points, sweep {}; \
                 against {} of {}, {} points, sweep {})",
                m.shard, m.shards, m.points, m.sweep, first.shard, first.shards, first.points, first.sweep
            )));
        }
        if m.shard >= m.shards {
            return Err(StudyError::shards(format!("{name}: shard {} of {} is out of range", m.shard, m.shards)));
        }
        if let Some(other) = seen[m.shard] {
            return Err(StudyError::shards(format!(
                "shard {} of {} is given twice: {other} and {name}",
                m.shard, m.shards
            )));
        }
        seen[m.shard] = Some(name);
        let want: Vec<usize> = (m.shard..m.points).step_by(m.shards).collect();
        if m.indices != want {
            return Err(StudyError::shards(format!(
                "{name}: its manifest lists points {:?}, shard {} of {} has {:?}",
                m.indices, m.shard, m.shards, want
            )));
        }
        if *rows != m.indices {
            return Err(StudyError::shards(format!(
                "{name}: the table holds points {rows:?}, its manifest {:?}",
                m.indices
            )));
        }
    }
    let missing: Vec<String> =
        seen.iter().enumerate().filter(|(_, s)| s.is_none()).map(|(i, _)| i.to_string()).collect();
    if !missing.is_empty() {
        return Err(StudyError::shards(format!(
            "shard{} {} of {} missing (sweep.shard-I-of-{}.csv with its .json); the merge needs every shard",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
            first.shards,
            first.shards
        )));
    }
    Ok(())
}

/// The point indices of a table's rows, in order.
pub fn row_indices(name: &str, text: &str) -> Result<Vec<usize>> {
    text.lines()
        .enumerate()
        .skip(1)
        .filter(|(_, l)| !l.is_empty())
        .map(|(n, l)| split_csv_line(l)[0].parse().map_err(|_| StudyError::table(name, Some(n + 1), "no point index")))
        .collect()
}

/// `(rows whose error cell is not empty, rows)` of a sweep table (CSV text).
pub fn failed_rows(text: &str) -> (usize, usize) {
    let mut lines = text.lines();
    let header = lines.next().map(split_csv_line).unwrap_or_default();
    let Some(col) = header.iter().position(|h| h == "error") else { return (0, 0) };
    let rows: Vec<Vec<String>> = lines.filter(|l| !l.is_empty()).map(split_csv_line).collect();
    (rows.iter().filter(|r| r.get(col).is_some_and(|c| !c.is_empty())).count(), rows.len())
}

/// Joins shard tables (CSV text, each with its header) into one, sorted by point index; refuses
/// tables with different columns or a point that appears twice.
pub fn merge(tables: &[(String, String)]) -> Result<String> {
    let mut header: Option<String> = None;
    let mut rows: Vec<(usize, String)> = Vec::new();
    for (name, text) in tables {
        let mut lines = text.lines();
        let h = lines.next().ok_or_else(|| StudyError::table(name, None, "empty table"))?.to_string();
        match &header {
            None => header = Some(h),
            Some(prev) if *prev != h => {
                return Err(StudyError::shards(format!("{name}: its columns differ from the first table's")))
            }
            _ => {}
        }
        for (n, line) in lines.enumerate() {
            if line.is_empty() {
                continue;
            }
            let idx: usize =
                split_csv_line(line)[0].parse().map_err(|_| StudyError::table(name, Some(n + 2), "no point index"))?;
            if rows.iter().any(|(i, _)| *i == idx) {
                return Err(StudyError::shards(format!("{name}:{}: point {idx} appears in two tables", n + 2)));
            }
            rows.push((idx, line.to_string()));
        }
    }
    rows.sort_by_key(|r| r.0);
    let mut out = header.ok_or_else(|| StudyError::shards("no tables".into()))? + "\n";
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
