//! The Foxglove layouts in `contrib/foxglove/` fit the runs they are for: every topic and message
//! path they name is in a run's MCAP of that profile (`flexlink.json` the default one,
//! `flexlink-ros2.json` the ROS 2 one), with the field it plots.

mod common;

use flexlink::closed_loop::run::{run, Hooks};
use flexlink::io::mcap::{McapRecorder, Profile, RunInfo};
use flexlink::io::scenario_file::from_text;
use flexlink::io::staged::Existing;

const PD: &str = r#"
duration_secs = 0.2
[model]
urdf = "models/steel-strip-n4.urdf"
[controller]
kind = "pid"
"#;

/// Topics (with their schema text and first message) of a short run in `profile`.
fn channels(profile: Profile, path: &std::path::Path) -> Vec<(String, String, Vec<u8>)> {
    let root = common::root();
    let l = from_text(PD, &root.join("pd.toml"), &root).unwrap();
    let info = RunInfo { profile, ..RunInfo::of(&l, "pd.toml") };
    let mut rec = McapRecorder::create(path, Existing::Replace, &l.model, &info, 60.0).unwrap();
    run(&l, &mut [&mut rec], Hooks::default()).unwrap();
    rec.finish().unwrap();
    let data = std::fs::read(path).unwrap();
    let mut out: Vec<(String, String, Vec<u8>)> = Vec::new();
    for m in mcap::MessageStream::new(&data).unwrap() {
        let m = m.unwrap();
        if !out.iter().any(|c| c.0 == m.channel.topic) {
            let schema =
                m.channel.schema.as_ref().map(|s| String::from_utf8_lossy(&s.data).into_owned()).unwrap_or_default();
            out.push((m.channel.topic.clone(), schema, m.data.to_vec()));
        }
    }
    out
}

/// `/topic.field[i]` as (topic, field).
fn split(path: &str) -> (&str, &str) {
    let dot = path.find('.').unwrap_or_else(|| panic!("{path}: no field"));
    let field = &path[dot + 1..];
    (&path[..dot], field.split('[').next().unwrap())
}

#[test]
fn the_foxglove_layouts_name_what_the_runs_hold() {
    let root = common::root();
    let (_scratch, dir) = common::scratch("layouts");
    for (file, profile) in [("flexlink.json", Profile::Foxglove), ("flexlink-ros2.json", Profile::Ros2)] {
        let layout: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(root.join("contrib/foxglove").join(file)).unwrap()).unwrap();
        let chans = channels(profile, &dir.join(format!("{file}.mcap")));
        let find =
            |topic: &str| chans.iter().find(|c| c.0 == topic).unwrap_or_else(|| panic!("{file}: no topic {topic}"));
        let mut plotted = 0;
        for (id, panel) in layout["configById"].as_object().unwrap() {
            if id.starts_with("Plot!") {
                for p in panel["paths"].as_array().unwrap() {
                    let (topic, field) = split(p["value"].as_str().unwrap());
                    let (_, schema, first) = find(topic);
                    match profile {
                        Profile::Foxglove => {
                            let v: serde_json::Value = serde_json::from_slice(first).unwrap();
                            assert!(
                                v.get(field).is_some_and(|x| x.is_number()),
                                "{file}: {topic} has no number {field}"
                            );
                        }
                        Profile::Ros2 => {
                            // The field in the message's own definition (its first section).
                            let own = schema.split("=====").next().unwrap();
                            assert!(
                                own.lines()
                                    .any(|l| l.split_whitespace().nth(1) == Some(field) && l.starts_with("float64")),
                                "{file}: {topic} has no float64 field {field}"
                            );
                        }
                    }
                    plotted += 1;
                }
            }
            if id.starts_with("3D!") {
                for topic in panel["topics"].as_object().unwrap().keys() {
                    find(topic);
                }
                for layer in panel["layers"].as_object().unwrap().values() {
                    if layer["sourceType"] == "topic" {
                        find(layer["topic"].as_str().unwrap());
                    }
                }
                assert_eq!(panel["followTf"], "world");
            }
        }
        assert!(plotted >= 5, "{file}: {plotted} paths");
        find("/tf");
    }
}
