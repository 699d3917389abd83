//! Every reference to a document or a section, in the code and in the docs, resolves inside the
//! repository: `docs/physics.md#the-lumped-chain` names a heading that exists, every relative
//! Markdown link names a file that exists (and its anchor, if any, a heading in it).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

mod common;

/// GitHub's heading anchor: lower case, punctuation other than `-` and `_` dropped, spaces to `-`.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a Markdown file's headings (outside code fences).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if !fenced && line.starts_with('#') {
            out.insert(slug(line.trim_start_matches('#')));
        }
    }
    out
}

/// Text files of the repository that may refer to documents (no build output, no data).
fn text_files(root: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if p.is_dir() {
                if !name.starts_with('.') && !["target", "node_modules", "__pycache__"].contains(&name.as_str()) {
                    walk(&p, out);
                }
            } else if ["rs", "md", "toml", "py", "sh", "sbatch", "js", "yml"]
                .iter()
                .any(|x| name.ends_with(&format!(".{x}")))
            {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(root, &mut out);
    out.push(root.join(".ci/run"));
    out
}

/// How a text refers to a document.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// `docs/physics.md#the-lumped-chain` in prose or code: from the referring file's folder or
    /// from the root.
    Named,
    /// A Markdown link `[text](target)`: from the referring file's folder, as GitHub reads it.
    Link,
}

/// What a file is, for what it can link.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Text {
    /// Markdown: names documents and links them.
    Markdown,
    /// Code and the rest: names documents only.
    Other,
}

/// Every `NAME.md#anchor` a text names, and every `](target)` link of a Markdown file:
/// `(kind, target, anchor)`.
fn references(text: &str, kind: Text) -> Vec<(Kind, String, Option<String>)> {
    let mut out = Vec::new();
    for (i, _) in text.match_indices(".md#") {
        let start = text[..i].rfind(|c: char| !(c.is_alphanumeric() || "/_.-".contains(c))).map_or(0, |j| j + 1);
        let end = text[i + 4..]
            .find(|c: char| !(c.is_alphanumeric() || c == '-' || c == '_'))
            .map_or(text.len(), |j| i + 4 + j);
        out.push((Kind::Named, text[start..i + 3].to_string(), Some(text[i + 4..end].to_string())));
    }
    if kind == Text::Markdown {
        let mut fenced = false;
        for line in text.lines() {
            if line.trim_start().starts_with("```") {
                fenced = !fenced;
            }
            if fenced {
                continue;
            }
            for (i, _) in line.match_indices("](") {
                let rest = &line[i + 2..];
                let Some(close) = rest.find(')') else { continue };
                let target = &rest[..close];
                if target.contains("://") || target.starts_with("mailto:") {
                    continue;
                }
                let (file, anchor) = match target.split_once('#') {
                    Some((f, a)) => (f.to_string(), Some(a.to_string())),
                    None => (target.to_string(), None),
                };
                out.push((Kind::Link, file, anchor));
            }
        }
    }
    out
}

/// The problems of every reference under `root`, as messages.
fn broken(root: &Path) -> Vec<String> {
    let mut headings: BTreeMap<PathBuf, BTreeSet<String>> = BTreeMap::new();
    let mut problems = Vec::new();
    for file in text_files(root) {
        let Ok(text) = std::fs::read_to_string(&file) else { continue };
        let rel = file.strip_prefix(root).unwrap().display().to_string();
        if rel == "tests/docs.rs" {
            continue; // the checker's own examples
        }
        if text.contains("physics.md section") {
            problems.push(format!("{rel}: names a numbered section of physics.md; name its anchor instead"));
        }
        let text_kind = if rel.ends_with(".md") { Text::Markdown } else { Text::Other };
        for (kind, target, anchor) in references(&text, text_kind) {
            // Same-file anchors (`#x`), files relative to the referring one, or (named) to the root.
            let path = if target.is_empty() {
                file.clone()
            } else {
                let beside = file.parent().unwrap().join(&target);
                if beside.exists() || kind == Kind::Link {
                    beside
                } else {
                    root.join(&target)
                }
            };
            if !path.exists() {
                problems.push(format!("{rel}: `{target}` does not exist"));
                continue;
            }
            if let Some(a) = anchor {
                let known = headings
                    .entry(path.clone())
                    .or_insert_with(|| anchors(&std::fs::read_to_string(&path).unwrap_or_default()));
                if !known.contains(&a) {
                    problems.push(format!("{rel}: `{target}#{a}` names no heading of {}", path.display()));
                }
            }
        }
    }
    problems
}

#[test]
fn every_reference_to_a_document_or_a_section_resolves() {
    let problems = broken(&common::root());
    assert!(problems.is_empty(), "{problems:#?}");
}

#[test]
fn the_checker_sees_a_broken_reference() {
    assert_eq!(slug("The Euler-Bernoulli beam on a hub"), "the-euler-bernoulli-beam-on-a-hub");
    assert_eq!(slug(" Sensor samples inside a step"), "sensor-samples-inside-a-step");
    let (_guard, dir) = common::scratch("docs-check");
    std::fs::create_dir_all(dir.join("docs")).unwrap();
    std::fs::write(dir.join("docs/a.md"), "# Only heading\n\nSee [b](b.md) and [here](#only-heading).\n").unwrap();
    std::fs::write(dir.join("code.rs"), "// docs/a.md#only-heading, docs/a.md#missing, physics.md section 3\n")
        .unwrap();
    std::fs::create_dir_all(dir.join(".ci")).unwrap();
    std::fs::write(dir.join(".ci/run"), "").unwrap();
    let p = broken(&dir);
    assert_eq!(p.len(), 3, "{p:#?}");
    assert!(p.iter().any(|m| m.contains("`b.md` does not exist")));
    assert!(p.iter().any(|m| m.contains("#missing")));
    assert!(p.iter().any(|m| m.contains("numbered section")));
}

/// The schema the shipped scenarios point editors at (`#:schema ./scenario.schema.json`) is the one
/// `flexlink schema` derives from the types that read them (re-make it with
/// `flexlink schema --out scenarios/scenario.schema.json --force`), and every shipped scenario
/// names it on its first line.
#[test]
fn the_committed_scenario_schema_is_current() {
    let root = common::root();
    let committed = std::fs::read_to_string(root.join("scenarios/scenario.schema.json")).unwrap();
    assert!(committed == flexlink::closed_loop::scenario::json_schema(), "scenarios/scenario.schema.json is stale");
    for e in std::fs::read_dir(root.join("scenarios")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let text = std::fs::read_to_string(&p).unwrap();
            assert!(text.starts_with("#:schema ./scenario.schema.json\n"), "{}: no #:schema line", p.display());
        }
    }
}
