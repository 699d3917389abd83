//! Interrupted and absurd runs: a signal leaves nothing partial and keeps what was there, a dead
//! run's leftovers are cleaned by the next, and no scenario value can make a run hang.

mod common;
use common::root;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn flexlink() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flexlink"))
}

/// A long rapier run (the paper scenario for 100 s, about 8 s of wall time), so there is time to
/// interrupt it.
fn long_scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/paper-intelligent.toml"))
        .unwrap()
        .replace("duration_secs = 10.0", "duration_secs = 100.0")
        .replace("../models/", &format!("{}/models/", root().display()));
    let p = dir.join("long.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Waits until `pred` holds (or panics after `secs`).
fn wait_for(secs: f64, what: &str, mut pred: impl FnMut() -> bool) {
    let t = Instant::now();
    while !pred() {
        assert!(t.elapsed().as_secs_f64() < secs, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn partials(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".partial-"))
        .collect()
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill").args([sig, &child.id().to_string()]).status().unwrap().success();
    assert!(ok, "kill {sig} failed");
}

/// SIGINT to `run --out --csv` while it writes: exit status 130, no partial file, the
/// files that were there before unchanged; SIGTERM gives 143 the same way.
#[test]
fn an_interrupted_run_leaves_nothing_partial_and_keeps_what_was_there() {
    for (sig, code) in [("-INT", 130), ("-TERM", 143)] {
        let (_scratch, d) = common::scratch(&format!("int-run{code}"));
        let sc = long_scenario(&d);
        let (mcap, csv) = (d.join("keep.mcap"), d.join("keep.csv"));
        std::fs::write(&mcap, b"the user's old file").unwrap();
        std::fs::write(&csv, b"the user's old log").unwrap();
        let child = flexlink()
            .arg("run")
            .arg(&sc)
            .arg("--out")
            .arg(&mcap)
            .arg("--csv")
            .arg(&csv)
            .arg("--force")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Both partial files exist once the run is under way.
        wait_for(20.0, "the partial files", || partials(&d).len() == 2);
        std::thread::sleep(Duration::from_millis(200));
        signal(&child, sig);
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{err}");
        assert!(err.contains("interrupted") && !err.contains("panicked"), "{err}");
        assert!(partials(&d).is_empty(), "left behind: {:?}", partials(&d));
        assert_eq!(std::fs::read(&mcap).unwrap(), b"the user's old file");
        assert_eq!(std::fs::read(&csv).unwrap(), b"the user's old log");
    }
}

/// The same for the live view: SIGINT to a run served with `--live` (paced to real time, waiting for
/// a client that never comes) ends it with 130 within a bound, the server closed, nothing partial.
#[test]
fn an_interrupted_live_run_stops_its_server() {
    let (_scratch, d) = common::scratch("int-live");
    let sc = long_scenario(&d);
    let mcap = d.join("live.mcap");
    let mut child = flexlink()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(&mcap)
        .args(["--live", "127.0.0.1:0", "--live-wait", "30"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The address line comes once the server listens.
    let mut err = child.stderr.take().unwrap();
    let mut seen = Vec::new();
    let mut byte = [0u8; 1];
    while !String::from_utf8_lossy(&seen).contains('\n') {
        use std::io::Read as _;
        assert_eq!(err.read(&mut byte).unwrap(), 1, "flexlink closed stderr early");
        seen.push(byte[0]);
    }
    let line = String::from_utf8_lossy(&seen).into_owned();
    assert!(line.contains("live view on ws://127.0.0.1:"), "{line}");
    std::thread::sleep(Duration::from_millis(200));
    let t = Instant::now();
    signal(&child, "-INT");
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    assert!(t.elapsed().as_secs_f64() < 10.0, "took {:?} to stop", t.elapsed());
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    assert!(rest.contains("interrupted") && !rest.contains("panicked"), "{rest}");
    assert!(partials(&d).is_empty() && !mcap.exists(), "left behind: {:?}", partials(&d));
}

/// The same for a sweep with `--mcap`: SIGINT stops its workers, exit 130, every point's MCAP is
/// either complete (it finished before) or absent, no partial file, no table.
#[test]
fn an_interrupted_sweep_keeps_finished_points_and_nothing_else() {
    let (_scratch, d) = common::scratch("int-sweep");
    let sc = long_scenario(&d);
    let out_dir = d.join("out");
    let child = flexlink()
        .arg("sweep")
        .arg(&sc)
        .args(["--set", "duration_secs=0.2,100,100", "--mcap", "--jobs", "2", "--out-dir"])
        .arg(&out_dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The short point finishes; the long ones are under way when the signal comes.
    wait_for(30.0, "the short point's MCAP", || out_dir.join("point-0.mcap").exists());
    wait_for(30.0, "a long point's partial MCAP", || !partials(&out_dir).is_empty());
    std::thread::sleep(Duration::from_millis(300));
    signal(&child, "-INT");
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(partials(&out_dir).is_empty(), "left behind: {:?}", partials(&out_dir));
    assert!(out_dir.join("point-0.mcap").exists());
    for e in std::fs::read_dir(&out_dir).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with("sweep"), "an interrupted sweep wrote a table: {name}");
        // A finished point's MCAP reads to its end (summary section and CRCs).
        let data = std::fs::read(e.path()).unwrap();
        assert!(mcap::Summary::read(&data).unwrap().is_some(), "{name} is not a complete MCAP");
    }
}

/// A partial file of a dead process is removed by the next run writing the same output;
/// one of a live process (this test's own) is left alone, and so is one another machine wrote (on
/// a shared file system its process number means nothing here).
#[test]
fn stale_partials_of_dead_runs_are_cleaned_and_live_ones_kept() {
    let (_scratch, d) = common::scratch("int-stale");
    // A process that has ended: its pid is dead.
    let mut gone = Command::new("true").spawn().unwrap();
    gone.wait().unwrap();
    let host = flexlink::io::staged::host();
    let dead = d.join(format!(".out.mcap.partial-{host}-{}", gone.id()));
    let live = d.join(format!(".out.mcap.partial-{host}-{}", std::process::id()));
    let elsewhere = d.join(format!(".out.mcap.partial-another-node-{}", gone.id()));
    std::fs::write(&dead, b"left by a kill -9").unwrap();
    std::fs::write(&live, b"still being written").unwrap();
    std::fs::write(&elsewhere, b"being written on another node").unwrap();
    let sc = root().join("scenarios/hub-pd.toml");
    let out = flexlink().arg("run").arg(&sc).arg("--out").arg(d.join("out.mcap")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!dead.exists(), "the dead run's partial file is still there");
    assert!(live.exists(), "a live run's partial file was removed");
    assert!(elsewhere.exists(), "another machine's partial file was removed");
    assert!(String::from_utf8_lossy(&out.stderr).contains("left by an interrupted run"));
}

/// Values that once hung a run (an encoder at 1e308 Hz) and a scenario implying 1e10
/// events are refused at once, naming the key and the number.
#[test]
fn absurd_rates_and_budgets_are_refused_before_anything_runs() {
    for (file, key) in
        [("encoder_rate_absurd.toml", "sensors.encoder.update_hz"), ("too_much_work.toml", "limits.max_events")]
    {
        let t = Instant::now();
        let out =
            flexlink().arg("run").arg(root().join("tests/bad_scenarios").join(file)).arg("--no-mcap").output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains(key), "{file}: {err}");
        // A bound, not a speed measurement: the refusal comes before any simulation.
        assert!(t.elapsed() < Duration::from_secs(5), "{file} took {:?}", t.elapsed());
    }
}
