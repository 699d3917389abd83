//! Calibration recovers known plant parameters from logs that flexlink itself wrote (noise on),
//! and says which ones the logs cannot pin down.

use flexlink::closed_loop::run::run;
use flexlink::closed_loop::scenario::from_text;
use flexlink::io::csv::CsvRecorder;
use flexlink::studies::calibrate::{calibrate, CostKind, FitParam, Options, Target};

const RIG: &str = r#"
duration_secs = 4.0
seed = 5
[model]
beam = {}
elements = 2
damping_ratio = 0.01
[physics]
backend = "lumped"
[actuator]
drive = { kind = "dc-motor", resistance_ohm = 2.6, torque_constant_nm_per_a = 7.68e-3, back_emf_v_per_radps = 7.68e-3, gear_ratio = 70.0, motor_efficiency = 0.69, gear_efficiency = 0.9, rotor_inertia_kgm2 = 3.87e-7 }
[actuator.friction]
coulomb_nm = 0.03
stiction_nm = 0.06
viscous_nms_per_rad = 0.001
[controller]
kind = "pid"
"#;

/// Test 1. The true plant: R = 2.6 ohm, Coulomb friction 0.03 N m. Fitted closed loop from the middle of
/// their bounds, with a third parameter the logs cannot see (the accelerometer offset: the PD loop
/// never reads the accelerometer): R and Coulomb within 5% and identifiable, the offset flagged.
/// (Fitting the 1e-3 N m s/rad viscous term as well, it came back 55% high while its local
/// uncertainty said 7%: on a stick-slip cost the Hessian underestimates the Coulomb-viscous valley.
/// The note reports it; this test does not pretend otherwise.)
#[test]
fn calibration_recovers_known_parameters_and_flags_the_rest() {
    let dir = std::env::temp_dir().join(format!("flexlink-cal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scenario = dir.join("rig.toml");
    std::fs::write(&scenario, RIG).unwrap();
    let log = dir.join("log.csv");
    let loaded = from_text(RIG, &scenario, &dir).unwrap();
    let mut csv = CsvRecorder::create(&log, true).unwrap();
    run(&loaded, &mut [&mut csv], &mut |_| {}).unwrap();
    csv.finish().unwrap();

    let target = Target::load(&scenario, &log).unwrap();
    let fit = vec![
        FitParam::parse("actuator.drive.resistance_ohm=1.5..4.0").unwrap(),
        FitParam::parse("actuator.friction.coulomb_nm=0.01..0.05").unwrap(),
        FitParam::parse("sensors.accel.offset_g=0.0..0.05").unwrap(),
    ];
    let options = Options { cost: CostKind::ClosedLoop, draws: 0, ..Options::default() };
    let c = calibrate(&[target], &fit, &[], &options, &|_, _| {}).unwrap();
    let (r, coulomb) = (c.params[0].1, c.params[1].1);
    assert!((r / 2.6 - 1.0).abs() < 0.05, "R = {r}");
    assert!((coulomb / 0.03 - 1.0).abs() < 0.05, "Coulomb = {coulomb}");
    assert!(c.identifiable[0] && c.identifiable[1], "{:?}", c.identifiable);
    assert!(
        !c.identifiable[2],
        "the offset should not be identifiable: {:?} {:?}",
        c.identifiable, c.relative_uncertainty
    );
    assert!(c.targets[0].hub_angle_rms_rad < 2e-3, "{:?}", c.targets);
    // The least-determined combination is a unit vector over the parameters the cost feels; the
    // offset, which it does not feel (zero curvature), takes no part in it.
    let norm = c.weakest_combination.iter().map(|w| w * w).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() < 1e-9, "{:?}", c.weakest_combination);
    if c.curvature[2] == 0.0 {
        assert_eq!(c.weakest_combination[2], 0.0);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
