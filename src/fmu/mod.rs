//! The plant as an FMI 2.0 co-simulation unit (FMU): the scenario's plant with its actuator and
//! sensor models, stepped by a master (Simulink's FMU block, OpenModelica, FMPy) that holds the
//! controller.
//!
//! One core, in three parts and the C boundary:
//! - [`variables`]: the FMU's variables, from a loaded scenario: the inputs, the outputs a
//!   controller would see and the truth, and the scenario's values as parameters (named by their
//!   scenario keys, as `run --set` takes them);
//! - [`instance`]: an instance's life (instantiated, initialising, stepping, terminated) over
//!   [`crate::closed_loop::sim::Sim`], the loop `run` and Python's `Sim` step, clocked by the
//!   master's communication points;
//! - [`package`]: the `.fmu` archive: `modelDescription.xml`, the scenario and its model in
//!   `resources/`, the shared library in `binaries/linux64/`;
//! - `abi`: the `fmi2...` functions of the standard's C interface, exported by this crate's
//!   shared library (`libflexlink.so`), which only translate between C and [`instance`]: every
//!   call is guarded, so a panic becomes `fmi2Error` with a logged reason, never an unwind across
//!   the boundary.
//!
//! docs/fmu.md says how to use it from FMPy, Simulink and OpenModelica.

mod abi;
pub mod instance;
pub mod package;
pub mod variables;

/// The FMU's model identifier: the shared library's name in `binaries/<platform>/`.
pub const MODEL_IDENTIFIER: &str = "flexlink";

/// The scenario's file in the FMU's `resources/`.
pub const SCENARIO_RESOURCE: &str = "scenario.toml";

/// The FMU's globally unique identifier for a bundled scenario text: a digest of the text and of
/// this crate's version, so an FMU whose resources were edited, or a library of another version,
/// is refused at instantiation.
pub fn guid(scenario_text: &str) -> String {
    use sha2::Digest as _;
    let mut h = sha2::Sha256::new();
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.update([0]);
    h.update(scenario_text.as_bytes());
    let d = h.finalize();
    let hex: String = d[..16].iter().map(|b| format!("{b:02x}")).collect();
    format!("{{{}-{}-{}-{}-{}}}", &hex[..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}
