//! Figures and comparisons: each written as SVG, PNG and PDF and read back by a reader flexlink did
//! not write (roxmltree, the png decoder, lopdf), at a journal's column width, their data ranges
//! those of the run, their tick labels short.

mod common;

use flexlink::io::staged::Existing;
use std::path::PathBuf;

use flexlink::closed_loop::metrics::Span;
use flexlink::closed_loop::run::run;
use flexlink::closed_loop::run::Hooks;
use flexlink::io::csv::CsvRecorder;
use flexlink::io::mcap::{McapRecorder, RunInfo};
use flexlink::io::plot::{histogram_figure, run_figure, sweep_figure, write, Figure, Mark, Scale, Width};
use flexlink::io::runlog::{read_log, read_run};
use flexlink::io::scenario_file::{from_text, load};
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
    let ranges = write(&fig, &out, Existing::Refuse).unwrap().ranges;
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(svg.starts_with("<svg") && svg.len() > 10_000);
    assert_eq!(ranges.len(), 6);
    for r in &ranges[..5] {
        assert_eq!(r.0, (0.0, *log.time_s.last().unwrap()));
    }
    // The spectrum runs from one bin to below Nyquist (1.2 kHz loop: under 600 Hz).
    assert!(ranges[5].0 .0 > 0.0 && ranges[5].0 .1 < 600.0);
    let (umin, umax) = log.command_u.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &u| (a.min(u), b.max(u)));
    assert_eq!(ranges[4].1, (umin, umax));
    assert_eq!(umin.abs().max(umax.abs()), max_u);
    let thd = log.reference_rad.as_deref().unwrap().iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    assert!(ranges[0].1 .1 >= thd);
    // Refuses to overwrite, and a format it does not write is refused with the ones it does.
    assert!(matches!(write(&fig, &out, Existing::Refuse), Err(flexlink::io::error::IoError::Exists { .. })));
    let e = write(&fig, &d.join("run.jpg"), Existing::Refuse).unwrap_err().to_string();
    assert!(e.contains("run.jpg") && e.contains(".svg, .png or .pdf"), "{e}");
    assert!(!d.join("run.jpg").exists());
    check_formats(&fig, &d, "run");
}

/// Every format of one figure, read back by readers flexlink did not write: the SVG parses as XML
/// and is a journal's column wide (8.5 cm single, 17 cm double), the PNG decodes at 300 dpi (1004
/// or 2008 px, its pHYs chunk saying so), the PDF has one page 241 or 482 pt wide with its text
/// embedded as a font. Every tick label is at most 8 characters (no `0.30000000000000004`).
fn check_formats(fig: &Figure, d: &std::path::Path, name: &str) {
    let (cm, px, pt) = match fig.width {
        Width::Single => ("8.50cm", 1004, 241.0),
        Width::Double => ("17.00cm", 2008, 482.0),
    };
    let svg_path = d.join(format!("{name}-f.svg"));
    let drawn = write(fig, &svg_path, Existing::Refuse).unwrap();
    assert!(!drawn.tick_labels.is_empty());
    for l in &drawn.tick_labels {
        assert!(l.chars().count() <= 8, "tick label {l:?}");
    }
    let text = std::fs::read_to_string(&svg_path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    assert_eq!(doc.root_element().attribute("width"), Some(cm));
    // Each tick label is in the SVG as text.
    for l in &drawn.tick_labels {
        assert!(text.contains(&format!(">{l}<")), "{l:?} not drawn");
    }

    let png_path = d.join(format!("{name}-f.png"));
    write(fig, &png_path, Existing::Refuse).unwrap();
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png_path).unwrap()));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    assert_eq!(info.width, px, "{cm} at 300 dpi");
    let dims = info.pixel_dims.expect("a pHYs chunk");
    assert_eq!((dims.xppu, dims.yppu, dims.unit), (11811, 11811, png::Unit::Meter));
    // Not blank: some pixels are dark (the axes and text).
    let mut reader = reader;
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).unwrap();
    let dark = buf[..frame.buffer_size()].iter().filter(|&&v| v < 64).count();
    assert!(dark > 10_000, "{dark} dark samples");

    let pdf_path = d.join(format!("{name}-f.pdf"));
    write(fig, &pdf_path, Existing::Refuse).unwrap();
    let pdf = lopdf::Document::load(&pdf_path).unwrap();
    let pages = pdf.get_pages();
    assert_eq!(pages.len(), 1);
    let page = pdf.get_object(*pages.values().next().unwrap()).unwrap().as_dict().unwrap();
    let media = page.get(b"MediaBox").unwrap().as_array().unwrap();
    let w = media[2].as_float().unwrap() - media[0].as_float().unwrap();
    assert!((w - pt).abs() < 0.5, "page width {w} pt");
    let fonts =
        pdf.objects.values().filter(|o| o.as_dict().is_ok_and(|d| d.has(b"FontFile2") || d.has(b"FontFile3"))).count();
    assert!(fonts >= 1, "no embedded font");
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
    let ranges = write(&fig, &d.join("s.svg"), Existing::Refuse).unwrap().ranges;
    assert_eq!(ranges[0], ((2.0, 8.0), (2.4, 3.0)));
    assert_eq!(fig.panels[0].x.scale, Scale::Log2);
    assert_eq!((fig.panels[1].x.scale, fig.panels[1].y.scale), (Scale::Log2, Scale::Log10));
    assert_eq!(ranges[1].0, (2.0, 8.0));
    check_formats(&fig, &d, "sweep");
}

/// A histogram of a Monte Carlo table: its counts add up to the table's rows, a mark is drawn at
/// its value with its label, and an unknown column is refused naming the ones there are.
#[test]
fn histogram_counts_every_row() {
    let mut csv = String::from("index,itae,error\n");
    for i in 0..50 {
        csv.push_str(&format!("{i},{},\n", 3.0 + 0.01 * f64::from(i)));
    }
    let mark = Mark { x: 3.44, label: "logged".into() };
    let fig = histogram_figure(&csv, "itae", 10, std::slice::from_ref(&mark)).unwrap();
    let bars = &fig.panels[0].traces[0];
    let total: f64 = bars.y.iter().sum();
    // The step outline holds each bin's count twice (its two top corners).
    assert_eq!(total, 100.0);
    assert_eq!(fig.panels[0].marks, vec![mark]);
    let (_scratch, d) = common::scratch("plot-hist");
    let text = {
        write(&fig, &d.join("h.svg"), Existing::Refuse).unwrap();
        std::fs::read_to_string(d.join("h.svg")).unwrap()
    };
    assert!(text.contains(">logged<"));
    check_formats(&fig, &d, "hist");
    let e = histogram_figure(&csv, "itea", 10, &[]).unwrap_err().to_string();
    assert!(e.contains("itea") && e.contains("itae"), "{e}");
}

/// `compare`: a run against its own 10-column log gives the same ITAE and hub angles that differ by
/// less than 1e-5 rad (the log rounds time to 1 us, which moves the interpolation across encoder
/// steps of 1.5e-3 rad now and then); the log reader names the line of a bad row.
#[test]
fn compare_a_run_with_its_own_log() {
    let (_scratch, d) = common::scratch("plot-cmp");
    let (m, c, _) = run_files(&d);
    let (a, b) = (read_run(&m).unwrap(), read_run(&c).unwrap());
    let cmp = compare(&a, &b, "mcap", "csv", Span::ALL).unwrap();
    assert!(cmp.hub_angle_rms_diff_rad < 1e-5, "{}", cmp.hub_angle_rms_diff_rad);
    assert!((cmp.itae_a.unwrap() / cmp.itae_b.unwrap() - 1.0).abs() < 1e-4, "{:?} vs {:?}", cmp.itae_a, cmp.itae_b);
    write(&cmp.figure, &d.join("cmp.svg"), Existing::Refuse).unwrap();
    check_formats(&cmp.figure, &d, "cmp");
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

/// The comparison a reader makes first, the two-inertia intelligent run against the authors' log:
/// every axis of every panel has at least 3 numeric tick labels, and the difference panel says which run is taken from which.
#[test]
fn the_comparison_with_the_log_has_a_scale_on_every_axis() {
    let (_scratch, d) = common::scratch("plot-cmp-log");
    let root = common::root();
    let l = load(&root.join("scenarios/paper-as-run-intelligent-two-inertia.toml")).unwrap();
    let c = d.join("ti.csv");
    let mut csv = CsvRecorder::create(&c, Existing::Replace).unwrap();
    run(&l, &mut [&mut csv], Hooks::default()).unwrap();
    csv.finish().unwrap();
    let (a, b) = (read_run(&c).unwrap(), read_run(&root.join("data/paper-logs/results_int.txt")).unwrap());
    let cmp = compare(&a, &b, "ti", "results_int", Span { from_secs: 4.0, to_secs: 10.0 }).unwrap();
    let svg = d.join("c.svg");
    let drawn = write(&cmp.figure, &svg, Existing::Refuse).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert_eq!(drawn.axis_ticks.len(), cmp.figure.panels.len());
    for (p, axes) in cmp.figure.panels.iter().zip(&drawn.axis_ticks) {
        for labels in axes {
            // A number, or a power of ten with a superscript exponent (`10⁻³`).
            let number = |l: &str| {
                let plain = l.replace('\u{2212}', "-");
                let power = l
                    .strip_prefix("10")
                    .filter(|e| !e.is_empty())
                    .map(|e| e.chars().all(|c| "⁻⁰¹²³⁴⁵⁶⁷⁸⁹".contains(c)));
                plain.parse::<f64>().is_ok() || power == Some(true)
            };
            let numeric = labels.iter().filter(|l| number(l)).count();
            assert!(numeric >= 3, "{}: {labels:?}", p.title);
            for l in labels {
                assert!(text.contains(&format!(">{l}<")), "{l:?} not drawn");
            }
        }
    }
    assert_eq!(cmp.figure.panels[1].y.label, "ti \u{2212} results_int (rad)");
    check_formats(&cmp.figure, &d, "cmp-log");
}
