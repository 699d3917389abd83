//! Closed-loop runs from scenario files: the paper's experiment, what the controller sees, sensor
//! statistics, stiction, MCAP output, and bad scenarios.

mod common;
use common::root;

use flexlink::io::staged::Existing;
use std::path::Path;

use flexlink::closed_loop::actuator::{Actuator, ActuatorParams};
use flexlink::closed_loop::metrics::Summary;
use flexlink::closed_loop::run::run;
use flexlink::closed_loop::run::Hooks;
use flexlink::closed_loop::sample::{LoopSample, Recorder};
use flexlink::closed_loop::scenario::Loaded;
use flexlink::closed_loop::sensors::{AccelParams, TimingParams};
use flexlink::io::scenario_file::{from_text, load};
use flexlink::plant::chain::ChainParams;
use flexlink::plant::lumped::LumpedModel;
use flexlink::plant::Plant;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn scenario(text: &str) -> Loaded {
    from_text(text, Path::new("test.toml"), &root()).unwrap_or_else(|e| panic!("{e}"))
}

fn summary(l: &Loaded) -> Summary {
    run(l, &mut [], Hooks::default()).unwrap().summary
}

/// Collects every sample.
#[derive(Default)]
struct Samples(Vec<LoopSample>);

impl Recorder for Samples {
    fn record(&mut self, s: &LoopSample) -> Result<(), flexlink::closed_loop::sample::RecordError> {
        self.0.push(s.clone());
        Ok(())
    }
}

const PD: &str = r#"
duration_secs = 4.0
[model]
urdf = "models/steel-strip-n4.urdf"
[controller]
kind = "pid"
"#;

/// The paper's two scenarios run on the default model (N = 8, 10 s). What the paper
/// reports (ITAE 3.44 intelligent vs 8.20 adaptive, hardware) does not come out with the published
/// gains on this plant: both land near 22, within 1% of each other (22.57 vs 22.50 at seed 1), so
/// the test pins what holds, not the paper's ordering: both runs finish, both track far worse than
/// the hub PD (ITAE 9.8), and both push the command past the drive's 3 V saturation. Why (the elastic
/// terms of the published surface feed the first link mode back positively; lambda = 1.3 rad/s is
/// too slow for a pi rad/s reference) is in docs/paper-experiment.md.
#[test]
fn paper_scenarios_run_on_the_default_model() {
    let i = summary(&load(&root().join("scenarios/paper-intelligent.toml")).unwrap());
    let a = summary(&load(&root().join("scenarios/paper-adaptive.toml")).unwrap());
    let pd = summary(&load(&root().join("scenarios/hub-pd.toml")).unwrap());
    for s in [&i, &a, &pd] {
        assert_eq!(s.samples, 12001);
        assert!(s.itae.is_finite() && s.itae > 0.0);
    }
    assert!((i.itae / a.itae - 1.0).abs() < 0.05, "intelligent {} adaptive {}", i.itae, a.itae);
    assert!(i.itae > 1.5 * pd.itae && a.itae > 1.5 * pd.itae, "{} {} vs PD {}", i.itae, a.itae, pd.itae);
    assert!(i.max_abs_u > 3.0 && a.max_abs_u > 3.0);
}

/// The controller sees only sensor outputs. With ideal sensors the PD run equals (within
/// 2% ITAE) the run with every imperfection removed by hand (no noise, no offset, a 2^24-count
/// encoder); with the published noise (99 ug/sqrt(Hz), 20 mg offset, 4096 counts) it still converges
/// (final error under 0.1 rad, ITAE within 15% of the ideal run).
#[test]
fn ideal_sensors_recover_the_noise_free_result_and_noise_still_converges() {
    let ideal = summary(&scenario(&format!("{PD}\n[sensors]\nideal = true\n")));
    let clean = summary(&scenario(&format!(
        "{PD}\n[sensors.encoder]\ncounts_per_rev = 16777216\n[sensors.accel]\nnoise_density_ug_per_sqrt_hz = 0.0\noffset_g = 0.0\nrange_g = 8\n"
    )));
    let noisy = summary(&scenario(PD));
    assert!((clean.itae / ideal.itae - 1.0).abs() < 0.02, "clean {} vs ideal {}", clean.itae, ideal.itae);
    assert!(noisy.final_error_rad.abs() < 0.1, "{noisy:?}");
    assert!((noisy.itae / ideal.itae - 1.0).abs() < 0.15, "noisy {} vs ideal {}", noisy.itae, ideal.itae);
}

/// Accelerometer statistics against the configuration: at rest (true acceleration 0) the
/// mean reading is the 20 mg offset, the RMS noise is `99 ug/sqrt(Hz) * sqrt(800/2) = 1.98 mg`, and
/// readings are whole counts of 1/1024 g (2 g range).
#[test]
fn accelerometer_noise_offset_and_quantisation() {
    let p = AccelParams::default();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = 200_000;
    let g: Vec<f64> =
        (0..n).map(|_| p.counts_to_mps2(p.sample_counts(0.0, &mut rng)) / flexlink::closed_loop::sensors::G0).collect();
    let mean = g.iter().sum::<f64>() / n as f64;
    let rms = (g.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    assert!((mean - 0.02).abs() < 2e-5, "mean {mean}");
    // Rounding to 1/1024 g adds (1/1024)^2/12 of variance.
    let want = (p.noise_rms_g().powi(2) + (1.0f64 / 1024.0).powi(2) / 12.0).sqrt();
    assert!((rms / want - 1.0).abs() < 0.01, "rms {rms} vs {want}");
    assert!((p.noise_rms_g() - 1.98e-3).abs() < 1e-5);
    for x in &g {
        let counts = x * 1024.0;
        assert!((counts - counts.round()).abs() < 1e-9);
    }
    // Saturation at the range.
    assert_eq!(p.sample_counts(100.0, &mut rng), 2047);
    assert_eq!(p.sample_counts(-100.0, &mut rng), -2048);
}

/// In a run at 1.2 kHz the accelerometer value the controller sees changes at most 800
/// times a second (sample and hold), the encoder angle moves in steps of 2 pi / 4096, and jittered
/// periods are uniform within `period +- jitter` (mean 833 us, standard deviation `jitter / sqrt(3)`).
#[test]
fn hold_encoder_step_and_jitter_in_a_run() {
    let l = scenario(&format!("{PD}\n[timing]\njitter_secs = 2e-4\n"));
    let mut rec = Samples::default();
    run(&l, &mut [&mut rec], Hooks::default()).unwrap();
    let s = &rec.0;
    let changes = s.windows(2).filter(|w| w[0].sensors.tip_accel_mps2 != w[1].sensors.tip_accel_mps2).count();
    let secs = s.last().unwrap().t_secs;
    assert!(changes as f64 <= 800.0 * secs + 1.0, "{changes} changes in {secs} s");
    // A fresh sample can repeat the last count: with about 2 counts of noise RMS the difference of
    // two samples is zero one time in seven, and a saturated stretch repeats 2047 (measured: 2872 and
    // 2928 of 3200 with the two spring schemes).
    assert!(changes as f64 > 0.8 * 800.0 * secs, "the accelerometer barely updated: {changes}");
    let q = std::f64::consts::TAU / 4096.0;
    for x in s {
        let k = x.sensors.hub_angle_rad / q;
        assert!((k - k.round()).abs() < 1e-6);
        assert_eq!(x.sensors.encoder_count as f64, k.round());
    }
    let periods: Vec<f64> =
        s.windows(2).map(|w| (w[1].sensors.timestamp_us - w[0].sensors.timestamp_us) as f64 * 1e-6).collect();
    let mean = periods.iter().sum::<f64>() / periods.len() as f64;
    let sd = (periods.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / periods.len() as f64).sqrt();
    assert!((mean - 1.0 / 1200.0).abs() < 5e-6, "mean {mean}");
    assert!((sd / (2e-4 / 3f64.sqrt()) - 1.0).abs() < 0.05, "sd {sd}");
    assert!(periods.iter().all(|p| (p - 1.0 / 1200.0).abs() <= 2e-4 + 2e-6));
    // The jitter draws use the run's generator: same seed, same clock.
    let t = TimingParams { jitter_secs: 2e-4, ..TimingParams::default() };
    let mut a = ChaCha8Rng::seed_from_u64(5);
    let mut b = ChaCha8Rng::seed_from_u64(5);
    assert_eq!(t.next_period(&mut a), t.next_period(&mut b));
}

/// Stiction (0.05 N m at the hub by default): 0.3 V gives the SRV02-class drive
/// 0.128 * (0.3 - 0.1 dead band) = 0.026 N m, below break-away: the hub stays still for 1 s. 0.6 V
/// gives 0.064 N m, above it: the hub moves.
#[test]
fn stiction_holds_below_break_away_and_releases_above() {
    let model = flexlink::plant::beam::BeamSpec::default_device(4).build().unwrap();
    let mobility = LumpedModel::from_model(&model).mass.try_inverse().unwrap()[(0, 0)];
    for (volts, moves) in [(0.3, false), (0.6, true)] {
        let params = ActuatorParams { dac_bits: 0, ..ActuatorParams::default() };
        let mut act = Actuator::new(params, mobility);
        let mut plant = Plant::rapier(&model, ChainParams { dt_secs: 5e-4, ..ChainParams::default() }, 0.0).unwrap();
        for _ in 0..2000 {
            let out = act.step(volts, plant.hub_angle_rad(), plant.hub_rate_radps(), 5e-4);
            plant.step(out.hub_torque_nm, 5e-4, flexlink::plant::backend::StepStart::Forget);
        }
        let theta = plant.hub_angle_rad();
        if moves {
            assert!(theta > 0.05, "{volts} V: hub at {theta} rad");
        } else {
            assert!(theta.abs() < 1e-4, "{volts} V: the hub crept to {theta} rad");
        }
    }
}

fn messages(path: &Path) -> (mcap::Summary, Vec<(String, u64, serde_json::Value)>) {
    let data = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&data).unwrap().expect("summary section");
    let mut out = Vec::new();
    for m in
        mcap::MessageStream::new_with_options(&data, enumset::EnumSet::only(mcap::read::Options::ValidateChunkCrcs))
            .unwrap()
    {
        let m = m.unwrap();
        // JSON topics as values; Foxglove's protobuf topics decoded by the SDK's own types.
        let v = match m.channel.message_encoding.as_str() {
            "json" => serde_json::from_slice(&m.data).unwrap(),
            "protobuf" => {
                use foxglove::Decode;
                match m.channel.topic.as_str() {
                    "/tf" => {
                        let tf = foxglove::messages::FrameTransforms::decode(&m.data[..]).unwrap();
                        serde_json::json!({ "transforms": tf.transforms.len() })
                    }
                    "/scene" => {
                        let s = foxglove::messages::SceneUpdate::decode(&m.data[..]).unwrap();
                        serde_json::json!({ "entities": s.entities.len() })
                    }
                    t => panic!("unexpected protobuf topic {t}"),
                }
            }
            e => panic!("unexpected encoding {e}"),
        };
        out.push((m.channel.topic.clone(), m.log_time, v));
    }
    (summary, out)
}

fn run_to_mcap(text: &str, path: &Path) -> Summary {
    let l = scenario(text);
    let info = flexlink::io::mcap::RunInfo::of(&l, "test.toml");
    let mut rec = flexlink::io::mcap::McapRecorder::create(path, Existing::Replace, &l.model, &info, 60.0).unwrap();
    let s = run(&l, &mut [&mut rec], Hooks::default()).unwrap().summary;
    rec.finish().unwrap();
    s
}

/// The MCAP reads back with the mcap crate (chunk CRCs checked): every topic with its
/// schema, one message per control sample on the scalar topics and 60 Hz on the 3D ones, log times
/// monotonic, values equal to the summary; same seed, same bytes; another seed changes the noise and
/// nothing else (same reference, same clock, different accelerometer samples).
#[test]
fn mcap_reads_back_and_is_reproducible() {
    let (_scratch, dir) = common::scratch("mcap");
    let text = PD.replacen("duration_secs = 4.0", "duration_secs = 2.0", 1);
    let a = dir.join("a.mcap");
    let s = run_to_mcap(&text, &a);
    let (summary, msgs) = messages(&a);
    let topics: std::collections::BTreeSet<_> = summary.channels.values().map(|c| c.topic.clone()).collect();
    for t in flexlink::io::topics::TOPICS {
        assert!(topics.contains(t), "missing {t}");
    }
    for c in summary.channels.values() {
        let schema = c.schema.as_ref().expect("schema");
        if c.topic == "/tf" || c.topic == "/scene" {
            // Foxglove's messages with the SDK's schemas: protobuf, a FileDescriptorSet.
            assert_eq!(c.message_encoding, "protobuf");
            assert_eq!(schema.encoding, "protobuf");
            let want = if c.topic == "/tf" { "foxglove.FrameTransforms" } else { "foxglove.SceneUpdate" };
            assert_eq!(schema.name, want);
            assert!(schema.data.len() > 1000, "{} bytes: the SDK's full descriptor", schema.data.len());
        } else {
            assert_eq!(schema.encoding, "jsonschema");
            assert_eq!(c.message_encoding, "json");
            let _: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        }
    }
    let count = |t: &str| msgs.iter().filter(|m| m.0 == t).count() as u64;
    for t in ["/reference", "/state", "/sensors", "/control", "/actuator"] {
        assert_eq!(count(t), s.samples, "{t}");
    }
    // 60 Hz on a fixed grid over 2 s: 120 or 121 frames (the last grid point falls at 2 s).
    assert!((120..=121).contains(&count("/tf")), "{}", count("/tf"));
    assert_eq!(count("/scene"), count("/tf"));
    // One frame and one entity per body (the hub and every segment), in every 3D message.
    let bodies = scenario(&text).model.bodies.len() as u64;
    for m in msgs.iter().filter(|m| m.0 == "/tf" || m.0 == "/scene") {
        let n = m.2["transforms"].as_u64().or(m.2["entities"].as_u64());
        assert_eq!(n, Some(bodies), "{}", m.0);
    }
    assert!(msgs.windows(2).all(|w| w[0].1 <= w[1].1), "log time must not go back");
    // Values: max |u| and ITAE recomputed from the file equal the summary.
    let u_max = msgs.iter().filter(|m| m.0 == "/control").map(|m| m.2["u"].as_f64().unwrap().abs()).fold(0.0, f64::max);
    assert_eq!(u_max, s.max_abs_u);
    let mut itae = 0.0;
    let (mut last_t, mut last_e) = (None::<f64>, 0.0f64);
    let refs: Vec<_> = msgs.iter().filter(|m| m.0 == "/reference").collect();
    let states: Vec<_> = msgs.iter().filter(|m| m.0 == "/state").collect();
    for (r, st) in refs.iter().zip(&states) {
        let t = r.1 as f64 * 1e-9;
        let e = r.2["theta_d_rad"].as_f64().unwrap() - st.2["hub_angle_rad"].as_f64().unwrap();
        if let Some(tp) = last_t {
            itae += 0.5 * (t - tp) * (tp * last_e.abs() + t * e.abs());
        }
        last_t = Some(t);
        last_e = e;
    }
    assert!((itae / s.itae - 1.0).abs() < 1e-6, "{itae} vs {}", s.itae);
    model_as_run_is_attached(&a, &summary, &text);

    // Same seed: the same bytes.
    let b = dir.join("b.mcap");
    run_to_mcap(&text, &b);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // Another seed: the noise differs, the reference and the clock do not.
    let c = dir.join("c.mcap");
    run_to_mcap(&format!("seed = 2\n{text}"), &c);
    let (_, other) = messages(&c);
    let pick = |v: &[(String, u64, serde_json::Value)], t: &str| -> Vec<(u64, serde_json::Value)> {
        v.iter().filter(|m| m.0 == t).map(|m| (m.1, m.2.clone())).collect()
    };
    assert_eq!(pick(&msgs, "/reference"), pick(&other, "/reference"));
    let sa = pick(&msgs, "/sensors");
    let sc = pick(&other, "/sensors");
    assert_eq!(sa.iter().map(|m| m.0).collect::<Vec<_>>(), sc.iter().map(|m| m.0).collect::<Vec<_>>());
    let differing = sa.iter().zip(&sc).filter(|(x, y)| x.1["accel_counts"] != y.1["accel_counts"]).count();
    assert!(differing > sa.len() / 2, "the noise should differ: {differing} of {}", sa.len());
}

/// The MCAP's metadata and attachments: the scenario, its URDF, and the model as run, whose hub
/// carries the drive's reflected rotor on top of the URDF's (1.7e-3 kg m^2 for the default motor),
/// as the metadata says.
fn model_as_run_is_attached(path: &Path, summary: &mcap::Summary, text: &str) {
    assert_eq!(summary.attachment_indexes.len(), 3);
    assert_eq!(summary.metadata_indexes.len(), 1);
    let bytes = std::fs::read(path).unwrap();
    let attached = |name: &str| {
        let idx = summary.attachment_indexes.iter().find(|i| i.name == name).unwrap();
        let att = mcap::read::attachment(&bytes, idx).unwrap();
        String::from_utf8(att.data.into_owned()).unwrap()
    };
    let loaded = scenario(text);
    let hub = |name: &str| {
        flexlink::plant::urdf::parse_urdf(&attached(name), name).unwrap().bodies[0].mass.inertia_kgm2[2][2]
    };
    let (file_hub, run_hub) = (hub("model.urdf"), hub("model-as-run.urdf"));
    let added = loaded.hub_inertia_added_kgm2();
    assert!((added - 1.7e-3).abs() < 1e-4, "{added}");
    assert!((run_hub - file_hub - added).abs() < 1e-12);
    assert!((run_hub - loaded.model.bodies[0].mass.inertia_kgm2[2][2]).abs() < 1e-12);
    let meta = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(meta.metadata["hub_inertia_added_kgm2"].parse::<f64>().unwrap(), added);
}

/// The corpus of bad scenarios under tests/bad_scenarios: each gives its own error naming
/// the file and the key, the CLI exits non-zero without panicking, and no output file appears.
#[test]
fn bad_scenarios_give_their_own_clear_errors_and_no_output() {
    let cases = [
        // At the key's own line, though serde reports it at the tagged table's header.
        ("unknown_key.toml", "line 5, column 1\n  |\n5 | kp_gain = 3.0\n  | ^^^^^^^\nunknown field `kp_gain`, expected one of `kp`"),
        ("wrong_type.toml", "duration_secs"),
        ("negative_duration.toml", "`duration_secs`: -1 must be finite and > 0"),
        ("bad_range.toml", "line 6, column 11\n  |\n6 | range_g = 3\n  |           ^\ninvalid value: integer `3`, expected 2, 4 or 8"),
        ("odr_too_high.toml", "`sensors.accel.odr_hz`: 1600 exceeds"),
        ("nan_value.toml", "`controller.varphi`: must be finite"),
        ("missing_model.toml", "`model`: give `urdf"),
        ("both_models.toml", "`model`: give either `urdf` or `beam`, not both"),
        ("missing_urdf.toml", "does-not-exist.urdf: cannot read"),
        ("bad_controller_kind.toml", "unknown variant `fuzzy`"),
        ("bad_neuron_count.toml", "`controller.neuron_count`: 8 is not one of"),
        ("bad_stiction.toml", "`actuator.friction.stiction_nm`: 0.01 must be >= friction.coulomb_nm"),
        ("jitter_too_large.toml", "`timing.jitter_secs`: must be smaller than timing.period_secs"),
        ("bad_layout.toml", "unknown variant `zigzag`, expected one of `midpoint`, `naive`, `root-2ei`"),
        ("not_toml.toml", "TOML parse error"),
        ("bad_command_limit.toml", "unknown field `uper`, expected `lower` or `upper`"),
        ("empty_command_limit.toml", "`controller.u_limit`: needs `lower < upper`"),
        ("stall_too_often.toml", "`timing.stall_every_secs`: must be 0 (no stalls) or at least"),
        ("encoder_rate_absurd.toml", "`sensors.encoder.update_hz`: 100000000000000000000"),
        ("too_much_work.toml", "`physics.dt_max_secs`: with duration_secs = 100000 the scenario implies about 1.02e10 loop, sensor and physics events, above the limit of 1.00e9; if you mean it, raise `limits.max_events`"),
    ];
    let dir = root().join("tests/bad_scenarios");
    let mut seen = std::collections::BTreeSet::new();
    for (file, want) in cases {
        let err = load(&dir.join(file)).expect_err(file).to_string();
        assert!(err.contains(file), "{file}: error does not name the file: {err}");
        assert!(err.contains(want), "{file}: expected {want:?} in {err:?}");
        assert!(seen.insert(err), "{file}: same message as another case");
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), cases.len(), "every file in the corpus is covered");
    // Through the binary: exit 1, a clear message, no MCAP written.
    let (_scratch, out_dir) = common::scratch("bad");
    let out = out_dir.join("run.mcap");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_flexlink"))
        .arg("run")
        .arg(dir.join("bad_range.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.starts_with("error: ") && err.contains("range_g") && !err.contains("panicked"), "{err}");
    assert_eq!(std::fs::read_dir(&out_dir).unwrap().count(), 0, "no output, not even a partial one");
}

/// A runaway loop (a first-order drive of 1e4 N m per unit behind a PD with kp = 1e6) stops with an
/// error that names the time and suggests a smaller step, instead of writing nulls.
#[test]
fn divergence_is_a_clear_error() {
    let text = r#"
duration_secs = 2.0
[model]
urdf = "models/steel-strip-n4.urdf"
[actuator]
saturation_u = 1e9
dead_band_u = 0.0
dac_bits = 0
drive = { kind = "first-order", gamma_per_s = 1e4, gain_nm_per_u = 1e4 }
[controller]
kind = "pid"
kp = 1e6
kd = 0.0
"#;
    let err = run(&scenario(text), &mut [], Hooks::default()).expect_err("must diverge").to_string();
    assert!(err.contains("diverged at t = ") && err.contains("smaller physics.dt_max_secs"), "{err}");
}

/// The ITAE a log gives (`itae_measured`) is taken from the hub angle the controller used. With
/// ideal sensors, no input filter and an f64 controller that angle is the true one, so the two ITAEs
/// are equal to rounding. Behind a 65 ms first-order filter (the paper's rig, data/paper-logs/README.md)
/// the used angle lags the true one by the filter's phase, and each logged sample's angle is
/// the filter's output: the filter's recurrence over the sensor readings, recomputed here.
#[test]
fn measured_itae_and_the_log_use_the_angle_the_controller_used() {
    let plain = summary(&scenario(&format!("controller_precision = \"f64\"\n{PD}\n[sensors]\nideal = true\n")));
    assert!((plain.itae_measured / plain.itae - 1.0).abs() < 1e-9, "{} vs {}", plain.itae_measured, plain.itae);

    let l =
        scenario(&format!("controller_precision = \"f64\"\n{PD}\n[controller.estimator]\nhub_filter_secs = 0.065\n"));
    let mut s = Samples::default();
    let filtered = run(&l, &mut [&mut s], Hooks::default()).unwrap().summary;
    assert!((filtered.itae_measured / filtered.itae - 1.0).abs() > 0.01, "{filtered:?}");
    // The exact discretisation for a reading held over dt: y += (1 - exp(-dt / tau)) (x - y),
    // started at the first reading.
    let mut y = s.0[0].sensors.hub_angle_rad;
    for w in s.0.windows(2) {
        // The controller's sample time: whole microseconds between timestamps.
        let dt = (w[1].sensors.timestamp_us - w[0].sensors.timestamp_us) as f64 * 1e-6;
        y += (1.0 - (-dt / 0.065f64).exp()) * (w[1].sensors.hub_angle_rad - y);
        let used = w[1].command.terms.estimates.theta_rad;
        assert!((used - y).abs() < 1e-9, "t {}: used {used} vs filter {y}", w[1].t_secs);
    }
}

/// The two backends agree where the lumped model holds: a slow move (0.5 rad min-jerk in 1 s, the
/// link bending by a few mm) under hub PD, same actuator, sensors and seed. The rapier chain is
/// nonlinear and its spring integration adds numerical damping (about 0.25% of critical on mode 1
/// at the 0.5 ms step, beside the model's 1%), so they differ, slightly. Measured: hub angles 3.9e-5
/// rad RMS apart (0.008% of the move), tip deflections 1.8e-5 m RMS apart (0.8% of their 2.3 mm
/// RMS), ITAE 0.05% apart. Bounds: 0.1% of the move, 3% of the deflection, 0.5% of ITAE.
#[test]
fn rapier_and_lumped_backends_agree_on_a_small_move() {
    let text = |backend: &str| {
        format!(
            "duration_secs = 2.0\n[model]\nurdf = \"models/steel-strip-n4.urdf\"\n[physics]\nbackend = \"{backend}\"\n\
             [controller]\nkind = \"pid\"\n[reference]\nkind = \"min-jerk\"\nfrom_rad = 0.0\nto_rad = 0.5\n\
             start_secs = 0.1\nduration_secs = 1.0\n"
        )
    };
    let mut traces = Vec::new();
    for backend in ["rapier", "lumped"] {
        let mut s = Samples::default();
        let summary = run(&scenario(&text(backend)), &mut [&mut s], Hooks::default()).unwrap().summary;
        traces.push((summary, s.0));
    }
    let ((sr, tr), (sl, tl)) = (&traces[0], &traces[1]);
    let rms =
        (tr.iter().zip(tl).map(|(a, b)| (a.truth.q[0] - b.truth.q[0]).powi(2)).sum::<f64>() / tr.len() as f64).sqrt();
    let tip =
        (tr.iter().zip(tl).map(|(a, b)| (a.truth.tip.deflection_m - b.truth.tip.deflection_m).powi(2)).sum::<f64>()
            / tr.len() as f64)
            .sqrt();
    assert!((tr.last().unwrap().truth.q[0] - 0.5).abs() < 0.05, "the hub made the move");
    assert!(rms < 1e-3 * 0.5, "hub angles {rms} rad RMS apart");
    assert!(tip < 0.03 * sl.tip_deflection_rms_m, "tip deflections {tip} m RMS apart");
    assert!((sr.itae / sl.itae - 1.0).abs() < 5e-3, "ITAE {} vs {}", sr.itae, sl.itae);
}

/// Loop stalls (the paper's loop stalled for up to 12 ms, data/paper-logs/README.md): with a stall every
/// 50 ms on average of up to 12 ms, a period stalls with probability (1/1200) / 0.05 = 1/60, its
/// extra delay uniform on [0, 12 ms] (mean 6 ms, none beyond 12 ms); over 4 s that is about 70 of
/// some 4200 periods (binomial, 1 sigma about 8), checked within 4 sigma. Without stalls nothing is drawn: the run is unchanged.
#[test]
fn loop_stalls_follow_their_configuration() {
    let l = scenario(&format!("{PD}\n[timing]\nstall_every_secs = 0.05\nstall_max_secs = 0.012\n"));
    let mut rec = Samples::default();
    run(&l, &mut [&mut rec], Hooks::default()).unwrap();
    let period_us = 1e6 / 1200.0;
    let extra: Vec<f64> = rec
        .0
        .windows(2)
        .map(|w| (w[1].sensors.timestamp_us - w[0].sensors.timestamp_us) as f64 - period_us)
        .filter(|d| *d > 1.5)
        .collect();
    // One draw per period taken.
    let expected = (rec.0.len() - 1) as f64 / 60.0;
    assert!(
        (extra.len() as f64 - expected).abs() < 4.0 * expected.sqrt(),
        "{} stalls, expected {expected:.0}",
        extra.len()
    );
    assert!(extra.iter().all(|d| *d <= 12_000.0 + 1.5), "a stall beyond 12 ms");
    let mean = extra.iter().sum::<f64>() / extra.len() as f64;
    // Mean of a uniform on [0, 12 ms]: 6 ms, standard error 12/sqrt(12 n).
    assert!((mean - 6000.0).abs() < 4.0 * 12_000.0 / (12.0 * extra.len() as f64).sqrt(), "mean stall {mean} us");
    let plain = summary(&scenario(PD));
    let zero = summary(&scenario(&format!("{PD}\n[timing]\nstall_every_secs = 0.0\nstall_max_secs = 0.012\n")));
    assert_eq!(plain.itae, zero.itae);
}
