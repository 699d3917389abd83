//! The one reader of logged runs, beside the writers: the paper's 10-column logs (CSV or whitespace
//! separated) and run MCAPs written by flexlink, both as a [`RunLog`]. Errors name the file and the
//! line. MCAP messages are read into the same message types the writer writes ([`super::topics`]).

use std::path::Path;

use super::error::{IoError, Result};

use super::topics::{ControlMsg, ReferenceMsg, StateMsg};
use crate::closed_loop::runlog::{RunLog, TipAccel, TruthColumns};

/// Reads a run: an MCAP written by `flexlink run`, or a 10-column log (CSV or whitespace
/// separated: time, desired and actual angle, error, desired and estimated velocity, desired and
/// estimated acceleration, tip acceleration, control).
pub fn read_run(path: &Path) -> Result<RunLog> {
    let data = std::fs::read(path).map_err(IoError::read(path))?;
    if data.starts_with(b"\x89MCAP") {
        read_mcap(&data).map_err(|e| IoError::content(path.display().to_string(), None, e.to_string()))
    } else {
        read_log(&String::from_utf8_lossy(&data), &path.display().to_string())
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

/// Reads a run MCAP from its bytes (CRCs checked): the loop's columns from its JSON topics.
pub fn read_mcap(data: &[u8]) -> Result<RunLog> {
    let mut log = RunLog::default();
    let mut truth = TruthColumns::default();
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
                log.reference_rad.push(m.theta_d_rad);
                log.reference_radps.push(m.theta_d_dot_radps);
                log.reference_radps2.push(m.theta_d_ddot_radps2);
            }
            "/state" => {
                let m = StateMsg::from_json(&v)?;
                truth.hub_angle_rad.push(m.hub_angle_rad);
                truth.hub_rate_radps.push(m.hub_velocity_radps);
                truth.hub_accel_radps2.push(m.hub_acceleration_radps2);
                truth.tip_accel_mps2.push(m.tip_accel_tangential_mps2);
            }
            "/control" => {
                // The angle and acceleration the controller used, as the 10-column log has them.
                let m = ControlMsg::from_json(&v)?;
                log.hub_angle_rad.push(m.est_theta_rad);
                log.tip_accel.push(m.est_tip_accel_mps2);
                log.command_u.push(m.u);
                log.hub_rate_est_radps.push(m.est_theta_dot_radps);
                log.hub_accel_est_radps2.push(m.est_theta_ddot_radps2);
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
    log.truth = Some(truth);
    Ok(log)
}

/// Parses a 10-column log; errors name the line.
pub fn read_log(text: &str, file: &str) -> Result<RunLog> {
    // The paper's logs have no header and their tip acceleration is the law's `a`; flexlink's own
    // CSV names its ninth column `tip_accel_mps2`.
    let mut log = RunLog { tip_accel: TipAccel::PerArmRadps2(Vec::new()), ..RunLog::default() };
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cols: Vec<&str> =
            line.split(|c: char| c == ',' || c == ';' || c.is_whitespace()).filter(|s| !s.is_empty()).collect();
        let nums: Result<Vec<f64>, _> = cols.iter().map(|c| c.parse::<f64>()).collect();
        let nums = match nums {
            Ok(v) => v,
            Err(_) if log.time_s.is_empty() => {
                // A header line.
                if cols.get(8) == Some(&"tip_accel_mps2") {
                    log.tip_accel = TipAccel::Mps2(Vec::new());
                }
                continue;
            }
            Err(_) => return Err(IoError::content(file, Some(n + 1), format!("not a number in {line:?}"))),
        };
        if nums.len() != 10 {
            return Err(IoError::content(file, Some(n + 1), format!("expected 10 columns, found {}", nums.len())));
        }
        if nums.iter().any(|v| !v.is_finite()) {
            return Err(IoError::content(file, Some(n + 1), "a value is NaN or infinite"));
        }
        if let Some(&last) = log.time_s.last() {
            if nums[0] <= last {
                let reason = format!("time {} does not increase (previous {last})", nums[0]);
                return Err(IoError::content(file, Some(n + 1), reason));
            }
        }
        log.time_s.push(nums[0]);
        log.reference_rad.push(nums[1]);
        log.hub_angle_rad.push(nums[2]);
        log.reference_radps.push(nums[4]);
        log.hub_rate_est_radps.push(nums[5]);
        log.reference_radps2.push(nums[6]);
        log.hub_accel_est_radps2.push(nums[7]);
        log.tip_accel.push(nums[8]);
        log.command_u.push(nums[9]);
    }
    if log.time_s.len() < 2 {
        return Err(IoError::content(file, None, "fewer than two samples"));
    }
    Ok(log)
}
