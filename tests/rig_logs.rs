//! The paper's published rig logs in `data/paper-logs/`: unchanged copies, readable, and replayable
//! as a run's clock.

use std::path::{Path, PathBuf};

use flexlink::closed_loop::run::run;
use flexlink::closed_loop::runlog::read_run;
use flexlink::closed_loop::scenario::from_text;
use sha2::{Digest, Sha256};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_logs_are_the_published_ones() {
    // data/paper-logs/README.md gives the checksums of the authors' files; the rows and the ITAE
    // of each log from its own columns are those the README states.
    for (file, sha, rows, itae) in [
        ("results_int.txt", "21cf9e0ba57b3f48c1f99ccd661393d46d6c9a44693662c19f04397d8fa7e014", 9280, 3.441),
        ("results_ada.txt", "7d90286544f978a80315cc25e3cbf8b75b3c80971bbb57151d9056eff87bcd0b", 10166, 8.196),
    ] {
        let path = root().join("data/paper-logs").join(file);
        let bytes = std::fs::read(&path).unwrap();
        let got: String = Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(got, sha, "{file} differs from the published log");
        let log = read_run(&path).unwrap();
        assert_eq!(log.t.len(), rows);
        assert!((log.itae() - itae).abs() < 5e-4, "{file}: ITAE {}", log.itae());
    }
}

#[test]
fn a_scenario_replays_a_logs_clock() {
    // `timing.replay_log` puts the control samples at the log's own times, from 0, and ends the
    // run at the last one.
    let dir = root().join("scenarios");
    let text =
        "duration_secs = 20.0\n[model]\nurdf = \"../models/steel-strip-n4.urdf\"\n[physics]\nbackend = \"lumped\"\n\
                [timing]\nreplay_log = \"../data/paper-logs/results_int.txt\"\n[controller]\nkind = \"pid\"\n";
    let loaded = from_text(text, Path::new("replay.toml"), &dir).unwrap();
    let log = read_run(&root().join("data/paper-logs/results_int.txt")).unwrap();
    let times = loaded.sample_times_secs.as_ref().unwrap();
    assert_eq!(times.len(), log.t.len());
    assert_eq!(times[0], 0.0);
    assert!((loaded.scenario.duration_secs - (log.t[log.t.len() - 1] - log.t[0])).abs() < 1e-12);
    let s = run(&loaded, &mut [], &mut |_| {}).unwrap().summary;
    assert_eq!(s.samples as usize, log.t.len());
    assert!((s.sim_secs - loaded.scenario.duration_secs).abs() < 1e-6, "{}", s.sim_secs);
    // A missing log is refused at load, naming the key.
    let bad = text.replace("results_int.txt", "nope.txt");
    let e = from_text(&bad, Path::new("replay.toml"), &dir).unwrap_err().to_string();
    assert!(e.contains("timing.replay_log") && e.contains("nope.txt"), "{e}");
}
