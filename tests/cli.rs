//! The `flexlink` binary as a user meets it.

mod common;

use std::process::Command;

fn flexlink() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flexlink"))
}

/// `flexlink run SCENARIO --out MCAP --csv CSV --force`.
fn run_to(scenario: &std::path::Path, mcap: &std::path::Path, csv: &std::path::Path) -> std::process::Output {
    flexlink().arg("run").arg(scenario).arg("--out").arg(mcap).arg("--csv").arg(csv).arg("--force").output().unwrap()
}

/// A shipped scenario edited by `edit`, written into `dir`, its relative paths made absolute.
fn edited_copy(
    name: &str,
    dir: &std::path::Path,
    edit: impl FnOnce(&mut toml_edit::DocumentMut),
) -> std::path::PathBuf {
    let scenarios = common::root().join("scenarios");
    let mut doc: toml_edit::DocumentMut = std::fs::read_to_string(scenarios.join(name)).unwrap().parse().unwrap();
    for (table, key) in [("model", "urdf"), ("timing", "replay_log")] {
        let path = doc.get(table).and_then(|t| t.get(key)).and_then(|v| v.as_str()).map(|p| scenarios.join(p));
        if let Some(path) = path {
            doc[table][key] = toml_edit::value(path.display().to_string());
        }
    }
    edit(&mut doc);
    let out = dir.join(format!("edited-{name}"));
    std::fs::write(&out, doc.to_string()).unwrap();
    out
}

fn model(n: usize) -> String {
    format!("{}/models/steel-strip-n{n}.urdf", env!("CARGO_MANIFEST_DIR"))
}

/// Across processes: the same model and input give byte-identical trajectories from two
/// separate processes.
#[test]
fn pulse_response_is_byte_identical_across_processes() {
    let run = || {
        let out = flexlink().args(["pulse", &model(8), "--duration-secs", "0.5"]).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        out.stdout
    };
    let a = run();
    assert!(a.len() > 10_000);
    assert_eq!(a, run());
}

#[test]
fn modes_json_has_the_documented_keys() {
    let out = flexlink().args(["modes", &model(4), "--json"]).output().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["elements"], 4);
    for k in ["rapier_hz", "lumped_hz", "beam_hz"] {
        assert_eq!(v[k].as_array().unwrap().len(), 4, "{k}: {v}");
    }
}

#[test]
fn bad_model_is_a_clear_error_and_no_panic() {
    let bad = format!("{}/tests/bad_urdf/missing_spring.urdf", env!("CARGO_MANIFEST_DIR"));
    let out = flexlink().args(["modes", &bad]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.starts_with("error: ") && err.contains("missing_spring.urdf") && err.contains("joint_2"), "{err}");
    assert!(!err.contains("panicked"));
}

#[test]
fn model_beam_never_overwrites_or_half_writes() {
    let (_scratch, dir) = common::scratch("cli");
    let path = dir.join("m.urdf");
    std::fs::write(&path, "keep me").unwrap();
    let out = flexlink().args(["model", "beam", "--elements", "2", "--out"]).arg(&path).output().unwrap();
    assert!(!out.status.success());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "keep me");
    // A bad property: an error naming it, and nothing written.
    let fresh = dir.join("bad.urdf");
    let out = flexlink().args(["model", "beam", "--length-m", "-1", "--out"]).arg(&fresh).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("length_m"));
    assert!(!fresh.exists());
    // With --force it writes a loadable model.
    let out = flexlink().args(["model", "beam", "--elements", "2", "--force", "--out"]).arg(&path).output().unwrap();
    assert!(out.status.success());
    assert_eq!(flexlink::plant::urdf::load_urdf(&path).unwrap().elements(), 2);
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty());
}

/// A run that fails part-way (here it diverges after a few steps) exits non-zero with the reason,
/// and leaves neither its MCAP and CSV nor their partial files; a file already under the name
/// survives (with `--force` the old one is replaced only by a complete run).
#[test]
fn a_failed_run_leaves_no_output_and_keeps_what_was_there() {
    let (_scratch, dir) = common::scratch("cli-fail");
    let scenario = dir.join("diverges.toml");
    std::fs::write(
        &scenario,
        format!(
            "duration_secs = 2.0\n[model]\nurdf = {:?}\n[actuator]\nsaturation_u = 1e9\ndead_band_u = 0.0\ndac_bits = 0\n\
             drive = {{ kind = \"first-order\", gamma_per_s = 1e4, gain_nm_per_u = 1e4 }}\n\
             [controller]\nkind = \"pid\"\nkp = 1e6\nkd = 0.0\n",
            model(4)
        ),
    )
    .unwrap();
    let (mcap, csv) = (dir.join("run.mcap"), dir.join("run.csv"));
    std::fs::write(&mcap, "earlier run").unwrap();
    let out = run_to(&scenario, &mcap, &csv);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("diverged") && !err.contains("panicked"), "{err}");
    assert_eq!(std::fs::read_to_string(&mcap).unwrap(), "earlier run");
    assert!(!csv.exists());
    let names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "partial files left: {names:?}");
}

/// The live view does not change the MCAP: a run served with `--live` (no client, any free port,
/// paced at 1000x) writes the same bytes as one without; the server stops by itself at the end,
/// and a bad address or speed is a clear error before anything runs.
#[test]
fn live_view_leaves_the_mcap_unchanged_and_stops_by_itself() {
    let (_scratch, dir) = common::scratch("cli-live");
    let scenario = dir.join("short.toml");
    std::fs::write(
        &scenario,
        format!("duration_secs = 1.0\n[model]\nurdf = {:?}\n[controller]\nkind = \"pid\"\n", model(4)),
    )
    .unwrap();
    let run = |name: &str, live: &[&str]| {
        let out_path = dir.join(name);
        let started = std::time::Instant::now();
        let out = flexlink().arg("run").arg(&scenario).arg("--out").arg(&out_path).args(live).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(started.elapsed().as_secs_f64() < 60.0);
        (std::fs::read(out_path).unwrap(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (plain, _) = run("plain.mcap", &[]);
    let (live, err) = run("live.mcap", &["--live", "127.0.0.1:0", "--speed", "1000"]);
    assert!(err.contains("live view on ws://127.0.0.1:"), "{err}");
    assert_eq!(plain, live);
    for (args, want) in [
        (&["--live", "127.0.0.1:port"][..], "the port must be a number"),
        (&["--live", ":0", "--speed", "0"][..], "--speed 0"),
        (&["--speed", "2"][..], "--live"),
    ] {
        let out = flexlink().arg("run").arg(&scenario).arg("--no-mcap").args(args).output().unwrap();
        let e = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && e.contains(want) && !e.contains("panicked"), "{args:?}: {e}");
    }
}

/// A scenario that fails before anything runs (a shipped scenario with `duration_secs = 1e-320`,
/// found by mutating it: its reference and log "do not overlap in time") leaves no `--out` and no
/// `--csv`, and an earlier file under the name stays as it was.
#[test]
fn a_run_that_fails_before_it_starts_writes_nothing() {
    let (_scratch, dir) = common::scratch("cli-fail-early");
    let scenario =
        edited_copy("paper-as-run-intelligent.toml", &dir, |doc| doc["duration_secs"] = toml_edit::value(1e-320));
    let (mcap, csv) = (dir.join("run.mcap"), dir.join("run.csv"));
    std::fs::write(&csv, "earlier").unwrap();
    let out = run_to(&scenario, &mcap, &csv);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(!mcap.exists(), "{err}");
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), "earlier");
    let mut names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["edited-paper-as-run-intelligent.toml", "run.csv"], "{names:?}");
}

/// `flexlink ... | head -1`: the reader goes after the first line; the command ends quietly (no
/// panic, no error line) with the status a shell gives a process its pipe closed on, 141
/// (128 + SIGPIPE), and writes no output file it had not finished.
#[test]
fn a_closed_pipe_ends_the_command_quietly() {
    use std::io::BufRead;
    let (_scratch, dir) = common::scratch("cli-pipe");
    let commands: [Vec<String>; 2] = [
        ["run", "scenarios/hub-pd.toml", "--out"]
            .iter()
            .map(|s| s.to_string())
            .chain([dir.join("r.mcap").display().to_string()])
            .collect(),
        ["pulse", &model(8), "--duration-secs", "2.0"].iter().map(|s| s.to_string()).collect(),
    ];
    for args in commands {
        let mut child = flexlink()
            .args(&args)
            .current_dir(common::root())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        std::io::BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
        // The reader is dropped here: the pipe is closed after one line, as `head -1` does.
        assert!(!first.is_empty(), "{args:?}");
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked") && !err.contains("error"), "{args:?}: {err}");
        assert!(matches!(out.status.code(), Some(0) | Some(141)), "{args:?}: {:?} {err}", out.status);
    }
}

/// `run --set KEY=VALUE --seed N` gives the same run, byte for byte, as the file edited so.
#[test]
fn run_set_equals_the_edited_file() {
    let (_scratch, dir) = common::scratch("cli-set");
    let root = common::root();
    let edited = edited_copy("hub-pd.toml", &dir, |doc| {
        doc["controller"]["kp"] = toml_edit::value(8.0);
        doc["seed"] = toml_edit::value(5);
    });
    let run = |args: &[&str], csv: &str| {
        let out = flexlink()
            .args(args)
            .arg("--out")
            .arg(dir.join(format!("{csv}.mcap")))
            .arg("--csv")
            .arg(dir.join(csv))
            .current_dir(&root)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        std::fs::read(dir.join(csv)).unwrap()
    };
    let by_flags = run(&["run", "scenarios/hub-pd.toml", "--set", "controller.kp=8", "--seed", "5"], "a.csv");
    let by_file = run(&["run", edited.to_str().unwrap()], "b.csv");
    let plain = run(&["run", "scenarios/hub-pd.toml"], "c.csv");
    assert!(by_flags == by_file, "--set and the edited file differ");
    assert!(by_flags != plain, "--set changed nothing");
}

/// Shell completions and the man page come from the CLI's definition: bash and zsh scripts that
/// name every command, and a roff page.
#[test]
fn completions_for_bash_and_zsh() {
    for shell in ["bash", "zsh"] {
        let out = flexlink().args(["completions", shell]).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let script = String::from_utf8(out.stdout).unwrap();
        for cmd in
            ["run", "sweep", "sweep-merge", "plot", "compare", "calibrate", "linearize", "modes", "pulse", "schema"]
        {
            assert!(script.contains(cmd), "{shell}: no {cmd}");
        }
        assert!(script.contains("--histogram") && script.contains("--force"), "{shell}: flags missing");
    }
    let out = flexlink().args(["completions", "tcsh-ish"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    // The man page, as roff, names the program and its commands.
    let out = flexlink().arg("man").output().unwrap();
    let page = String::from_utf8(out.stdout).unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(page.contains(".TH flexlink") && page.contains("sweep") && page.contains("completions"), "{page:.300}");
}

/// The spectral term and the loop's Bode plot refuse what they cannot do, naming the option, and
/// write nothing: a spectral term over a span a log cannot fill, or with a cost that has no closed
/// loop; a Bode range the control rate cannot reach.
#[test]
fn the_spectral_term_and_bode_refuse_bad_input_by_name() {
    let (_scratch, dir) = common::scratch("cli-spectral");
    let root = common::root();
    let target = format!(
        "{},{}",
        root.join("scenarios/paper-as-run-intelligent-two-inertia.toml").display(),
        root.join("data/paper-logs/results_int.txt").display()
    );
    let calibrate = |extra: &[&str]| {
        flexlink()
            .args(["calibrate", "--target", &target, "--fit", "model.beam.hub_inertia_kgm2=1e-4..2e-3"])
            .args(["--draws", "0", "--max-evals", "4", "--starts", "1"])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = calibrate(&["--cost", "closed-loop", "--spectral-weight", "1", "--chatter-span", "4..4.1"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("chatter_span") && err.contains("too few samples"), "{err}");
    let o = calibrate(&["--cost", "windows", "--spectral-weight", "1"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("spectral_weight") && err.contains("closed-loop"), "{err}");
    let fig = dir.join("bode.svg");
    let o = flexlink()
        .arg("bode")
        .arg(root.join("scenarios/hub-pd.toml"))
        .args(["--to-hz", "900", "--out"])
        .arg(&fig)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("900") && err.contains("half the control rate"), "{err}");
    assert!(!fig.exists());
    let o = flexlink().arg("bode").arg(root.join("scenarios/hub-pd.toml")).args(["--mark", "x"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("--mark") && err.contains("positive frequency"), "{err}");
}
