//! Bringing in a rig of one's own: its logs in its own layout (a header, its column names and
//! units), an open-loop experiment played through the actuator, a strain gauge recorded beside the
//! encoder. Every bad log is refused with the file, the line or column and the reason, and a run
//! that refuses writes nothing.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use flexlink::closed_loop::linear::linearize;
use flexlink::closed_loop::run::run;
use flexlink::closed_loop::run::Hooks;
use flexlink::closed_loop::runlog::RunLog;
use flexlink::io::runlog::read_run;
use flexlink::io::scenario_file::load;
use nalgebra::DVector;

fn flexlink() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flexlink"))
}

/// An open-loop scenario on the lumped default device (N = 8, 1% damping), its nonlinear parts
/// off (no friction, dead band, saturation to speak of or DAC), the DC motor's back-EMF on,
/// replaying `log` with the layout `layout` (TOML lines of `[log]`) and the sensors `sensors`.
fn scenario(dir: &Path, log: &str, layout: &str, sensors: &str) -> PathBuf {
    let text = format!(
        r#"duration_secs = 10.0
controller_precision = "f64"
[model]
beam = {{}}
elements = 8
damping_ratio = 0.01
[physics]
backend = "lumped"
[actuator]
drive = {{ kind = "dc-motor", resistance_ohm = 2.6, torque_constant_nm_per_a = 7.68e-3, back_emf_v_per_radps = 7.68e-3, gear_ratio = 70.0, motor_efficiency = 0.69, gear_efficiency = 0.9, rotor_inertia_kgm2 = 3.87e-7 }}
saturation_u = 1e6
dead_band_u = 0.0
dac_bits = 0
[actuator.friction]
viscous_nms_per_rad = 0.0
coulomb_nm = 0.0
stiction_nm = 0.0
{sensors}
[timing]
period_secs = 1e-3
replay_log = {log:?}
[log]
{layout}
[controller]
kind = "open-loop"
"#
    );
    let path = dir.join("rig.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// A log in a rig's own layout: milliseconds, degrees, volts, a square wave of `amp` volts.
fn foreign_log(dir: &Path, name: &str, rows: usize) -> PathBuf {
    let mut text = String::from("# a rig's own log\nt_ms,theta_deg,Vm\n");
    for k in 0..rows {
        let v = if (k / 250) % 2 == 0 { 0.2 } else { -0.2 };
        text += &format!("{},{},{v}\n", k, 0.001 * k as f64);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

const LAYOUT: &str = r#"time_s = { column = "t_ms", unit = "ms" }
hub_angle_rad = { column = "theta_deg", unit = "deg" }
command_u = { column = "Vm", unit = "V" }"#;

/// The layout maps the rig's names and units: times in ms become s, degrees radians, and a CSV
/// with flexlink's own names needs no layout at all.
#[test]
fn a_log_in_the_rigs_layout_is_read_in_flexlinks_units() {
    let (_g, d) = common::scratch("layout");
    let log = foreign_log(&d, "rig.csv", 10);
    let loaded = load(&scenario(&d, log.to_str().unwrap(), LAYOUT, "")).unwrap();
    let (_, l) = loaded.replayed_log.as_ref().unwrap();
    assert_eq!(l.time_s[3], 3e-3);
    assert!((l.hub_angle_rad[3] - 0.003f64.to_radians()).abs() < 1e-15);
    assert_eq!(l.command_u[0], 0.2);
    assert!(l.reference_rad.is_none() && l.tip_accel.is_none() && l.itae().is_none());
    let own = d.join("own.csv");
    std::fs::write(&own, "time_s hub_angle_rad command_u reference_rad\n0 0 1 0\n0.5 0.1 1 0.2\n").unwrap();
    let o = read_run(&own).unwrap();
    assert_eq!(o.hub_angle_rad, vec![0.0, 0.1]);
    assert_eq!(o.reference_rad, Some(vec![0.0, 0.2]));
    // The paper's 10-column log is read as it always was.
    let paper = read_run(&common::root().join("data/paper-logs/results_int.txt")).unwrap();
    assert!(paper.reference_rad.is_some() && paper.itae().unwrap() > 3.0);
}

/// Each bad log gets one error naming the file, the line (or the column) and the reason; the run
/// writes nothing, and a file that was there stays as it was.
#[test]
fn each_bad_log_is_refused_with_its_reason_and_nothing_is_written() {
    let (_g, d) = common::scratch("bad-logs");
    let good = "# a rig's own log\nt_ms,theta_deg,Vm\n0,0,0.2\n1,0.1,0.2\n2,0.2,0.2\n";
    let cases: [(&str, String, &str, &str); 7] = [
        ("missing.csv", good.replace("Vm", "Volts"), LAYOUT, "missing.csv:2: no column `Vm`"),
        (
            "text.csv",
            good.replace("1,0.1,0.2", "1,abc,0.2"),
            LAYOUT,
            "text.csv:4: column `theta_deg`: \"abc\" is not a number",
        ),
        ("time.csv", good.replace("2,0.2,0.2", "1,0.2,0.2"), LAYOUT, "time.csv:5: time 0.001 does not increase"),
        (
            "nan.csv",
            good.replace("1,0.1,0.2", "1,NaN,0.2"),
            LAYOUT,
            "nan.csv:4: column `theta_deg`: NaN is NaN or infinite",
        ),
        ("inf.csv", good.replace("1,0.1,0.2", "1,0.1,inf"), LAYOUT, "inf.csv:4: column `Vm`: inf is NaN or infinite"),
        ("empty.csv", String::new(), LAYOUT, "empty.csv: no samples: the file is empty"),
        (
            "unit.csv",
            good.to_string(),
            r#"hub_angle_rad = { column = "theta_deg", unit = "furlong" }"#,
            "`log.hub_angle_rad.unit`: \"furlong\" is not a unit of this column (known: rad, mrad, deg, rev)",
        ),
    ];
    let kept = d.join("kept.csv");
    std::fs::write(&kept, "what was there\n").unwrap();
    for (name, text, layout, want) in cases {
        let log = d.join(name);
        std::fs::write(&log, text).unwrap();
        let sc = scenario(&d, log.to_str().unwrap(), layout, "");
        let mcap = d.join("out.mcap");
        let out = flexlink()
            .arg("run")
            .arg(&sc)
            .arg("--out")
            .arg(&mcap)
            .arg("--csv")
            .arg(&kept)
            .arg("--force")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert!(err.contains(want) && !err.contains("panicked"), "{name}: {err}");
        assert_eq!(err.lines().filter(|l| l.starts_with("error")).count(), 1, "{name}: {err}");
        assert!(!mcap.exists(), "{name}: an MCAP was written");
        assert_eq!(std::fs::read_to_string(&kept).unwrap(), "what was there\n", "{name}: the CSV was touched");
        let leftovers: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().contains(".partial-"))
            .collect();
        assert!(leftovers.is_empty(), "{name}: {leftovers:?}");
    }
}

/// The open-loop experiment on the lumped backend is the discrete linear model driven by the
/// logged command held from each sample to the next: hub angle and tip deflection at every sample
/// within 1e-9 of their largest value (the nonlinear parts off; `tests/linear.rs` shows the same
/// for a command stepped by hand).
#[test]
fn the_open_loop_run_is_the_discrete_linear_model_driven_by_the_log() {
    let (_g, d) = common::scratch("open-loop");
    let log = foreign_log(&d, "square.csv", 2000);
    let loaded = load(&scenario(&d, log.to_str().unwrap(), LAYOUT, "")).unwrap();
    let m = linearize(&loaded).unwrap();
    let dm = &m.discrete;
    let (_, l) = loaded.replayed_log.clone().unwrap();
    #[derive(Default)]
    struct Truth(Vec<[f64; 2]>);
    impl flexlink::closed_loop::sample::Recorder for Truth {
        fn record(
            &mut self,
            s: &flexlink::closed_loop::sample::LoopSample,
        ) -> Result<(), flexlink::closed_loop::sample::RecordError> {
            self.0.push([s.truth.q[0], s.truth.tip.deflection_m]);
            Ok(())
        }
    }
    let mut truth = Truth::default();
    run(&loaded, &mut [&mut truth], Hooks::default()).unwrap();
    assert_eq!(truth.0.len(), l.len());
    let mut x = DVector::zeros(dm.a.nrows());
    let (mut worst, mut scale) = ([0.0f64; 2], [0.0f64; 2]);
    for (k, got) in truth.0.iter().enumerate() {
        let y = &dm.c * &x;
        for i in 0..2 {
            worst[i] = worst[i].max((got[i] - y[i]).abs());
            scale[i] = scale[i].max(y[i].abs());
        }
        x = &dm.a * &x + &dm.b * DVector::from_vec(vec![l.command_u[k], 0.0]);
    }
    for i in 0..2 {
        assert!(scale[i] > 0.0 && worst[i] <= 1e-9 * scale[i], "{}: {:e} of {:e}", m.outputs[i], worst[i], scale[i]);
    }
}

/// A strain gauge is recorded as the CSV's eleventh column and read back; without one the CSV is
/// the paper's ten columns.
#[test]
fn the_strain_gauge_is_recorded_and_read_back() {
    let (_g, d) = common::scratch("gauge");
    let log = foreign_log(&d, "square.csv", 500);
    let gauge = "[sensors.deflection]\nnoise_rad = 0.0\nresolution_rad = 0.0\nrate_hz = 1000.0";
    let sc = scenario(&d, log.to_str().unwrap(), LAYOUT, gauge);
    let csv = d.join("gauge.csv");
    let out = flexlink().arg("run").arg(&sc).arg("--no-mcap").arg("--csv").arg(&csv).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.lines().next().unwrap().ends_with(",u,link_deflection_rad"));
    let back: RunLog = read_run(&csv).unwrap();
    let n = back.len();
    let alpha = back.link_deflection_rad.expect("the gauge's column");
    assert_eq!(alpha.len(), n);
    // The square wave's steps bend the link: the gauge moves, and reads the tip's angle from the hub.
    let peak = alpha.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(peak > 1e-4 && peak < 0.2, "{peak}");
}

/// A rig that logs a ROS 2 bag: the hub angle from a `sensor_msgs/msg/JointState`, the command
/// from a `std_msgs/msg/Float64`, the topics named in `[log.ros2]`. flexlink's own ROS 2 profile is
/// such a bag (its messages checked against ROS 2's own definitions by `mcap-ros2-support` in CI):
/// read back, its commands are the run's to the bit and its hub angle the true one, within the
/// encoder's resolution of the angle the controller used.
#[test]
fn a_ros2_bag_is_read_by_its_topics() {
    use flexlink::closed_loop::runlog::{LogLayout, Ros2Topics};
    let (_g, d) = common::scratch("ros2-bag");
    let (bag, csv) = (d.join("run.mcap"), d.join("run.csv"));
    let sc = common::root().join("scenarios/hub-pd.toml");
    let out = flexlink()
        .arg("run")
        .arg(&sc)
        .args(["--set", "physics.backend=\"lumped\"", "--set", "duration_secs=2", "--profile", "ros2", "--out"])
        .arg(&bag)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let topics = Ros2Topics { command: "/controller/command".into(), ..Ros2Topics::default() };
    let layout = LogLayout { ros2: Some(topics.clone()), ..LogLayout::default() };
    let got = flexlink::io::runlog::read_run_with(&bag, &layout).unwrap();
    let run = read_run(&csv).unwrap();
    assert_eq!(got.len(), run.len());
    assert_eq!(got.command_u, run.command_u);
    let lsb = std::f64::consts::TAU / 4096.0;
    for i in 0..run.len() {
        // The CSV writes times to the microsecond.
        assert!((got.time_s[i] - run.time_s[i]).abs() <= 5e-7 + 1e-12, "{i}");
        assert!((got.hub_angle_rad[i] - run.hub_angle_rad[i]).abs() <= lsb + 1e-12, "{i}");
    }
    // A joint the bag does not have is named with those it has.
    let wrong = LogLayout { ros2: Some(Ros2Topics { joint: "shoulder".into(), ..topics }), ..LogLayout::default() };
    let e = flexlink::io::runlog::read_run_with(&bag, &wrong).unwrap_err().to_string();
    assert!(
        e.contains("run.mcap") && e.contains("topic /joint_states: no joint `shoulder` (it names: hub_joint"),
        "{e}"
    );
}
