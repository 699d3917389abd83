//! URDF: generate -> load round trips, and every model the simulator cannot honour is refused with
//! its own clear error.

use std::path::Path;

use flexlink::plant::beam::{BeamSpec, Damping, Layout};
use flexlink::plant::model::LinkModel;
use flexlink::plant::urdf::{load_urdf, parse_urdf, write_urdf, ModelError};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
}

fn assert_same(a: &LinkModel, b: &LinkModel) {
    assert_eq!(a.bodies.len(), b.bodies.len());
    for (x, y) in a.bodies.iter().zip(&b.bodies) {
        assert_eq!(x.name, y.name);
        assert!(close(x.mass.mass_kg, y.mass.mass_kg), "{} mass", x.name);
        for k in 0..3 {
            assert!((x.mass.com_m[k] - y.mass.com_m[k]).abs() < 1e-15, "{} com", x.name);
            for l in 0..3 {
                assert!(
                    (x.mass.inertia_kgm2[k][l] - y.mass.inertia_kgm2[k][l]).abs() <= 1e-12 * x.mass.inertia_kgm2[2][2],
                    "{} inertia",
                    x.name
                );
            }
        }
        assert_eq!(x.visuals.len(), y.visuals.len());
    }
    for (x, y) in a.elastic.iter().zip(&b.elastic) {
        assert_eq!(x.name, y.name);
        assert!(close(x.stiffness_nm_per_rad, y.stiffness_nm_per_rad));
        assert!(close(x.damping_nms_per_rad, y.damping_nms_per_rad) || x.damping_nms_per_rad == y.damping_nms_per_rad);
        assert!((x.position_m[0] - y.position_m[0]).abs() < 1e-15);
    }
    assert_eq!(a.beam, b.beam);
    assert!((a.tip_m[0] - b.tip_m[0]).abs() < 1e-15);
}

/// Generate -> load gives the same masses, inertias, springs, damping and beam record, for
/// every layout, with a payload and damping; and write -> read -> write is byte-identical.
#[test]
fn generated_urdf_round_trips() {
    for layout in Layout::ALL {
        for n in [1, 3, 8] {
            let mut spec = BeamSpec { layout, damping: Damping::FirstModeRatio(0.01), ..BeamSpec::default_device(n) };
            spec.props.tip_mass_kg = 0.02;
            spec.props.tip_inertia_kgm2 = 1e-6;
            let model = spec.build().unwrap();
            let text = write_urdf(&model, "test");
            let loaded = parse_urdf(&text, "generated.urdf").unwrap();
            assert_same(&model, &loaded);
            assert_eq!(write_urdf(&loaded, "test"), text, "{layout:?} N={n}: second write differs");
        }
    }
}

/// The shipped models are what the generator writes for them today.
#[test]
fn shipped_models_are_current() {
    for n in [1, 4, 8, 16] {
        let path = format!("{}/models/steel-strip-n{n}.urdf", env!("CARGO_MANIFEST_DIR"));
        let shipped = load_urdf(Path::new(&path)).unwrap();
        // Shipped with 1% structural damping of the first free-hub mode (`--damping-ratio 0.01`).
        let spec = BeamSpec { damping: Damping::FirstModeRatio(0.01), ..BeamSpec::default_device(n) };
        assert_same(&spec.build().unwrap(), &shipped);
    }
}

/// A model turned as a whole (rpy = 0.7, 0.3, 0 on the hub joint, so the common axis is no longer z)
/// is rotated back into the plane frame: its lumped model is the original's.
#[test]
fn tilted_model_gives_the_same_lumped_model() {
    let model = BeamSpec::default_device(3).build().unwrap();
    let text = write_urdf(&model, "t");
    let tilted =
        text.replacen("<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>", "<origin xyz=\"0.1 -0.2 0.3\" rpy=\"0.7 0.3 0\"/>", 1);
    assert_ne!(tilted, text);
    let a = flexlink::plant::lumped::LumpedModel::from_model(&model);
    let b = flexlink::plant::lumped::LumpedModel::from_model(&parse_urdf(&tilted, "tilted.urdf").unwrap());
    assert!((&a.mass - &b.mass).abs().max() < 1e-12 * a.mass.abs().max(), "{} vs {}", a.mass, b.mass);
    assert_eq!(a.stiffness, b.stiffness);
}

/// The corpus of bad files under tests/bad_urdf: each gives its own error, naming the file
/// and the element.
#[test]
fn bad_urdfs_give_their_own_clear_errors() {
    let cases = [
        ("malformed.urdf", "malformed XML"),
        ("not_a_robot.urdf", "root element must be <robot>"),
        ("branching.urdf", "link \"hub\": the tree branches"),
        ("prismatic.urdf", "joint \"joint_1\": type Prismatic"),
        ("axis_mismatch.urdf", "joint \"joint_2\": turns about"),
        ("missing_spring.urdf", "joint \"joint_2\": elastic joint has no spring"),
        ("zero_mass.urdf", "link \"segment_1\": mass 0 kg must be > 0"),
        ("negative_mass.urdf", "link \"segment_1\": mass -0.03925 kg must be > 0"),
        ("inertia_not_pd.urdf", "link \"segment_1\": inertia tensor"),
        ("negative_stiffness.urdf", "joint \"joint_2\": spring stiffness -1.3333333333333333"),
        ("negative_damping.urdf", "joint \"joint_1\": damping -0.01"),
        ("non_finite.urdf", "joint \"joint_2\": <origin> has a non-finite number"),
        ("spring_not_a_number.urdf", "springStiffness \"stiff\" (line 32) is not a number"),
        ("no_hub.urdf", "there is no hub"),
        ("no_elastic_joint.urdf", "no elastic joint after the hub"),
    ];
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_urdf");
    let mut seen = std::collections::BTreeSet::new();
    for (file, want) in cases {
        let path = dir.join(file);
        let err = load_urdf(&path).expect_err(file).to_string();
        assert!(err.contains(file), "{file}: error does not name the file: {err}");
        assert!(err.contains(want), "{file}: expected {want:?} in {err:?}");
        assert!(seen.insert(err.clone()), "{file}: same message as another case");
    }
    // Every file in the corpus is covered.
    let files = std::fs::read_dir(&dir).unwrap().count();
    assert_eq!(files, cases.len());
    // Unreadable file.
    match load_urdf(&dir.join("does-not-exist.urdf")) {
        Err(ModelError::Io { file, .. }) => assert!(file.ends_with("does-not-exist.urdf")),
        other => panic!("{other:?}"),
    }
}
