//! The FMU's variables, from a loaded scenario: inputs, outputs, parameters; their value
//! references, units and start values. The model description and the instance both read this one
//! table, so the two cannot disagree.

use crate::closed_loop::scenario::{Loaded, ModelSpec};

/// A variable's role, as FMI's `causality`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the master at each communication point.
    Input,
    /// Computed by the FMU.
    Output,
    /// Set before initialisation (FMI `variability="fixed"`).
    Parameter,
}

/// A variable's type and start value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// `Real`.
    Real(f64),
    /// `Integer` (FMI's 32 bits).
    Integer(i32),
    /// `Boolean`.
    Boolean(bool),
}

/// What an input or an output stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Signal {
    /// The command, as the actuator takes it (the scenario's units of u).
    CommandU,
    /// A torque on the hub from outside (N m), added to the actuator's.
    HubTorque,
    /// The encoder's angle as the controller reads it (quantised, held at its update rate).
    EncoderAngle,
    /// The accelerometer's reading as the controller gets it (noisy, quantised, sampled).
    TipAccel,
    /// The strain gauge's deflection angle (rad), where the scenario has one.
    LinkDeflection,
    /// The true hub angle (rad).
    HubAngle,
    /// The true hub rate (rad/s).
    HubRate,
    /// The true tip deflection from the hub's line (m).
    TipDeflection,
    /// The true tangential acceleration at the accelerometer (m/s^2).
    TipAccelTrue,
}

/// One variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its name: a signal's, or a parameter's scenario key (`actuator.drive.gain_nm_per_u`).
    pub name: String,
    /// Its value reference (unique over all types).
    pub value_reference: u32,
    /// Its role.
    pub causality: Causality,
    /// The signal it stands for (inputs and outputs).
    pub signal: Option<Signal>,
    /// Its type and start value (the scenario's, for a parameter; outputs are calculated).
    pub start: Value,
    /// Its unit (a name of [`UNITS`]), if any.
    pub unit: Option<&'static str>,
    /// What it is.
    pub description: String,
}

/// The signals, in value-reference order, with their names, units and descriptions.
const SIGNALS: [(Signal, &str, Causality, &str, &str); 9] = [
    (Signal::CommandU, "command_u", Causality::Input, "1", "the command, as the actuator takes it (held over a step)"),
    (
        Signal::HubTorque,
        "hub_torque_nm",
        Causality::Input,
        "N.m",
        "a torque on the hub from outside, added to the actuator's",
    ),
    (
        Signal::EncoderAngle,
        "encoder_angle_rad",
        Causality::Output,
        "rad",
        "the hub encoder's angle as a controller reads it (quantised, held)",
    ),
    (
        Signal::TipAccel,
        "tip_accel_mps2",
        Causality::Output,
        "m/s2",
        "the tip accelerometer's reading as a controller gets it (noisy, quantised, sampled)",
    ),
    (
        Signal::LinkDeflection,
        "link_deflection_rad",
        Causality::Output,
        "rad",
        "the strain gauge's deflection angle as a controller gets it",
    ),
    (Signal::HubAngle, "hub_angle_rad", Causality::Output, "rad", "the true hub angle"),
    (Signal::HubRate, "hub_rate_radps", Causality::Output, "rad/s", "the true hub rate"),
    (Signal::TipDeflection, "tip_deflection_m", Causality::Output, "m", "the true tip deflection from the hub's line"),
    (
        Signal::TipAccelTrue,
        "tip_accel_true_mps2",
        Causality::Output,
        "m/s2",
        "the true tangential acceleration at the accelerometer",
    ),
];

/// The units the variables use: name and SI base-unit exponents `(kg, m, s, A, rad)`.
pub const UNITS: [(&str, [i32; 5]); 17] = [
    ("1", [0, 0, 0, 0, 0]),
    ("rad", [0, 0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 0, 1]),
    ("m", [0, 1, 0, 0, 0]),
    ("m/s2", [0, 1, -2, 0, 0]),
    ("s", [0, 0, 1, 0, 0]),
    ("Hz", [0, 0, -1, 0, 0]),
    ("kg", [1, 0, 0, 0, 0]),
    ("kg.m2", [1, 2, 0, 0, 0]),
    ("kg/m3", [1, -3, 0, 0, 0]),
    ("Pa", [1, -1, -2, 0, 0]),
    ("N.m", [1, 2, -2, 0, 0]),
    ("N.m/rad", [1, 2, -2, 0, -1]),
    ("N.m.s/rad", [1, 2, -1, 0, -1]),
    ("N.m/A", [1, 2, -2, -1, 0]),
    ("V.s/rad", [1, 2, -2, -1, -1]),
    ("Ohm", [1, 2, -3, -2, 0]),
];

/// A scenario key's unit, from the suffix the schema names its keys with.
fn unit_of(key: &str) -> Option<&'static str> {
    if key.ends_with("_per_sqrt_hz") || key.ends_with("_g") {
        // Noise densities and accelerations in g: no unit of the table.
        return None;
    }
    const SUFFIXES: [(&str, &str); 20] = [
        ("_nms_per_rad", "N.m.s/rad"),
        ("_nm_per_rad", "N.m/rad"),
        ("_nm_per_u", "N.m"),
        ("_nm_per_a", "N.m/A"),
        ("_v_per_radps", "V.s/rad"),
        ("_kgm2", "kg.m2"),
        ("_kgpm3", "kg/m3"),
        ("_nm", "N.m"),
        ("_ohm", "Ohm"),
        ("_secs", "s"),
        ("_hz", "Hz"),
        ("_radps", "rad/s"),
        ("_rad", "rad"),
        ("_mps2", "m/s2"),
        ("_pa", "Pa"),
        ("_kg", "kg"),
        ("_m", "m"),
        ("_u", "1"),
        ("_ratio", "1"),
        ("_efficiency", "1"),
    ];
    SUFFIXES.iter().find(|(s, _)| key.ends_with(s)).map(|&(_, u)| u)
}

/// The scenario's sections whose values become parameters: the plant's, the drive's and the
/// sensors'. The controller's, the reference's and the timing's belong to the master; the physics
/// step fixes the communication step and stays the scenario's.
const PARAMETER_ROOTS: [&str; 3] = ["actuator", "sensors", "model"];

/// Why a scenario cannot become an FMU's variables.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {reason}")]
pub struct VariableError {
    /// The scenario key.
    pub key: String,
    /// Why.
    pub reason: String,
}

/// The FMU's variables for a loaded scenario: the inputs, the outputs (the strain gauge's only
/// where the scenario has one), then `seed` and every number and switch under `[actuator]`,
/// `[sensors]` and `[model]` (a beam's properties, its damping ratio) as parameters, with the
/// scenario's values (its defaults included) as their start values.
pub fn variables(loaded: &Loaded) -> Result<Vec<Variable>, VariableError> {
    let sc = &loaded.scenario;
    let mut out = Vec::new();
    for (signal, name, causality, unit, description) in SIGNALS {
        if signal == Signal::LinkDeflection && sc.sensors.deflection.is_none() {
            continue;
        }
        let start = Value::Real(0.0);
        out.push(Variable {
            name: name.to_string(),
            value_reference: out.len() as u32,
            causality,
            signal: Some(signal),
            start,
            unit: Some(unit),
            description: description.to_string(),
        });
    }
    let seed = i32::try_from(sc.seed).map_err(|_| VariableError {
        key: "seed".into(),
        reason: format!("{} does not fit an FMI Integer (32 bits); choose a seed below 2^31", sc.seed),
    })?;
    let mut params = vec![("seed".to_string(), Value::Integer(seed))];
    let table =
        toml::Table::try_from(sc).map_err(|e| VariableError { key: "(scenario)".into(), reason: e.to_string() })?;
    for root in PARAMETER_ROOTS {
        if let Some(v) = table.get(root) {
            leaves(root, v, &mut params)?;
        }
    }
    // A URDF's chain is its own: its model keys are not values to set.
    if let ModelSpec { urdf: Some(_), .. } = sc.model {
        params.retain(|(k, _)| !k.starts_with("model."));
    }
    let base = 100;
    for (i, (key, start)) in params.into_iter().enumerate() {
        out.push(Variable {
            unit: unit_of(&key),
            description: format!("the scenario's `{key}`, before initialisation"),
            name: key,
            value_reference: base + i as u32,
            causality: Causality::Parameter,
            signal: None,
            start,
        });
    }
    Ok(out)
}

/// The numbers and switches under a scenario key, as `(dotted key, value)`; strings (kinds,
/// names, paths) and arrays are left out.
fn leaves(key: &str, v: &toml::Value, out: &mut Vec<(String, Value)>) -> Result<(), VariableError> {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                leaves(&format!("{key}.{k}"), v, out)?;
            }
        }
        toml::Value::Float(f) => out.push((key.to_string(), Value::Real(*f))),
        toml::Value::Integer(i) => {
            let i = i32::try_from(*i).map_err(|_| VariableError {
                key: key.to_string(),
                reason: format!("{i} does not fit an FMI Integer (32 bits)"),
            })?;
            out.push((key.to_string(), Value::Integer(i)));
        }
        toml::Value::Boolean(b) => out.push((key.to_string(), Value::Boolean(*b))),
        _ => {}
    }
    Ok(())
}

/// The variable of a signal, if the table has it.
pub fn of_signal(vars: &[Variable], signal: Signal) -> Option<&Variable> {
    vars.iter().find(|v| v.signal == Some(signal))
}
