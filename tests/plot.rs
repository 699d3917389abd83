//! Plots and comparisons: files written and non-empty, their data ranges those of the run.

mod common;

use flexlink::io::staged::Existing;
use std::path::PathBuf;

use flexlink::closed_loop::run::run;
use flexlink::closed_loop::run::Hooks;
use flexlink::io::csv::CsvRecorder;
use flexlink::io::mcap::{McapRecorder, RunInfo};
use flexlink::io::plot::{run_figure, sweep_figure, write_svg};
use flexlink::io::runlog::{read_log, read_run};
use flexlink::io::scenario_file::from_text;
use flexlink::studies::compare::compare;

const PD: &str = r#"
duration_secs = 1.0
[model]
urdf = "models/steel-strip-n4.urdf"
[controller]
kind = "pid"
"#;

fn run_files(d: &std::path::Path) -> (PathBuf, PathBuf, f64) {
    let root = common::root();
    let l = from_text(PD, &root.join("pd.toml"), &root).unwrap();
    let (m, c) = (d.join("run.mcap"), d.join("run.csv"));
    let info = RunInfo::of(&l, "pd.toml");
    let mut rec = McapRecorder::create(&m, Existing::Replace, &l.model, &info, 60.0).unwrap();
    let mut csv = CsvRecorder::create(&c, Existing::Replace).unwrap();
    let s = run(&l, &mut [&mut rec, &mut csv], Hooks::default()).unwrap().summary;
    rec.finish().unwrap();
    csv.finish().unwrap();
    (m, c, s.max_abs_u)
}

/// The run figure's five time panels span exactly the run's data: time 0..1 s, the control
/// panel from min u to max u (max |u| is the summary's), the angle panel covering the reference.
#[test]
fn run_plot_is_written_and_spans_the_run() {
    let (_scratch, d) = common::scratch("plot-run");
    let (m, _, max_u) = run_files(&d);
    let log = read_run(&m).unwrap();
    let fig = run_figure(&log);
    let out = d.join("run.svg");
    let ranges = write_svg(&fig, &out, Existing::Refuse).unwrap();
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(svg.starts_with("<svg") && svg.len() > 10_000);
    assert_eq!(ranges.len(), 6);
    for r in &ranges[..5] {
        assert_eq!(r.0, (0.0, *log.t.last().unwrap()));
    }
    // The spectrum runs from one bin to below Nyquist (1.2 kHz loop: under 600 Hz).
    assert!(ranges[5].0 .0 > 0.0 && ranges[5].0 .1 < 600.0);
    let (umin, umax) = log.u.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &u| (a.min(u), b.max(u)));
    assert_eq!(ranges[4].1, (umin, umax));
    assert_eq!(umin.abs().max(umax.abs()), max_u);
    let thd = log.theta_d.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    assert!(ranges[0].1 .1 >= thd);
    // Refuses to overwrite, and PNG is refused with a clear reason.
    assert!(write_svg(&fig, &out, Existing::Refuse).unwrap_err().to_string().contains("--force"));
    assert!(write_svg(&fig, &d.join("run.png"), Existing::Refuse).unwrap_err().to_string().contains("only SVG"));
}

/// A sweep table plots metric vs N and frequency error vs N (log-log) over the table's N range.
#[test]
fn sweep_plot_spans_the_table() {
    let csv = "index,model.elements,elements,itae,iae,ise,max_abs_u,tip_deflection_rms_m,tip_accel_rms_mps2,final_error_rad,first_mode_energy_j,higher_mode_energy_j,f1_hz,f2_hz,f3_hz,beam_f1_hz,beam_f2_hz,beam_f3_hz,error\n\
0,2,2,3.0,1,1,1,1,1,1,1,1,5.5,29,,5.28,20.9,57.4,\n\
1,4,4,2.5,1,1,1,1,1,1,1,1,5.34,22,61.7,5.28,20.9,57.4,\n\
2,8,8,2.4,1,1,1,1,1,1,1,1,5.30,21.2,58.6,5.28,20.9,57.4,\n";
    let fig = sweep_figure(csv, &["itae"]).unwrap();
    let (_scratch, d) = common::scratch("plot-sweep");
    let ranges = write_svg(&fig, &d.join("s.svg"), Existing::Refuse).unwrap();
    assert_eq!(ranges[0], ((2.0, 8.0), (2.4, 3.0)));
    assert!(fig.panels[1].log);
    assert_eq!(ranges[1].0, (2.0, 8.0));
}

/// `compare`: a run against its own 10-column log gives the same ITAE and hub angles that differ by
/// less than 1e-5 rad (the log rounds time to 1 us, which moves the interpolation across encoder
/// steps of 1.5e-3 rad now and then); the log reader names the line of a bad row.
#[test]
fn compare_a_run_with_its_own_log() {
    let (_scratch, d) = common::scratch("plot-cmp");
    let (m, c, _) = run_files(&d);
    let (a, b) = (read_run(&m).unwrap(), read_run(&c).unwrap());
    let cmp = compare(&a, &b, "mcap", "csv").unwrap();
    assert!(cmp.hub_angle_rms_diff_rad < 1e-5, "{}", cmp.hub_angle_rms_diff_rad);
    assert!((cmp.itae_a / cmp.itae_b - 1.0).abs() < 1e-4, "{} vs {}", cmp.itae_a, cmp.itae_b);
    write_svg(&cmp.figure, &d.join("cmp.svg"), Existing::Refuse).unwrap();
    // One colour per run across every panel: every trace named after a run has that run's colour,
    // and the two runs' colours differ.
    let colour_of = |name: &str| -> Vec<Option<usize>> {
        cmp.figure.panels.iter().flat_map(|p| p.traces.iter()).filter(|t| t.name == name).map(|t| t.colour).collect()
    };
    let (ca, cb) = (colour_of("mcap"), colour_of("csv"));
    assert_eq!(ca.len(), 2);
    assert!(
        ca.iter().all(|c| c.is_some() && *c == ca[0]) && cb.iter().all(|c| c.is_some() && *c == cb[0]),
        "{ca:?} {cb:?}"
    );
    assert_ne!(ca[0], cb[0]);
    for (text, want) in [
        ("0,0,0,0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0,0,0\n", "log.csv:2: expected 10 columns, found 9"),
        ("0,0,0,0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0,0,0,NaN\n", "log.csv:2: a value is NaN"),
        ("0.2,0,0,0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0,0,0,0\n", "log.csv:2: time 0.1 does not increase"),
        ("0,0,0,0,0,0,0,0,0,0\n0.1,0,x,0,0,0,0,0,0,0\n", "log.csv:2: not a number"),
    ] {
        let e = read_log(text, "log.csv").unwrap_err().to_string();
        assert!(e.contains(want), "{e}");
    }
}
