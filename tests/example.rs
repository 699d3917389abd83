//! The Rust example of a user's own controller (`examples/own_controller.rs`) builds and runs: the
//! library's loop and the hand-stepped one give the same run, and the MCAP is written.

mod common;

#[path = "../examples/own_controller.rs"]
#[allow(dead_code)]
mod own_controller;

#[test]
fn the_own_controller_example_runs_both_ways() {
    let (_scratch, dir) = common::scratch("example");
    // The shipped hub-pd scenario on the lumped backend (the example's default runs the rapier chain).
    let root = common::root();
    let text = std::fs::read_to_string(root.join("scenarios/hub-pd.toml")).unwrap();
    let text =
        text.replace("../models/", &format!("{}/models/", root.display())) + "\n[physics]\nbackend = \"lumped\"\n";
    let scenario = dir.join("hub-pd-lumped.toml");
    std::fs::write(&scenario, text).unwrap();
    let (library, by_hand) = own_controller::run(&scenario, &dir).unwrap();
    assert_eq!(library.itae, by_hand.itae);
    assert_eq!(library.samples, by_hand.samples);
    assert!(library.itae.is_finite() && library.itae < 20.0, "{library:?}");
    assert!(dir.join("own-controller.mcap").exists());
}
