//! The layout is the loop: each folder of `src/` imports only from the folders before it, no two
//! first-level modules import each other, and no files do, inside a folder too. Read from the source
//! itself, so a sideways or circular import fails here rather than in a newcomer's head. (`src/cli/`
//! is the binary's; it names the library as `flexlink::`.)

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The folders in import order: each may use those before it, never those after.
const LAYERS: [&str; 7] = ["spectral", "plant", "closed_loop", "io", "studies", "fmu", "cli"];

fn layer(folder: &str) -> Option<usize> {
    LAYERS.iter().position(|l| *l == folder)
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// A source file's module path: `src/plant/model.rs` is `[plant, model]`, `src/plant/mod.rs` is
/// `[plant]`, `src/plant/modal/form.rs` is `[plant, modal, form]`, `src/spectral.rs` is
/// `[spectral]`; `lib.rs` and `main.rs` have none.
fn module_path(src: &Path, file: &Path) -> Option<Vec<String>> {
    let mut rel: Vec<String> =
        file.strip_prefix(src).ok()?.iter().map(|c| c.to_string_lossy().trim_end_matches(".rs").to_string()).collect();
    if rel.len() == 1 && (rel[0] == "lib" || rel[0] == "main") {
        return None;
    }
    if rel.last().is_some_and(|m| m == "mod") {
        rel.pop();
    }
    Some(rel)
}

/// The unit the rules speak of, `(folder, module)`: a folder's first-level module with everything
/// nested in it (`plant/modal/form.rs` belongs to `("plant", "modal")`), `module` empty for a
/// folder's own `mod.rs` or a top-level file.
fn unit(path: &[String]) -> (String, String) {
    (path.first().cloned().unwrap_or_default(), path.get(1).cloned().unwrap_or_default())
}

/// The code of a file without comments and without its unit-test module (tests may build what
/// they need from anywhere in their own folder).
fn code(text: &str) -> String {
    let body = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    body.lines().map(|l| l.find("//").map_or(l, |i| &l[..i])).collect::<Vec<_>>().join("\n")
}

/// Every path the code names through `crate::a::b`, `flexlink::a::b` (the binary's modules name the
/// library so) or `super::b` (any number of `super::`), as module paths from the crate root: `own`
/// is the file's own module path. A path may run on into an item (`[plant, model, LinkModel]`).
fn paths(code: &str, own: &[String]) -> BTreeSet<Vec<String>> {
    let mut out = BTreeSet::new();
    let idents = |s: &str| -> Vec<String> {
        s.split("::")
            .map(|p| p.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect::<String>())
            .take_while(|p| !p.is_empty())
            .collect()
    };
    for root in ["crate::", "flexlink::"] {
        for (i, _) in code.match_indices(root) {
            // `$crate::` and `flexlink_controller::` are not this crate's paths.
            let before = code[..i].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
                continue;
            }
            let path = idents(&code[i + root.len()..]);
            if !path.is_empty() {
                out.insert(path);
            }
        }
    }
    for (i, _) in code.match_indices("super::") {
        if code[..i].ends_with("::") {
            continue;
        }
        let mut rest = &code[i..];
        let mut base = own.to_vec();
        while let Some(r) = rest.strip_prefix("super::") {
            base.pop();
            rest = r;
        }
        base.extend(idents(rest));
        if !base.is_empty() {
            out.insert(base);
        }
    }
    out
}

/// Every module the code names, as units (see [`unit`]).
fn references(code: &str, own: &[String]) -> BTreeSet<(String, String)> {
    paths(code, own).iter().map(|p| unit(p)).collect()
}

/// Every source file as `(module path, code)`.
fn files() -> Vec<(Vec<String>, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.iter().filter_map(|f| module_path(&src, f).map(|m| (m, code(&std::fs::read_to_string(f).unwrap())))).collect()
}

/// A unit's files: each one's module path and code.
type UnitFiles = Vec<(Vec<String>, String)>;

/// The code of every unit, its nested files together.
fn sources() -> BTreeMap<(String, String), UnitFiles> {
    let mut out: BTreeMap<(String, String), UnitFiles> = BTreeMap::new();
    for (path, code) in files() {
        out.entry(unit(&path)).or_default().push((path, code));
    }
    out
}

/// The units a unit's files name.
fn unit_references(files: &[(Vec<String>, String)]) -> BTreeSet<(String, String)> {
    files.iter().flat_map(|(path, code)| references(code, path)).collect()
}

#[test]
fn every_folder_imports_only_from_the_folders_before_it() {
    let mut wrong = Vec::new();
    for ((folder, module), files) in sources() {
        let own = layer(&folder).unwrap_or_else(|| panic!("src/{folder} is not in LAYERS: place it in the loop"));
        for (to, _) in unit_references(&files) {
            let Some(l) = layer(&to) else { continue };
            if l > own {
                wrong.push(format!("{folder}/{module} imports {to}, which comes after it"));
            }
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}

#[test]
fn no_two_modules_import_each_other() {
    // Module-level import graph over the whole crate; a cycle of any length is refused.
    let srcs = sources();
    let mut edges: BTreeMap<(String, String), BTreeSet<(String, String)>> = BTreeMap::new();
    for ((folder, module), files) in &srcs {
        let me = (folder.clone(), module.clone());
        for (f, m) in unit_references(files) {
            let to = (f, m);
            // Naming a folder's re-export (`crate::plant::Plant`) is an edge to its mod.rs.
            let to = if srcs.contains_key(&to) { to } else { (to.0, String::new()) };
            if to != me && srcs.contains_key(&to) && !(to.0 == me.0 && to.1.is_empty()) {
                edges.entry(me.clone()).or_default().insert(to);
            }
        }
    }
    if let Some(cycle) = find_cycle(&edges) {
        let names: Vec<String> = cycle.iter().map(|(f, m)| format!("{f}/{m}")).collect();
        panic!("import cycle: {}", names.join(" -> "));
    }
}

/// A cycle of the directed graph `edges`, if it has one (depth-first search for a back edge).
fn find_cycle<N: Ord + Clone>(edges: &BTreeMap<N, BTreeSet<N>>) -> Option<Vec<N>> {
    fn visit<N: Ord + Clone>(
        n: &N,
        edges: &BTreeMap<N, BTreeSet<N>>,
        state: &mut BTreeMap<N, u8>,
        stack: &mut Vec<N>,
    ) -> Option<Vec<N>> {
        match state.get(n) {
            Some(2) => return None,
            Some(1) => {
                let i = stack.iter().position(|s| s == n).unwrap_or(0);
                return Some(stack[i..].to_vec());
            }
            _ => {}
        }
        state.insert(n.clone(), 1);
        stack.push(n.clone());
        for m in edges.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, edges, state, stack) {
                return Some(c);
            }
        }
        stack.pop();
        state.insert(n.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    edges.keys().find_map(|n| visit(n, edges, &mut state, &mut Vec::new()))
}

/// The file-level import graph: an edge from each file to every file whose module it names (a path
/// into an item resolves to the file that holds the item's module). A file naming its own folder's
/// `mod.rs` (or an ancestor's) is no edge: a folder's `mod.rs` is its facade, declaring and
/// re-exporting the files below it.
fn file_edges(files: &[(Vec<String>, String)]) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let known: BTreeSet<&Vec<String>> = files.iter().map(|(p, _)| p).collect();
    let mut edges: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for (me, code) in files {
        for path in paths(code, me) {
            // The longest prefix of the path that is a file's module.
            let Some(to) = (1..=path.len()).rev().map(|k| path[..k].to_vec()).find(|p| known.contains(p)) else {
                continue;
            };
            if to != *me && !me.starts_with(&to) {
                edges.entry(me.clone()).or_default().insert(to);
            }
        }
    }
    edges
}

#[test]
fn no_two_files_import_each_other() {
    // The same rule file by file, inside folders too: `plant/modal/form.rs` and
    // `plant/modal/numerics.rs` may not name each other, whatever their folder's order allows.
    if let Some(cycle) = find_cycle(&file_edges(&files())) {
        let names: Vec<String> = cycle.iter().map(|p| p.join("/")).collect();
        panic!("file import cycle: {}", names.join(" -> "));
    }
}

#[test]
fn the_file_check_catches_a_planted_circle() {
    // Two files of one folder naming each other through an error type: the folder-level rules see
    // one unit and pass it; the file-level check must not.
    let own = |p: &str| p.split('/').map(String::from).collect::<Vec<_>>();
    let planted = vec![
        (own("plant/modal/form"), "use super::numerics::eigen;".to_string()),
        (own("plant/modal/numerics"), "use super::form::ModalError;".to_string()),
        (own("plant/modal"), "pub mod form;\npub mod numerics;\npub use form::ModalError;".to_string()),
    ];
    let cycle = find_cycle(&file_edges(&planted)).expect("the planted circle is found");
    assert_eq!(cycle.len(), 2, "{cycle:?}");
    // The same two files with the error moved to the second: no cycle.
    let mended = vec![
        (own("plant/modal/form"), "use super::numerics::{eigen, ModalError};".to_string()),
        (own("plant/modal/numerics"), "pub enum ModalError {}".to_string()),
    ];
    assert!(find_cycle(&file_edges(&mended)).is_none());
    // And the tree as it stands has the planted files' counterparts without it.
    let real = files();
    assert!(real.iter().any(|(p, _)| *p == own("plant/modal/numerics")));
}

#[test]
fn the_readme_architecture_names_every_folder() {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    for folder in LAYERS.iter().filter(|l| **l != "spectral") {
        assert!(readme.contains(&format!("`src/{folder}/`")), "README's architecture does not name src/{folder}/");
    }
    assert!(readme.contains("`src/spectral.rs`"));
}

#[test]
fn the_checker_sees_a_sideways_import() {
    // The checks above must be able to fail: a plant module naming the run loop is caught.
    let own = |p: &str| p.split('/').map(String::from).collect::<Vec<_>>();
    let refs = references("use crate::closed_loop::run::run;\nuse super::model::LinkModel;", &own("plant/backend"));
    assert!(refs.contains(&("closed_loop".into(), "run".into())));
    assert!(refs.contains(&("plant".into(), "model".into())));
    // From a nested file, `super::` stays in its module and `super::super::` climbs out of it.
    let nested =
        references("use super::numerics::C64;\nuse super::super::lumped::LumpedModel;", &own("plant/modal/form"));
    assert!(nested.contains(&("plant".into(), "modal".into())));
    assert!(nested.contains(&("plant".into(), "lumped".into())));
    assert!(code("a // crate::io\n#[cfg(test)]\nmod tests { crate::cli }").find("crate::").is_none());
    // The binary's modules name the library as `flexlink::`; `flexlink_controller::` is another crate.
    let cli = references("use flexlink::studies::sweep::Axis;\nuse flexlink_controller::Real;", &own("cli/sweep"));
    assert!(cli.contains(&("studies".into(), "sweep".into())));
    assert!(!cli.iter().any(|(f, _)| f == "controller" || f == "flexlink_controller"));
}
