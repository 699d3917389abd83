//! The one reader of logged runs, beside the writers: the paper's 10-column logs (CSV or whitespace
//! separated) and run MCAPs written by flexlink, both as a [`RunLog`]. Errors name the file and the
//! line. MCAP messages are read into the same message types the writer writes ([`super::topics`]).

use std::path::Path;

use super::error::{IoError, Result};

use super::topics::{ControlMsg, GaugeMsg, ReferenceMsg, StateMsg};
use crate::closed_loop::runlog::{LogColumn, LogLayout, Ros2Topics, RunLog, TipAccel, TruthColumns, LOG_COLUMNS};

/// Reads a run: an MCAP written by `flexlink run`, or a 10-column log (CSV or whitespace
/// separated: time, desired and actual angle, error, desired and estimated velocity, desired and
/// estimated acceleration, tip acceleration, control).
pub fn read_run(path: &Path) -> Result<RunLog> {
    read_run_with(path, &LogLayout::default())
}

/// [`read_run`] with a rig's layout of its columns (the scenario's `[log]`), for a log with a header.
pub fn read_run_with(path: &Path, layout: &LogLayout) -> Result<RunLog> {
    let data = std::fs::read(path).map_err(IoError::read(path))?;
    let file = path.display().to_string();
    if let Some(topics) = &layout.ros2 {
        if !data.starts_with(b"\x89MCAP") {
            return Err(IoError::content(
                file,
                None,
                "the scenario's `log.ros2` reads a ROS 2 bag (MCAP), and this is not one",
            ));
        }
        read_ros2_bag(&data, topics).map_err(|e| IoError::content(file, None, e.to_string()))
    } else if data.starts_with(b"\x89MCAP") {
        read_mcap(&data).map_err(|e| IoError::content(file, None, e.to_string()))
    } else {
        let text = std::str::from_utf8(&data)
            .map_err(|e| IoError::content(path.display().to_string(), None, format!("not text (UTF-8): {e}")))?;
        read_log_with(text, &path.display().to_string(), layout)
    }
}

/// The longest record, and the largest chunk uncompressed, a run MCAP is read with (or the file's
/// own size, if larger). The mcap crate's `MessageStream` (0.26) sets no such bound inside chunks:
/// a corrupt record length there makes it reserve that many bytes, and the failed allocation
/// aborts the process. flexlink writes 1 MiB chunks of messages under 2 KiB.
const RECORD_LIMIT_BYTES: usize = 1 << 28;

/// Every message of a run MCAP, in file order, as (topic, message encoding, log time, bytes):
/// the mcap crate's sans-io reader with a record-length limit, chunk CRCs checked before any of a
/// chunk's messages is handed out.
fn mcap_messages(data: &[u8], mut each: impl FnMut(&str, &str, u64, &[u8]) -> Result<()>) -> Result<()> {
    use mcap::records::Record;
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let options = LinearReaderOptions::default()
        .with_record_length_limit(data.len().max(RECORD_LIMIT_BYTES))
        .with_prevalidate_chunk_crcs(true);
    let mut reader = LinearReader::new_with_options(options);
    let mut channels: std::collections::HashMap<u16, (String, String)> = Default::default();
    let mut at = 0;
    while let Some(event) = reader.next_event() {
        match event? {
            LinearReadEvent::ReadRequest(n) => {
                let n = n.min(data.len() - at);
                reader.insert(n).copy_from_slice(&data[at..at + n]);
                reader.notify_read(n);
                at += n;
            }
            LinearReadEvent::Record { opcode, data: body } => match mcap::parse_record(opcode, body)? {
                Record::Channel(c) => {
                    channels.insert(c.id, (c.topic, c.message_encoding));
                }
                Record::Message { header, data } => {
                    let (topic, encoding) = channels.get(&header.channel_id).ok_or_else(|| {
                        IoError::content("the MCAP", None, "a message on a channel the file never announced")
                    })?;
                    each(topic, encoding, header.log_time, &data)?;
                }
                _ => {}
            },
        }
    }
    Ok(())
}

/// Reads a rig's ROS 2 bag (an MCAP with CDR messages) from its bytes: a sample at each joint
/// state of `topics.joint_states` (its `topics.joint`'s position), with the latest command (and
/// deflection) logged at or before it; samples before the first command are left out.
pub fn read_ros2_bag(data: &[u8], topics: &Ros2Topics) -> Result<RunLog> {
    // Every message first, then the samples: a command logged at the same time as a joint state
    // counts for it, whichever the bag wrote first.
    let (mut joints, mut commands, mut deflections) = (Vec::new(), Vec::<(u64, f64)>::new(), Vec::<(u64, f64)>::new());
    let bad = |topic: &str, what: &str| IoError::content(format!("topic {topic}"), None, what.to_string());
    mcap_messages(data, |topic, encoding, log_time, bytes| {
        let is = |t: &str| topic == t;
        if !(is(&topics.joint_states) || is(&topics.command) || topics.deflection.as_deref().is_some_and(is)) {
            return Ok(());
        }
        if encoding != "cdr" {
            return Err(bad(topic, &format!("messages in {encoding:?}, not CDR")));
        }
        let mut reader =
            super::ros2::CdrReader::new(bytes).ok_or_else(|| bad(topic, "not a little-endian CDR message"))?;
        if is(&topics.joint_states) {
            let (names, positions) =
                reader.joint_state().ok_or_else(|| bad(topic, "not a sensor_msgs/msg/JointState"))?;
            let Some(i) = names.iter().position(|n| *n == topics.joint) else {
                return Err(bad(topic, &format!("no joint `{}` (it names: {})", topics.joint, names.join(", "))));
            };
            joints.push((log_time, *positions.get(i).ok_or_else(|| bad(topic, "fewer positions than names"))?));
        } else {
            let v = reader.f64().ok_or_else(|| bad(topic, "not a std_msgs/msg/Float64"))?;
            if is(&topics.command) {
                commands.push((log_time, v))
            } else {
                deflections.push((log_time, v))
            }
        }
        Ok(())
    })?;
    for (topic, msgs) in [(&topics.joint_states, &joints), (&topics.command, &commands)] {
        if msgs.is_empty() {
            return Err(bad(topic, "no message on it"));
        }
    }
    // The latest value of `msgs` logged at or before `t` (ns), its cursor moved on.
    let held = |msgs: &[(u64, f64)], k: &mut usize, t: u64| -> Option<f64> {
        while *k < msgs.len() && msgs[*k].0 <= t {
            *k += 1;
        }
        (*k > 0).then(|| msgs[*k - 1].1)
    };
    let mut log = RunLog::default();
    let mut alpha = Vec::new();
    let (mut kc, mut kd) = (0, 0);
    for &(t_ns, theta) in &joints {
        let Some(u) = held(&commands, &mut kc, t_ns) else { continue };
        let t = t_ns as f64 * 1e-9;
        if log.time_s.last().is_some_and(|&last| t <= last) {
            return Err(bad(&topics.joint_states, &format!("time {t} does not increase")));
        }
        if !(theta.is_finite() && u.is_finite()) {
            return Err(bad(&topics.joint_states, &format!("a value at {t} s is NaN or infinite")));
        }
        log.time_s.push(t);
        log.hub_angle_rad.push(theta);
        log.command_u.push(u);
        if topics.deflection.is_some() {
            alpha.push(held(&deflections, &mut kd, t_ns).unwrap_or(0.0));
        }
    }
    if log.time_s.len() < 2 {
        return Err(IoError::content("the bag", None, "fewer than two samples with a command"));
    }
    log.link_deflection_rad = topics.deflection.as_ref().map(|_| alpha);
    Ok(log)
}

/// Reads a run MCAP from its bytes (CRCs checked): the loop's columns from its JSON topics.
pub fn read_mcap(data: &[u8]) -> Result<RunLog> {
    let mut log = RunLog::default();
    let mut truth = TruthColumns::default();
    let [mut reference, mut reference_radps, mut reference_radps2, mut rate_est, mut accel_est, mut tip, mut alpha]: [Vec<
        f64,
    >;
        7] = Default::default();
    mcap_messages(data, |topic, encoding, log_time, bytes| {
        // flexlink's own topics are JSON; the 3D ones (Foxglove's protobuf messages) are not read.
        if encoding != "json" {
            return Ok(());
        }
        let v: serde_json::Value = serde_json::from_slice(bytes)
            .map_err(|e| IoError::content(format!("the message on {topic}"), None, e.to_string()))?;
        match topic {
            "/reference" => {
                let m = ReferenceMsg::from_json(&v)?;
                log.time_s.push(log_time as f64 * 1e-9);
                reference.push(m.theta_d_rad);
                reference_radps.push(m.theta_d_dot_radps);
                reference_radps2.push(m.theta_d_ddot_radps2);
            }
            "/state" => {
                let m = StateMsg::from_json(&v)?;
                truth.hub_angle_rad.push(m.hub_angle_rad);
                truth.hub_rate_radps.push(m.hub_velocity_radps);
                truth.hub_accel_radps2.push(m.hub_acceleration_radps2);
                truth.tip_accel_mps2.push(m.tip_accel_tangential_mps2);
            }
            "/gauge" => {
                alpha.push(GaugeMsg::from_json(&v)?.link_deflection_rad);
            }
            "/control" => {
                // The angle and acceleration the controller used, as the 10-column log has them.
                let m = ControlMsg::from_json(&v)?;
                log.hub_angle_rad.push(m.est_theta_rad);
                tip.push(m.est_tip_accel_mps2);
                log.command_u.push(m.u);
                rate_est.push(m.est_theta_dot_radps);
                accel_est.push(m.est_theta_ddot_radps2);
            }
            _ => {}
        }
        Ok(())
    })?;
    let n = log.time_s.len();
    if n == 0 || [log.hub_angle_rad.len(), log.command_u.len(), truth.hub_angle_rad.len()].iter().any(|&l| l != n) {
        return Err(IoError::content(
            "the MCAP",
            None,
            "not a complete flexlink run MCAP (topics /reference, /state, /control)",
        ));
    }
    log.reference_rad = Some(reference);
    log.reference_radps = Some(reference_radps);
    log.reference_radps2 = Some(reference_radps2);
    log.hub_rate_est_radps = Some(rate_est);
    log.hub_accel_est_radps2 = Some(accel_est);
    log.tip_accel = Some(TipAccel::Mps2(tip));
    log.link_deflection_rad = (!alpha.is_empty()).then_some(alpha);
    log.truth = Some(truth);
    Ok(log)
}

/// The cells of a line: split at the file's delimiter (a comma, a semicolon or a tab if the line has
/// one, else white space), trimmed, quotes removed.
fn cells(line: &str) -> Vec<&str> {
    let split: Vec<&str> = if line.contains(',') {
        line.split(',').collect()
    } else if line.contains(';') {
        line.split(';').collect()
    } else if line.contains('\t') {
        line.split('\t').collect()
    } else {
        line.split_whitespace().collect()
    };
    split.into_iter().map(|c| c.trim().trim_matches('"')).collect()
}

/// The header flexlink's own CSV log writes (`flexlink run --csv`), its 10 columns.
fn is_flexlink_csv_header(names: &[&str]) -> bool {
    let own: Vec<&str> = super::csv::CSV_HEADER.split(',').collect();
    names.len() >= own.len() && names[..own.len()] == own[..]
}

/// Parses a logged run: a 10-column log (the paper's, without a header, or flexlink's own CSV with
/// its header), or a log with a header whose columns `layout` maps (flexlink's own names where it
/// maps none). Errors name the file, the line and the column.
pub fn read_log(text: &str, file: &str) -> Result<RunLog> {
    read_log_with(text, file, &LogLayout::default())
}

/// [`read_log`] with a rig's layout.
pub fn read_log_with(text: &str, file: &str, layout: &LogLayout) -> Result<RunLog> {
    let mut lines =
        text.lines().enumerate().map(|(n, l)| (n + 1, l.trim())).filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((first_n, first)) = lines.next() else {
        return Err(IoError::content(file, None, "no samples: the file is empty"));
    };
    let head = cells(first);
    let numeric = head.iter().all(|c| c.parse::<f64>().is_ok());
    if !numeric && !is_flexlink_csv_header(&head) {
        return read_named(file, (first_n, &head), lines, layout);
    }
    if !layout.is_empty() {
        let reason = if numeric {
            "the scenario's [log] maps columns by name, and this file has no header"
        } else {
            "the scenario's [log] maps columns by name, and this file is flexlink's own 10-column log"
        };
        return Err(IoError::content(file, Some(first_n), reason));
    }
    // The paper's logs have no header and their tip acceleration is the law's `a`; flexlink's own
    // CSV names its ninth column `tip_accel_mps2`, and an eleventh `link_deflection_rad` when the run
    // had a strain gauge.
    let deflection = !numeric && head.get(10) == Some(&"link_deflection_rad");
    let width = if deflection { 11 } else { 10 };
    let rows: Box<dyn Iterator<Item = (usize, &str)>> =
        if numeric { Box::new(std::iter::once((first_n, first)).chain(lines)) } else { Box::new(lines) };
    let mut c: [Vec<f64>; 11] = Default::default();
    for (n, line) in rows {
        let nums: Vec<f64> = match cells(line).iter().map(|c| c.parse::<f64>()).collect() {
            Ok(v) => v,
            Err(_) => return Err(IoError::content(file, Some(n), format!("not a number in {line:?}"))),
        };
        if nums.len() != width {
            return Err(IoError::content(file, Some(n), format!("expected {width} columns, found {}", nums.len())));
        }
        if nums.iter().any(|v| !v.is_finite()) {
            return Err(IoError::content(file, Some(n), "a value is NaN or infinite"));
        }
        if let Some(&last) = c[0].last() {
            if nums[0] <= last {
                let reason = format!("time {} does not increase (previous {last})", nums[0]);
                return Err(IoError::content(file, Some(n), reason));
            }
        }
        for (col, v) in c.iter_mut().zip(nums) {
            col.push(v);
        }
    }
    if c[0].len() < 2 {
        return Err(IoError::content(file, None, "fewer than two samples"));
    }
    let [time_s, reference_rad, hub_angle_rad, _, reference_radps, hub_rate_est_radps, reference_radps2, hub_accel_est_radps2, tip, command_u, alpha] =
        c;
    Ok(RunLog {
        time_s,
        hub_angle_rad,
        command_u,
        reference_rad: Some(reference_rad),
        reference_radps: Some(reference_radps),
        reference_radps2: Some(reference_radps2),
        hub_rate_est_radps: Some(hub_rate_est_radps),
        hub_accel_est_radps2: Some(hub_accel_est_radps2),
        tip_accel: Some(if numeric { TipAccel::PerArmRadps2(tip) } else { TipAccel::Mps2(tip) }),
        link_deflection_rad: deflection.then_some(alpha),
        truth: None,
    })
}

/// A log with a header: the columns `layout` names (or flexlink's own names), each in flexlink's
/// unit. The time, hub angle and command are required; the others are read where the header has
/// them (and required where the layout names them).
fn read_named<'a>(
    file: &str,
    (header_line, header): (usize, &[&str]),
    rows: impl Iterator<Item = (usize, &'a str)>,
    layout: &LogLayout,
) -> Result<RunLog> {
    let mut columns: Vec<Option<(usize, f64, f64)>> = Vec::with_capacity(LOG_COLUMNS.len());
    for (k, ((name, quantity), mapped)) in LOG_COLUMNS.iter().zip(layout.columns()).enumerate() {
        let wanted = mapped.map_or(*name, LogColumn::name);
        match header.iter().position(|h| *h == wanted) {
            Some(i) => {
                let (scale, offset) = mapped.map_or((1.0, 0.0), |m| m.affine(*quantity));
                columns.push(Some((i, scale, offset)));
            }
            None if k < 3 || mapped.is_some() => {
                let by = if mapped.is_some() { format!(" (the scenario's `log.{name}`)") } else { String::new() };
                let reason =
                    format!("no column `{wanted}`{by} for flexlink's `{name}`; the header has: {}", header.join(", "));
                return Err(IoError::content(file, Some(header_line), reason));
            }
            None => columns.push(None),
        }
    }
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); LOG_COLUMNS.len()];
    for (n, line) in rows {
        let row = cells(line);
        if row.len() != header.len() {
            let reason = format!("expected {} cells as in the header, found {}", header.len(), row.len());
            return Err(IoError::content(file, Some(n), reason));
        }
        for (k, col) in columns.iter().enumerate() {
            let Some((i, scale, offset)) = *col else { continue };
            let cell = row[i];
            let v: f64 = cell.parse().map_err(|_| {
                IoError::content(file, Some(n), format!("column `{}`: {cell:?} is not a number", header[i]))
            })?;
            if !v.is_finite() {
                return Err(IoError::content(
                    file,
                    Some(n),
                    format!("column `{}`: {cell} is NaN or infinite", header[i]),
                ));
            }
            values[k].push(scale * v + offset);
        }
        let t = &values[0];
        if t.len() >= 2 && t[t.len() - 1] <= t[t.len() - 2] {
            let reason = format!("time {} does not increase (previous {})", t[t.len() - 1], t[t.len() - 2]);
            return Err(IoError::content(file, Some(n), reason));
        }
    }
    if values[0].len() < 2 {
        return Err(IoError::content(file, None, "fewer than two samples"));
    }
    let mut take = |k: usize| columns[k].map(|_| std::mem::take(&mut values[k]));
    let (deflection, tip, reference) = (take(3), take(4), take(5));
    Ok(RunLog {
        time_s: std::mem::take(&mut values[0]),
        hub_angle_rad: std::mem::take(&mut values[1]),
        command_u: std::mem::take(&mut values[2]),
        reference_rad: reference,
        tip_accel: tip.map(TipAccel::Mps2),
        link_deflection_rad: deflection,
        ..RunLog::default()
    })
}
