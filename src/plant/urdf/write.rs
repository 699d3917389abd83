//! Writing a link model as URDF.

use std::fmt::Write as _;

use super::FLEXLINK_NS;
use crate::plant::model::LinkModel;

fn fmt_f(v: f64) -> String {
    // Display prints the shortest string that parses back to the same f64.
    let s = format!("{v}");
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

fn fmt3(v: [f64; 3]) -> String {
    format!("{} {} {}", fmt_f(v[0]), fmt_f(v[1]), fmt_f(v[2]))
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Writes `model` as URDF text. `comment` (e.g. the command that generated it) goes in a header
/// comment. Frames: every link's frame sits at its joint, axes parallel to the plane frame.
pub fn write_urdf(model: &LinkModel, comment: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let safe_comment = comment.replace("--", "- -");
    let _ = writeln!(s, "<!-- {safe_comment} -->");
    let _ = writeln!(s, "<robot name=\"{}\" xmlns:flexlink=\"{FLEXLINK_NS}\">", model.name);
    if let Some(b) = &model.beam {
        let attrs: Vec<String> = b.fields().iter().map(|(k, v)| format!("{k}=\"{}\"", fmt_f(*v))).collect();
        let _ = writeln!(s, "  <flexlink:beam {}/>", attrs.join(" "));
    }
    let _ = writeln!(s, "  <link name=\"base\"/>");
    let mut parent = "base".to_string();
    let mut parent_origin = [0.0; 3];
    for (b, body) in model.bodies.iter().enumerate() {
        let origin = model.joint_position_m(b);
        let (jname, damping, spring) = if b == 0 {
            (&model.hub_joint.name, model.hub_joint.damping_nms_per_rad, None)
        } else {
            let j = &model.elastic[b - 1];
            (&j.name, j.damping_nms_per_rad, Some((j.stiffness_nm_per_rad, j.spring_reference_rad)))
        };
        let _ = writeln!(s, "  <joint name=\"{jname}\" type=\"continuous\">");
        let _ = writeln!(s, "    <parent link=\"{parent}\"/>");
        let _ = writeln!(s, "    <child link=\"{}\"/>", body.name);
        let _ = writeln!(s, "    <origin xyz=\"{}\" rpy=\"0 0 0\"/>", fmt3(sub(origin, parent_origin)));
        let _ = writeln!(s, "    <axis xyz=\"0 0 1\"/>");
        let _ = writeln!(s, "    <dynamics damping=\"{}\" friction=\"0\"/>", fmt_f(damping));
        let _ = writeln!(s, "  </joint>");
        if let Some((k, r)) = spring {
            let _ = writeln!(
                s,
                "  <gazebo reference=\"{jname}\">\n    <springStiffness>{}</springStiffness>\n    <springReference>{}</springReference>\n  </gazebo>",
                fmt_f(k),
                fmt_f(r)
            );
        }
        let m = &body.mass;
        let i = &m.inertia_kgm2;
        let _ = writeln!(s, "  <link name=\"{}\">", body.name);
        let _ = writeln!(s, "    <inertial>");
        let _ = writeln!(s, "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>", fmt3(sub(m.com_m, origin)));
        let _ = writeln!(s, "      <mass value=\"{}\"/>", fmt_f(m.mass_kg));
        let _ = writeln!(
            s,
            "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
            fmt_f(i[0][0]),
            fmt_f(i[0][1]),
            fmt_f(i[0][2]),
            fmt_f(i[1][1]),
            fmt_f(i[1][2]),
            fmt_f(i[2][2])
        );
        let _ = writeln!(s, "    </inertial>");
        for v in &body.visuals {
            let _ = writeln!(
                s,
                "    <visual>\n      <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n      <geometry><box size=\"{}\"/></geometry>\n    </visual>",
                fmt3(sub(v.center_m, origin)),
                fmt3(v.size_m)
            );
        }
        let _ = writeln!(s, "  </link>");
        parent = body.name.clone();
        parent_origin = origin;
    }
    let _ = writeln!(s, "  <joint name=\"tip_joint\" type=\"fixed\">");
    let _ = writeln!(s, "    <parent link=\"{parent}\"/>");
    let _ = writeln!(s, "    <child link=\"tip\"/>");
    let _ = writeln!(s, "    <origin xyz=\"{}\" rpy=\"0 0 0\"/>", fmt3(sub(model.tip_m, parent_origin)));
    let _ = writeln!(s, "  </joint>");
    let _ = writeln!(s, "  <link name=\"tip\"/>");
    let _ = writeln!(s, "</robot>");
    s
}
