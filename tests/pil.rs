//! Processor-in-the-loop: the controller crate's firmware (`controller/pil`, built here for
//! thumbv7em-none-eabihf) on QEMU's emulated Cortex-M4F (Debian's `qemu-system-arm`, which `.ci/run`
//! installs), driven by `flexlink run --pil`.
//!
//! The target's commands must equal the host's f32 build's bit for bit (no float on the path differs:
//! Rust does not fuse multiply-adds unless asked, `libm` is the same code on both, and the M4F's FPU
//! and QEMU's soft-float are IEEE 754 single precision), so a PIL run's CSV and metrics equal the
//! simulated run's exactly.

mod common;
use common::root;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn flexlink() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flexlink"))
}

/// The firmware image, built once per test binary (its own workspace and target folder); `None`
/// when `tools/test-all` found the target or QEMU missing and could not install them
/// (`FLEXLINK_PIL_SKIP` names what): the test then says it is skipped, and `tools/test-all` ends on
/// a line saying so. Without that variable a missing part fails the test with its reason.
fn image() -> Option<PathBuf> {
    if let Ok(missing) = std::env::var("FLEXLINK_PIL_SKIP") {
        eprintln!("skipped: the processor-in-the-loop test needs {missing}");
        return None;
    }
    static BUILT: OnceLock<PathBuf> = OnceLock::new();
    let image = BUILT.get_or_init(|| {
        // From its folder: its .cargo/config.toml names the target.
        let out = Command::new(env!("CARGO"))
            .args(["build", "--release", "--quiet"])
            .current_dir(root().join("controller/pil"))
            .output()
            .expect("cargo runs");
        assert!(
            out.status.success(),
            "the firmware did not build (controller/pil; its target is added by \
             `rustup target add thumbv7em-none-eabihf`):\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let qemu = Command::new("qemu-system-arm").arg("--version").output();
        assert!(
            qemu.is_ok_and(|o| o.status.success()),
            "qemu-system-arm does not run (Debian: apt-get install --no-install-recommends qemu-system-arm)"
        );
        root().join("target/pil/thumbv7em-none-eabihf/release/flexlink-pil")
    });
    Some(image.clone())
}

fn run(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = flexlink();
    c.args(args).current_dir(root());
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("flexlink runs")
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("--json prints JSON")
}

/// A 2-s run of each scenario on the target and in the simulator with the same f32 controller:
/// every command equal bit for bit (the host's own f32 build, run beside the target on the same
/// samples, counts differences: none), so the CSV logs are byte-identical and every metric equal.
#[test]
fn the_target_commands_what_the_host_build_does_bit_for_bit() {
    let Some(img) = image() else { return };
    for sc in ["paper-as-run-intelligent", "paper-as-run-adaptive", "hub-pd"] {
        let (_g, d) = common::scratch(&format!("pil-{sc}"));
        let file = format!("scenarios/{sc}.toml");
        let (pil_csv, sim_csv) = (d.join("pil.csv"), d.join("sim.csv"));
        let base = ["run", &file, "--set", "duration_secs=2", "--no-mcap", "--json", "--csv"];
        let mut pil_args = base.to_vec();
        let (p, i) = (pil_csv.to_str().unwrap(), img.to_str().unwrap());
        pil_args.extend([p, "--pil", "--pil-image", i]);
        let mut pil = json(&run(&pil_args, &[]));
        let mut sim_args = base.to_vec();
        sim_args.push(sim_csv.to_str().unwrap());
        let mut sim = json(&run(&sim_args, &[]));

        let report = pil.as_object_mut().unwrap().remove("pil").expect("a PIL run reports the target");
        let samples = report["samples"].as_u64().unwrap();
        assert!(samples > 1500, "{sc}: {samples} samples in 2 s");
        assert_eq!(report["host_mismatches"], 0, "{sc}: {report}");
        assert_eq!(report["reference_mismatches"], 0, "{sc}: {report}");
        assert_eq!(std::fs::read(&pil_csv).unwrap(), std::fs::read(&sim_csv).unwrap(), "{sc}: CSV logs differ");
        for v in [&mut pil, &mut sim] {
            let o = v.as_object_mut().unwrap();
            o.remove("wall_secs");
            o.remove("realtime_factor");
        }
        assert_eq!(pil, sim, "{sc}: metrics differ");

        // What the target measured of itself is there and plausible: a few thousand instructions
        // a step (the calibration 3.2 SysTick ticks per instruction at -icount shift=7 and 25 MHz),
        // a stack deeper than the main loop's frame, sections from the linker.
        let per = report["ticks_per_1000_nops"].as_f64().unwrap();
        assert!((3190.0..3220.0).contains(&per), "{sc}: {per} ticks per 1000 nops");
        let steps = report["far"]["steps"].as_u64().unwrap() + report["tracking"]["steps"].as_u64().unwrap();
        assert_eq!(steps, samples);
        for class in ["far", "tracking"] {
            let c = &report[class];
            if c["steps"].as_u64().unwrap() > 0 {
                let m = c["median_instructions"].as_f64().unwrap();
                assert!((500.0..50_000.0).contains(&m), "{sc} {class}: {m} instructions");
                assert!(c["median_reference_instructions"].as_f64().unwrap() < m);
            }
        }
        let (used, frame) =
            (report["stack_used_bytes"].as_u64().unwrap(), report["main_frame_bytes"].as_u64().unwrap());
        assert!(used > frame && used < report["stack_size_bytes"].as_u64().unwrap(), "{sc}: {report}");
        assert!(report["text_bytes"].as_u64().unwrap() > 10_000, "{sc}: {report}");
    }
}

fn scenario_args<'a>(img: &'a str, out: &'a [&'a str]) -> Vec<&'a str> {
    let mut v = vec!["run", "scenarios/hub-pd.toml", "--set", "duration_secs=2", "--pil", "--pil-image", img];
    v.extend(out);
    v
}

fn assert_no_outputs(d: &Path) {
    let left: Vec<_> = std::fs::read_dir(d).unwrap().flatten().map(|e| e.file_name()).collect();
    assert!(left.is_empty(), "outputs left behind: {left:?}");
}

/// Broken targets (a stand-in emulator, tests/pil/fake_target.py): a bad checksum, a frame of the
/// wrong kind, a non-finite command and an emulator that exits are each refused with an error
/// that says so, a non-zero exit and no output written.
#[test]
fn a_malformed_reply_is_refused() {
    let Some(img) = image() else { return };
    let fake = root().join("tests/pil/fake_target.py");
    for (mode, says) in [
        ("bad-checksum", "malformed reply from the target: the checksum does not match"),
        ("wrong-kind", "malformed reply from the target: unexpected frame kind 0x83"),
        ("nan-command", "malformed reply from the target: `u` is out of range"),
        ("exit", "the emulator exited mid-run (exit status: 3): fake target: gave up"),
    ] {
        let (_g, d) = common::scratch(&format!("pil-fake-{mode}"));
        let (mcap, csv) = (d.join("run.mcap"), d.join("run.csv"));
        let out = ["--out", mcap.to_str().unwrap(), "--csv", csv.to_str().unwrap()];
        let o = run(
            &scenario_args(img.to_str().unwrap(), &out),
            &[("FLEXLINK_QEMU", fake.to_str().unwrap()), ("FAKE_TARGET", mode)],
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{mode}: accepted");
        assert!(err.contains(says), "{mode}: {err}");
        assert!(!err.contains("panicked"), "{mode}: {err}");
        assert_no_outputs(&d);
    }
}

/// No emulator, no image, a double-precision controller: each a clear error naming what to do.
#[test]
fn what_is_missing_is_named() {
    let Some(img) = image() else { return };
    let o = run(
        &scenario_args(img.to_str().unwrap(), &["--no-mcap"]),
        &[("FLEXLINK_QEMU", "/nonexistent/qemu-system-arm")],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("install Debian's package `qemu-system-arm`"), "{err}");

    let o = run(&scenario_args("/nonexistent/flexlink-pil", &["--no-mcap"]), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("cd controller/pil && cargo build --release"), "{err}");

    let mut args = scenario_args(img.to_str().unwrap(), &["--no-mcap"]);
    args.extend(["--set", "controller_precision=\"f64\""]);
    let o = run(&args, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(err.contains("runs the controller in f32"), "{err}");
}

/// The emulator's process, once flexlink has started it.
fn emulator_of(pid: u32) -> Option<u32> {
    let children = std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children")).ok()?;
    children.split_whitespace().filter_map(|c| c.parse().ok()).next()
}

/// `flexlink run --pil` on the hub-PD scenario for 60 s with `extra` arguments, once its emulator
/// has started: the child and the emulator's process id.
// The caller waits on the child it gets back.
#[allow(clippy::zombie_processes)]
fn start_long_pil_run(img: &Path, extra: &[&std::ffi::OsStr]) -> (std::process::Child, u32) {
    let mut child = flexlink()
        .current_dir(root())
        .args(["run", "scenarios/hub-pd.toml", "--set", "duration_secs=60", "--pil", "--pil-image"])
        .arg(img)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t = Instant::now();
    loop {
        if let Some(q) = emulator_of(child.id()) {
            return (child, q);
        }
        if t.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("no emulator started");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Killing the emulator mid-run: a clear error, a non-zero exit, no partial output; and the
/// emulator of a run that is interrupted is gone afterwards.
#[test]
fn killing_the_emulator_mid_run_leaves_nothing() {
    let Some(img) = image() else { return };
    let (_g, d) = common::scratch("pil-kill");
    let (mcap, csv) = (d.join("run.mcap"), d.join("run.csv"));
    let (child, qemu) =
        start_long_pil_run(&img, &["--out".as_ref(), mcap.as_os_str(), "--csv".as_ref(), csv.as_os_str()]);
    // Let it run a while, then kill it.
    std::thread::sleep(Duration::from_millis(1500));
    assert!(Command::new("kill").args(["-KILL", &qemu.to_string()]).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("processor-in-the-loop: the emulator exited mid-run (signal: 9"), "{err}");
    assert_no_outputs(&d);

    // Ctrl-C (SIGINT to flexlink; the emulator, in its own process group, is stopped by flexlink).
    let (child, qemu) = start_long_pil_run(&img, &["--no-mcap".as_ref()]);
    std::thread::sleep(Duration::from_millis(1000));
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!Path::new(&format!("/proc/{qemu}")).exists(), "the emulator outlived the run");
}
