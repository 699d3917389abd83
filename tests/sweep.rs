//! Sweeps: a table is the single runs it is made of; its modes converge at the layout's order;
//! shards merge back into the full table.

mod common;
use common::root;

use std::path::{Path, PathBuf};

use flexlink::closed_loop::overrides::{apply, Override};
use flexlink::closed_loop::run::Hooks;
use flexlink::studies::sweep::{grid, run_sweep, Axis};
use flexlink::studies::table::{merge, to_csv};

const BASE: &str = r#"
duration_secs = 0.5
seed = 3
[model]
beam = {}
elements = 2
damping_ratio = 0.01
[controller]
kind = "pid"
"#;

/// The base scenario written into a fresh scratch folder (removed with the guard).
fn base_file(name: &str) -> (tempfile::TempDir, PathBuf) {
    let (scratch, dir) = common::scratch(&format!("sweep-{name}"));
    let p = dir.join("base.toml");
    std::fs::write(&p, BASE).unwrap();
    (scratch, p)
}

/// Every row equals the single run of the scenario it names (same seed, same numbers,
/// bit for bit), and a bad value fails its own point only.
#[test]
fn a_sweep_table_equals_its_single_runs() {
    let (_scratch, file) = base_file("single");
    let axes = vec![
        Axis { key: "model.elements".into(), values: vec!["1".into(), "3".into()] },
        Axis::parse("controller.kp=4,8,-1").unwrap(),
    ];
    let rows = run_sweep(&file, &axes, None, 2, None, &Default::default(), &|| {}).unwrap();
    assert_eq!(rows.len(), 6);
    let table = to_csv(&rows);
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let lines: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    for r in &rows {
        let kp = &r.overrides[1].1;
        if kp == "-1" {
            assert!(r.error.as_deref().unwrap().contains("controller.kp"), "{:?}", r.error);
            continue;
        }
        let overrides: Vec<Override> = r.overrides.iter().map(|(k, v)| Override::literal(k, v).unwrap()).collect();
        let text = apply(BASE, &overrides).unwrap();
        let loaded = flexlink::io::scenario_file::from_text(&text, &file, file.parent().unwrap()).unwrap();
        let mut single = flexlink::closed_loop::run::run(&loaded, &mut [], Hooks::default()).unwrap().summary;
        single.wall_secs = 0.0;
        single.realtime_factor = 0.0;
        assert_eq!(r.summary.unwrap(), single, "point {}", r.index);
        // The written table carries every reported metric, at full precision.
        let cell = |name: &str| -> f64 {
            let col = header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
            lines[r.index][col].parse().unwrap()
        };
        for (name, value) in [
            ("itae", single.itae),
            ("itae_measured", single.itae_measured),
            ("tip_accel_rms_mps2", single.tip_accel_rms_mps2),
            ("first_mode_energy_j", single.first_mode_energy_j),
            ("higher_mode_energy_j", single.higher_mode_energy_j),
        ] {
            assert_eq!(cell(name), value, "point {} column {name}", r.index);
        }
    }
}

/// A string value is shown as it was typed (`pid`, not the TOML literal `"pid"`) in both tables.
#[test]
fn string_values_are_shown_bare() {
    let (_scratch, file) = base_file("strings");
    let axes = vec![Axis::parse("controller.kind=pid").unwrap()];
    let rows = run_sweep(&file, &axes, None, 1, None, &Default::default(), &|| {}).unwrap();
    let (csv, md) = (to_csv(&rows), flexlink::studies::table::to_markdown(&rows));
    assert!(csv.lines().nth(1).unwrap().starts_with("0,pid,"), "{csv}");
    assert!(md.contains("| 0 | pid |") && !md.contains("\"pid\""), "{md}");
}

/// The sweep's modes against the beam's (same hub, reflected rotor included): the midpoint
/// layout's error falls as 1/N^2, observed order 1.8-2.2 for modes 1-3 from N = 8 to 16.
#[test]
fn sweep_frequency_error_converges_at_second_order() {
    let (_scratch, file) = base_file("order");
    let axes = vec![
        Axis { key: "model.elements".into(), values: vec!["8".into(), "16".into()] },
        Axis::parse("duration_secs=0.01").unwrap(),
    ];
    let rows = run_sweep(&file, &axes, None, 2, None, &Default::default(), &|| {}).unwrap();
    let err = |r: &flexlink::studies::sweep::Row| -> Vec<f64> {
        r.modes_hz.iter().zip(&r.beam_hz).map(|(a, b)| a / b - 1.0).collect()
    };
    let (e8, e16) = (err(&rows[0]), err(&rows[1]));
    for m in 0..3 {
        assert!(e8[m] > 0.0 && e16[m] > 0.0);
        let order = (e8[m] / e16[m]).log2();
        assert!((1.8..=2.2).contains(&order), "mode {}: order {order}", m + 1);
    }
}

/// Shards 0/3, 1/3, 2/3 merged equal the unsharded table; a point in two shards is refused.
#[test]
fn sharded_sweeps_merge_into_the_unsharded_one() {
    let (_scratch, file) = base_file("shards");
    let axes = vec![
        Axis { key: "model.elements".into(), values: vec!["1".into(), "2".into()] },
        Axis::parse("controller.kd=0.2,0.4").unwrap(),
    ];
    assert_eq!(grid(&axes).unwrap().len(), 4);
    let full = to_csv(&run_sweep(&file, &axes, None, 2, None, &Default::default(), &|| {}).unwrap());
    let shards: Vec<(String, String)> = (0..3)
        .map(|i| {
            (
                format!("shard{i}"),
                to_csv(&run_sweep(&file, &axes, Some((i, 3)), 1, None, &Default::default(), &|| {}).unwrap()),
            )
        })
        .collect();
    assert_eq!(merge(&shards).unwrap(), full);
    let twice = vec![shards[0].clone(), shards[0].clone()];
    assert!(merge(&twice).unwrap_err().to_string().contains("appears in two tables"));
}

/// A URDF scenario cannot take --elements: a clear error for every point.
#[test]
fn elements_need_a_beam_model() {
    let file = root().join("scenarios/hub-pd.toml");
    let axes = vec![Axis { key: "model.elements".into(), values: vec!["4".into()] }];
    let rows = run_sweep(Path::new(&file), &axes, None, 1, None, &Default::default(), &|| {}).unwrap();
    assert!(
        rows[0].error.as_deref().unwrap().contains("`model.elements` needs a scenario whose [model] is `beam"),
        "{:?}",
        rows[0].error
    );
}

/// Monte Carlo draws: within +-PCT of the base, the same for the same seed and run, different for
/// another seed; quartiles by linear interpolation; a key the scenario does not set is refused.
#[test]
fn monte_carlo_draws_and_distributions() {
    use flexlink::studies::monte_carlo::{distribution, monte_carlo, Jitter};
    use flexlink::studies::sweep::Row;
    let base = "[controller]\nkind = \"pid\"\nkp = 6.0\nkd = 0.4\n";
    let j = vec![Jitter::parse("controller.kp=2").unwrap(), Jitter::parse("controller.kd=10").unwrap()];
    let a = monte_carlo(base, grid(&[]).unwrap(), &j, 50, 7).unwrap();
    let b = monte_carlo(base, grid(&[]).unwrap(), &j, 50, 7).unwrap();
    let c = monte_carlo(base, grid(&[]).unwrap(), &j, 50, 8).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(a.len(), 50);
    for p in &a {
        let kp: f64 = p.overrides[0].value_text().parse().unwrap();
        let kd: f64 = p.overrides[1].value_text().parse().unwrap();
        assert!((kp / 6.0 - 1.0).abs() <= 0.02 && (kd / 0.4 - 1.0).abs() <= 0.10, "{kp} {kd}");
    }
    let err = monte_carlo(base, grid(&[]).unwrap(), &[Jitter::parse("controller.ki=5").unwrap()], 4, 1)
        .unwrap_err()
        .to_string();
    assert!(err.contains("controller.ki") && err.contains("sets no number"), "{err}");
    // Quartiles of 1..=5: 1, 2, 3, 4, 5.
    let rows: Vec<Row> = (1..=5)
        .map(|k| Row {
            index: k,
            overrides: vec![],
            elements: Some(1),
            summary: Some(flexlink::closed_loop::metrics::Summary { itae: k as f64, ..Default::default() }),
            modes_hz: vec![],
            beam_hz: vec![],
            error: None,
        })
        .collect();
    let d = distribution(&rows, "itae").unwrap();
    assert_eq!((d.min, d.q1, d.median, d.q3, d.max), (1.0, 2.0, 3.0, 4.0, 5.0));
}

/// The same through the binary, as a batch scheduler runs it: shards 0/3 and 2/3 with `--shard I/N`
/// and shard 1 with `--shard slurm` from a job array's environment, each writing its own files
/// (table and manifest) into one folder; `sweep-merge FOLDER` equals the unsharded table byte for
/// byte; a missing shard, a shard given twice and a shard of another sweep are refused by name.
#[test]
fn shards_from_the_binary_merge_and_incomplete_sets_are_refused() {
    let (_scratch, file) = base_file("cli-shards");
    let dir = file.parent().unwrap().to_path_buf();
    let bin = env!("CARGO_BIN_EXE_flexlink");
    let sweep = |out: &Path, extra: &[&str], env: &[(&str, &str)]| {
        let o = std::process::Command::new(bin)
            .arg("sweep")
            .arg(&file)
            .args(["--elements", "1,2", "--set", "controller.kd=0.2,0.4", "--jobs", "1", "--out-dir"])
            .arg(out)
            .args(extra)
            .envs(env.iter().copied())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let merge = |args: &[&Path], out: &Path| {
        let mut c = std::process::Command::new(bin);
        c.arg("sweep-merge").args(args).arg("--out").arg(out);
        let o = c.output().unwrap();
        (o.status.success(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (full, shards) = (dir.join("full"), dir.join("shards"));
    sweep(&full, &[], &[]);
    sweep(&shards, &["--shard", "0/3"], &[]);
    sweep(&shards, &["--shard", "2/3"], &[]);
    let array = [("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_COUNT", "3"), ("SLURM_ARRAY_TASK_MIN", "0")];
    sweep(&shards, &["--shard", "slurm"], &array);
    for i in 0..3 {
        for ext in ["csv", "md", "json"] {
            assert!(shards.join(format!("sweep.shard-{i}-of-3.{ext}")).exists(), "shard {i} .{ext}");
        }
    }
    let merged = dir.join("merged.csv");
    let (ok, err) = merge(&[&shards], &merged);
    assert!(ok, "{err}");
    assert_eq!(std::fs::read(&merged).unwrap(), std::fs::read(full.join("sweep.csv")).unwrap());

    // Shard 1 missing.
    let partial = dir.join("partial");
    std::fs::create_dir_all(&partial).unwrap();
    for i in [0, 2] {
        for ext in ["csv", "json"] {
            let n = format!("sweep.shard-{i}-of-3.{ext}");
            std::fs::copy(shards.join(&n), partial.join(&n)).unwrap();
        }
    }
    let (ok, err) = merge(&[&partial], &dir.join("m1.csv"));
    assert!(!ok && err.contains("shard 1 of 3 missing"), "{err}");
    assert!(!dir.join("m1.csv").exists());
    // Shard 0 twice (a copy in another folder).
    let s0 = shards.join("sweep.shard-0-of-3.csv");
    let (ok, err) = merge(&[&shards, &partial.join("sweep.shard-0-of-3.csv")], &dir.join("m2.csv"));
    assert!(!ok && err.contains("shard 0 of 3 is given twice"), "{err}");
    // A shard of another sweep (other values) among them.
    let other = dir.join("other");
    sweep(&other, &["--shard", "1/3", "--set", "controller.kp=5"], &[]);
    let o1 = other.join("sweep.shard-1-of-3.csv");
    let (ok, err) = merge(&[&s0, &o1, &shards.join("sweep.shard-2-of-3.csv")], &dir.join("m3.csv"));
    assert!(!ok && err.contains("another sweep"), "{err}");
}

/// A sweep through the binary: the exit status, what it says, and whether it left a folder.
fn sweep_cli(file: &Path, out: &Path, args: &[&str]) -> (Option<i32>, String) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_flexlink"))
        .arg("sweep")
        .arg(file)
        .args(["--jobs", "1", "--out-dir"])
        .arg(out)
        .args(args)
        .output()
        .unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// Overrides are checked before the first run, with the error a scenario file would get: an
/// unknown key, a wrong type, a value out of range, `--elements` on a URDF scenario and a jittered
/// number that draws out of range each exit 1 naming the point and the key, and leave no folder.
#[test]
fn bad_overrides_are_refused_before_any_run() {
    let (_scratch, file) = base_file("bad-overrides");
    let dir = file.parent().unwrap().to_path_buf();
    let urdf = root().join("scenarios/paper-intelligent.toml");
    let with_kp = dir.join("with-kp.toml");
    std::fs::write(&with_kp, format!("{BASE}kp = 6.0\n")).unwrap();
    let cases: [(&Path, &[&str], &str); 5] = [
        (&file, &["--set", "controller.nokey=1,2"], "unknown field `nokey`"),
        (&file, &["--set", "controller.kp=abc"], "invalid type: string \"abc\", expected f64"),
        (&file, &["--set", "controller.kp=-1,6"], "`controller.kp`: must be finite and >= 0"),
        (&urdf, &["--elements", "1,2"], "`model.elements` needs a scenario whose [model] is `beam = {...}`"),
        (&with_kp, &["--runs", "8", "--jitter", "controller.kp=500"], "`controller.kp`: must be finite and >= 0"),
    ];
    for (i, (scenario, args, want)) in cases.iter().enumerate() {
        let out = dir.join(format!("out-{i}"));
        let (code, err) = sweep_cli(scenario, &out, args);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(err.contains("point ") && err.contains(want), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}: a sweep folder was left");
    }
}

/// A point that fails while running (here a gain that blows the hub up) is in the table with its
/// error, and makes the exit status 1; with `--allow-failed-points` the same sweep exits 0 and says
/// so. `sweep-merge` of a table with failed points follows the same rule.
#[test]
fn failed_points_make_the_exit_status_unless_they_are_the_result() {
    let (_scratch, file) = base_file("failed-points");
    let dir = file.parent().unwrap().to_path_buf();
    std::fs::write(
        &file,
        format!("{BASE}[physics]\nbackend = \"lumped\"\n[actuator]\nsaturation_u = 1e7\ndac_bits = 0\n"),
    )
    .unwrap();
    let args = ["--set", "controller.kp=6,1e7"];
    let (code, err) = sweep_cli(&file, &dir.join("a"), &args);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("1 of 2 points failed") && err.contains("error column"), "{err}");
    let table = std::fs::read_to_string(dir.join("a/sweep.csv")).unwrap();
    assert!(table.lines().nth(2).unwrap().contains("diverged"), "{table}");
    let (code, err) = sweep_cli(&file, &dir.join("b"), &[&args[..], &["--allow-failed-points"]].concat());
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("1 of 2 points failed") && err.contains("exit 0"), "{err}");
    let merge = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_flexlink"))
            .arg("sweep-merge")
            .arg(dir.join("a/sweep.csv"))
            .arg("--out")
            .arg(dir.join("merged.csv"))
            .args(["--force"])
            .args(extra)
            .output()
            .unwrap()
    };
    let m = merge(&[]);
    assert_eq!(m.status.code(), Some(1), "{}", String::from_utf8_lossy(&m.stderr));
    assert!(dir.join("merged.csv").exists(), "the merged table is written all the same");
    assert_eq!(merge(&["--allow-failed-points"]).status.code(), Some(0));
}

/// With standard error a file (a batch job's log), a sweep says how far it has got while it runs:
/// a line per finished point before the last one.
#[test]
fn a_sweep_logs_its_progress_when_stderr_is_not_a_terminal() {
    let (_scratch, file) = base_file("progress");
    let dir = file.parent().unwrap().to_path_buf();
    let (code, err) = sweep_cli(&file, &dir.join("out"), &["--set", "controller.kd=0.2,0.3,0.4,0.5"]);
    assert_eq!(code, Some(0), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.contains("points),")).collect();
    assert!(lines.iter().any(|l| l.contains("(1 of 4 points)")), "{err}");
    assert!(lines.len() >= 4, "{err}");
}
