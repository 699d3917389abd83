//! Fuzzing the parsers: seeded mutations of a shipped scenario, a shipped URDF,
//! the paper's 10-column log and a run MCAP. Every case is a clear error or a valid result; none
//! panics (a panic fails the case and proptest shrinks it to the smallest mutation list); a
//! scenario that loads is also run, briefly, under a watchdog, so none runs unbounded.
//!
//! Seeded (ChaCha, fixed seeds) and without failure persistence: the same cases on every machine.

mod common;
use common::root;

use std::cell::Cell;
use std::path::Path;
use std::time::Duration;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

fn bump(c: &Cell<usize>) {
    c.set(c.get() + 1);
}

fn runner(cases: u32, seed: u8) -> TestRunner {
    let config = Config { cases, failure_persistence: None, max_shrink_iters: 200, ..Config::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]))
}

/// Values a user's slip, a bad copy or an attack might put where a number was.
const VALUES: [&str; 16] = [
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "1e-308",
    "1e9",
    "\"text\"",
    "true",
    "[]",
    "{}",
    "\"\"",
    "18446744073709551616",
    "\"lumped\"",
];

/// One edit of a text, by line.
#[derive(Clone, Debug)]
enum Edit {
    /// Replace the value of line `line` (after its `=`, or the `k`-th attribute value in XML).
    Value { line: usize, value: usize, k: usize },
    /// Drop a line.
    Drop(usize),
    /// Duplicate a line.
    Duplicate(usize),
    /// Cut the text at this fraction of its length.
    Cut(u16),
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let edit = prop_oneof![
        6 => (any::<usize>(), 0..VALUES.len(), 0usize..4).prop_map(|(line, value, k)| Edit::Value { line, value, k }),
        2 => any::<usize>().prop_map(Edit::Drop),
        2 => any::<usize>().prop_map(Edit::Duplicate),
        1 => any::<u16>().prop_map(Edit::Cut),
    ];
    proptest::collection::vec(edit, 1..4)
}

/// `text` with the edits applied; XML values are the quoted attribute values.
/// Where a file keeps its values.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Values {
    /// After `=` (TOML).
    Toml,
    /// In quoted attributes (XML).
    Xml,
}

fn apply(text: &str, edits: &[Edit], values: Values) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    for e in edits {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        match *e {
            Edit::Value { line, value, k } => {
                let l = &mut lines[line % n];
                let v = VALUES[value];
                if values == Values::Xml {
                    // The k-th attribute value "..." of the line.
                    let quotes: Vec<usize> = l.match_indices('"').map(|(i, _)| i).collect();
                    if quotes.len() >= 2 {
                        let pair = k % (quotes.len() / 2);
                        let (a, b) = (quotes[2 * pair], quotes[2 * pair + 1]);
                        l.replace_range(a + 1..b, v.trim_matches('"'));
                    }
                } else if let Some(eq) = l.find('=') {
                    // The value up to an inline table's next comma or brace, or the line's end.
                    let rest = &l[eq + 1..];
                    let end = rest.find([',', '}', '#']).map_or(l.len(), |i| eq + 1 + i);
                    l.replace_range(eq + 1..end, &format!(" {v} "));
                }
            }
            Edit::Drop(i) => {
                lines.remove(i % n);
            }
            Edit::Duplicate(i) => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Edit::Cut(f) => {
                let joined = lines.join("\n");
                let mut at = joined.len() * f as usize / u16::MAX as usize;
                while !joined.is_char_boundary(at) {
                    at -= 1;
                }
                lines = joined[..at].lines().map(String::from).collect();
            }
        }
    }
    lines.join("\n") + "\n"
}

/// Runs `f` on a thread of its own and fails if it takes longer than `secs`.
fn within<T: Send + 'static>(secs: f64, what: String, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(Duration::from_secs_f64(secs)) {
        Ok(v) => v,
        Err(_) => panic!("{what}: no answer within {secs} s"),
    }
}

/// The as-run scenario, mutated: loading gives a scenario or an error naming the file; a scenario
/// that loads runs (cut to 0.05 s) to a summary or an error within 20 s.
#[test]
fn mutated_scenarios_load_or_fail_clearly_and_never_hang() {
    let dir = root().join("scenarios");
    let file = dir.join("paper-as-run-intelligent.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let (valid, errors, ran) = (Cell::new(0), Cell::new(0), Cell::new(0));
    runner(2000, 1)
        .run(&edits(), |e| {
            let mutated = apply(&text, &e, Values::Toml);
            match flexlink::io::scenario_file::from_text(&mutated, &file, &dir) {
                Err(err) => {
                    let msg = err.to_string();
                    prop_assert!(msg.contains("paper-as-run-intelligent.toml"), "{msg}");
                    bump(&errors);
                }
                Ok(mut loaded) => {
                    bump(&valid);
                    // Every run is bounded by the event budget; a few are run to show it.
                    if ran.get() < 60 {
                        bump(&ran);
                        loaded.scenario.duration_secs = loaded.scenario.duration_secs.min(0.05);
                        let what = format!("{e:?}");
                        let _ = within(20.0, what, move || {
                            flexlink::closed_loop::run::run(
                                &loaded,
                                &mut [],
                                flexlink::closed_loop::run::Hooks::default(),
                            )
                            .map(|o| o.summary.itae)
                        });
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    eprintln!("scenario: {} valid ({} run), {} clear errors", valid.get(), ran.get(), errors.get());
    assert!(
        valid.get() > 50 && errors.get() > 500,
        "{} valid, {} errors: the mutations should do both",
        valid.get(),
        errors.get()
    );
}

/// A shipped URDF, mutated: a model or an error naming the file; a model that loads gives its
/// lumped modes, and the rapier chain built from it is a chain or an error, and steps.
#[test]
fn mutated_urdfs_load_or_fail_clearly() {
    let file = root().join("models/paper-rig-n16.urdf");
    let text = std::fs::read_to_string(&file).unwrap();
    let (valid, errors) = (Cell::new(0), Cell::new(0));
    runner(2000, 2)
        .run(&edits(), |e| {
            let mutated = apply(&text, &e, Values::Xml);
            match flexlink::plant::urdf::parse_urdf(&mutated, "paper-rig-n16.urdf") {
                Err(err) => {
                    let msg = err.to_string();
                    prop_assert!(msg.contains("paper-rig-n16.urdf"), "{msg}");
                    bump(&errors);
                }
                Ok(model) => {
                    bump(&valid);
                    let modes = flexlink::plant::lumped::LumpedModel::from_model(&model)
                        .modes(flexlink::plant::model::HubCondition::Clamped);
                    prop_assert!(modes.omega_radps.iter().all(|w| !w.is_nan()), "{:?}", modes.omega_radps);
                    use flexlink::plant::chain::{ChainParams, RapierChain};
                    if let Ok(mut chain) = RapierChain::new(&model, ChainParams::default()) {
                        for _ in 0..10 {
                            chain.step(0.1);
                        }
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    eprintln!("URDF: {} valid, {} clear errors", valid.get(), errors.get());
    assert!(valid.get() > 50 && errors.get() > 500, "{} valid, {} errors", valid.get(), errors.get());
}

/// The paper's log (its first 400 lines), mutated: columns of equal length or an error naming
/// the file.
#[test]
fn mutated_logs_read_or_fail_clearly() {
    let full = std::fs::read_to_string(root().join("data/paper-logs/results_int.txt")).unwrap();
    let text: String = full.lines().take(400).map(|l| format!("{l}\n")).collect();
    // A log's values are whitespace-separated fields: the `Value` edit swaps one field.
    let (valid, errors) = (Cell::new(0), Cell::new(0));
    runner(2000, 3)
        .run(&edits(), |e| {
            let mutated: String = {
                let spaced = text.replace([' ', '\t'], "=");
                apply(&spaced, &e, Values::Toml).replace('=', " ")
            };
            match flexlink::io::runlog::read_log(&mutated, "results_int.txt") {
                Err(err) => {
                    let msg = format!("{err:#}");
                    prop_assert!(msg.contains("results_int.txt"), "{msg}");
                    bump(&errors);
                }
                Ok(log) => {
                    bump(&valid);
                    let n = log.time_s.len();
                    let columns: [&[f64]; 6] = [
                        log.reference_rad.as_deref().unwrap_or(&log.time_s),
                        &log.hub_angle_rad,
                        log.reference_radps.as_deref().unwrap_or(&log.time_s),
                        log.reference_radps2.as_deref().unwrap_or(&log.time_s),
                        log.tip_accel.as_ref().map_or(&log.time_s[..], |t| t.values()),
                        &log.command_u,
                    ];
                    prop_assert!(columns.iter().all(|c| c.len() == n), "ragged columns");
                }
            }
            Ok(())
        })
        .unwrap();
    eprintln!("log: {} valid, {} clear errors", valid.get(), errors.get());
    assert!(valid.get() > 20 && errors.get() > 200, "{} valid, {} errors", valid.get(), errors.get());
}

/// A run MCAP, with bytes flipped, inserted, removed or cut: a run's columns or an error, with the
/// chunk CRCs checked.
#[test]
fn mutated_mcaps_read_or_fail_clearly() {
    let (_scratch, dir) = common::scratch("fuzz");
    let scenario = dir.join("short.toml");
    std::fs::write(
        &scenario,
        format!(
            "duration_secs = 0.1\n[model]\nurdf = {:?}\n[physics]\nbackend = \"lumped\"\n[controller]\nkind = \"pid\"\n",
            root().join("models/steel-strip-n4.urdf")
        ),
    )
    .unwrap();
    let path = dir.join("short.mcap");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_flexlink"))
        .arg("run")
        .arg(&scenario)
        .arg("--out")
        .arg(&path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&path).unwrap();
    assert!(flexlink::io::runlog::read_mcap(&bytes).is_ok());
    #[derive(Clone, Debug)]
    enum ByteEdit {
        Flip(usize, u8),
        Insert(usize, u8),
        Remove(usize),
        Cut(usize),
    }
    let edit = prop_oneof![
        (any::<usize>(), 1..=255u8).prop_map(|(i, x)| ByteEdit::Flip(i, x)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, x)| ByteEdit::Insert(i, x)),
        any::<usize>().prop_map(ByteEdit::Remove),
        any::<usize>().prop_map(ByteEdit::Cut),
    ];
    let (valid, errors) = (Cell::new(0), Cell::new(0));
    runner(1000, 4)
        .run(&proptest::collection::vec(edit, 1..4), |e| {
            let mut b = bytes.clone();
            for x in &e {
                let n = b.len().max(1);
                match *x {
                    ByteEdit::Flip(i, v) => {
                        if !b.is_empty() {
                            b[i % n] ^= v
                        }
                    }
                    ByteEdit::Insert(i, v) => b.insert(i % (b.len() + 1), v),
                    ByteEdit::Remove(i) => {
                        if !b.is_empty() {
                            b.remove(i % n);
                        }
                    }
                    ByteEdit::Cut(i) => b.truncate(i % n),
                }
            }
            match flexlink::io::runlog::read_mcap(&b) {
                Ok(log) => {
                    bump(&valid);
                    prop_assert!(
                        log.hub_angle_rad.len() == log.time_s.len() && log.command_u.len() == log.time_s.len(),
                        "ragged columns"
                    );
                }
                Err(_) => bump(&errors),
            }
            Ok(())
        })
        .unwrap();
    eprintln!("MCAP: {} valid, {} errors", valid.get(), errors.get());
    assert!(errors.get() > 500, "{} valid, {} errors", valid.get(), errors.get());
}

#[test]
fn the_mutations_are_what_they_say() {
    let t = "a = 1\nb = { c = 2, d = 3 }\n";
    assert_eq!(apply(t, &[Edit::Value { line: 1, value: 0, k: 0 }], Values::Toml), "a = 1\nb = nan , d = 3 }\n");
    assert_eq!(apply(t, &[Edit::Drop(0)], Values::Toml), "b = { c = 2, d = 3 }\n");
    assert_eq!(
        apply("<a x=\"1\" y=\"2\"/>\n", &[Edit::Value { line: 0, value: 3, k: 1 }], Values::Xml),
        "<a x=\"1\" y=\"-1\"/>\n"
    );
    let _ = Path::new(".");
}
