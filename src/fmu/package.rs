//! The `.fmu` archive: `modelDescription.xml` from the variables' table, the scenario (with its
//! model file beside it) in `resources/`, and the shared library that holds the FMI functions in
//! `binaries/linux64/`. The archive is written whole or not at all, and its bytes depend only on
//! the scenario and the library (no dates), so the same export gives the same file.

use std::io::{Cursor, Write as _};
use std::path::{Path, PathBuf};

use super::instance::physics_step_secs;
use super::variables::{variables, Causality, Value, Variable, VariableError, UNITS};
use super::{guid, MODEL_IDENTIFIER, SCENARIO_RESOURCE};
use crate::closed_loop::overrides::{apply, Override};
use crate::closed_loop::scenario::{Loaded, ScenarioError};
use crate::io::error::IoError;
use crate::io::scenario_file::from_text_without_replay;
use crate::io::staged::{write_atomically, Existing};

/// Why an FMU could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PackageError {
    /// The scenario could not be read, or was refused.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A scenario value cannot be an FMI variable.
    #[error("{file}: {source}")]
    Variables {
        /// The scenario file.
        file: String,
        /// Why.
        source: VariableError,
    },
    /// The shared library with the FMI functions could not be read.
    #[error("the FMU's shared library {}: {reason}", path.display())]
    Library {
        /// Where it was looked for.
        path: PathBuf,
        /// Why it was not taken.
        reason: String,
    },
    /// The archive could not be written.
    #[error(transparent)]
    Io(#[from] IoError),
}

/// What was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Written {
    /// The FMU's GUID.
    pub guid: String,
    /// The files in the archive.
    pub files: Vec<String>,
    /// How many inputs, outputs and parameters it has.
    pub counts: (usize, usize, usize),
    /// Its default communication step (s): the scenario's control period.
    pub step_secs: f64,
    /// The archive's size (bytes).
    pub bytes: usize,
    /// Whether the library was bundled without its debug information and local symbols (`strip`
    /// was on the PATH).
    pub stripped: bool,
}

/// The shared library's bytes, stripped of its debug information and local symbols where the
/// binutils' `strip` is on the PATH (a release build with line tables is about 25 times larger),
/// else as built; and whether it was stripped.
fn library_bytes(library: &Path) -> Result<(Vec<u8>, bool), PackageError> {
    let refuse = |reason: String| PackageError::Library { path: library.to_path_buf(), reason };
    let bytes = std::fs::read(library).map_err(|e| refuse(e.to_string()))?;
    if !bytes.starts_with(b"\x7fELF") {
        return Err(refuse("not an ELF shared library".into()));
    }
    let tmp =
        std::env::temp_dir().join(format!(".flexlink-fmu-{}-{}.so", crate::io::staged::host(), std::process::id()));
    let ran = std::process::Command::new("strip")
        .arg("--strip-unneeded")
        .arg("-o")
        .arg(&tmp)
        .arg(library)
        .stderr(std::process::Stdio::null())
        .status();
    let stripped = match ran {
        Ok(s) if s.success() => std::fs::read(&tmp).ok(),
        _ => None,
    };
    let _ = std::fs::remove_file(&tmp);
    Ok(match stripped {
        Some(b) => (b, true),
        None => (bytes, false),
    })
}

/// The scenario text as bundled: `model.urdf` pointing at the copy beside it, `timing.replay_log`
/// dropped (the master's clock replaces the scenario's), a first line saying where it came from.
fn bundled_text(text: &str, source: &Path, urdf_name: Option<&str>) -> Result<String, ScenarioError> {
    let file = source.display().to_string();
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| ScenarioError::Parse { file: file.clone(), message: e.to_string() })?;
    if let Some(name) = urdf_name {
        if let Some(model) = doc.get_mut("model").and_then(|m| m.as_table_like_mut()) {
            model.insert("urdf", toml_edit::value(name));
        }
    }
    if let Some(timing) = doc.get_mut("timing").and_then(|t| t.as_table_like_mut()) {
        timing.remove("replay_log");
    }
    let name = source.file_name().map_or(file.clone(), |n| n.to_string_lossy().into_owned());
    // The editor's schema line points at a file the FMU does not carry.
    let doc = doc.to_string();
    let doc = doc.strip_prefix("#:schema ./scenario.schema.json\n").unwrap_or(&doc);
    Ok(format!(
        "# {name} as bundled by `flexlink fmu` (flexlink {}): the model file beside it, no replayed clock (the FMU's \
         master clocks it).\n{doc}",
        env!("CARGO_PKG_VERSION")
    ))
}

/// Writes the FMU of the scenario at `scenario` (with `overrides` applied, as `run --set`) to
/// `out`, with the shared library at `library`.
pub fn write_fmu(
    scenario: &Path,
    overrides: &[Override],
    library: &Path,
    out: &Path,
    existing: Existing,
) -> Result<Written, PackageError> {
    let file = scenario.display().to_string();
    let text = std::fs::read_to_string(scenario).map_err(|reason| ScenarioError::Io { file: file.clone(), reason })?;
    let text = if overrides.is_empty() {
        text
    } else {
        apply(&text, overrides).map_err(|source| ScenarioError::Override { file: file.clone(), source })?
    };
    let dir = scenario.parent().unwrap_or(Path::new("."));
    let loaded = from_text_without_replay(&text, scenario, dir)?;
    let urdf_name = loaded
        .scenario
        .model
        .urdf
        .as_ref()
        .map(|p| p.file_name().map_or_else(|| "model.urdf".to_string(), |n| n.to_string_lossy().into_owned()));
    let bundled = bundled_text(&text, scenario, urdf_name.as_deref())?;
    // The bundled text differs only in file names, which are no variables.
    let vars = variables(&loaded).map_err(|source| PackageError::Variables { file: file.clone(), source })?;
    let (library_bytes, stripped) = library_bytes(library)?;
    let id = guid(&bundled);
    let name = scenario.file_stem().map_or("scenario".into(), |s| s.to_string_lossy().into_owned());
    let description = model_description(&loaded, &vars, &id, &name);
    let mut entries: Vec<(String, Vec<u8>)> = vec![
        ("modelDescription.xml".into(), description.into_bytes()),
        (format!("binaries/linux64/{MODEL_IDENTIFIER}.so"), library_bytes),
        (format!("resources/{SCENARIO_RESOURCE}"), bundled.into_bytes()),
    ];
    if let Some(u) = &urdf_name {
        entries.push((format!("resources/{u}"), loaded.urdf_text.clone().into_bytes()));
    }
    let bytes = zip(&entries).map_err(|reason| IoError::Encode { what: "the FMU archive", reason })?;
    write_atomically(out, &bytes, existing)?;
    let count = |c| vars.iter().filter(|v| v.causality == c).count();
    Ok(Written {
        guid: id,
        files: entries.into_iter().map(|(n, _)| n).collect(),
        counts: (count(Causality::Input), count(Causality::Output), count(Causality::Parameter)),
        step_secs: loaded.scenario.timing.period_secs,
        bytes: bytes.len(),
        stripped,
    })
}

fn zip(entries: &[(String, Vec<u8>)]) -> Result<Vec<u8>, String> {
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).map_err(|e| e.to_string())?;
        zip.write_all(bytes).map_err(|e| e.to_string())?;
    }
    Ok(zip.finish().map_err(|e| e.to_string())?.into_inner())
}

/// XML's five escapes, for attribute values.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&apos;")
}

/// The model description (FMI 2.0, co-simulation) of a loaded scenario's variables.
pub fn model_description(loaded: &Loaded, vars: &[Variable], guid: &str, name: &str) -> String {
    let sc = &loaded.scenario;
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{guid}\" description=\"{}\" \
         generationTool=\"flexlink {}\" variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">\n",
        esc(&format!("flexlink {name}")),
        esc("a single-link flexible manipulator: the scenario's plant with its actuator and sensor models"),
        env!("CARGO_PKG_VERSION")
    ));
    x.push_str(&format!(
        "  <CoSimulation modelIdentifier=\"{MODEL_IDENTIFIER}\" needsExecutionTool=\"false\" \
         canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" \
         canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" \
         canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"false\" canSerializeFMUstate=\"false\" \
         providesDirectionalDerivative=\"false\"/>\n"
    ));
    let used: Vec<&str> = UNITS.iter().map(|u| u.0).filter(|u| vars.iter().any(|v| v.unit == Some(*u))).collect();
    x.push_str("  <UnitDefinitions>\n");
    for (unit, exps) in UNITS.iter().filter(|u| used.contains(&u.0)) {
        let attrs: String = ["kg", "m", "s", "A", "rad"]
            .iter()
            .zip(exps)
            .filter(|(_, e)| **e != 0)
            .map(|(n, e)| format!(" {n}=\"{e}\""))
            .collect();
        x.push_str(&format!("    <Unit name=\"{}\"><BaseUnit{attrs}/></Unit>\n", esc(unit)));
    }
    x.push_str("  </UnitDefinitions>\n");
    x.push_str(&format!(
        "  <DefaultExperiment startTime=\"0\" stopTime=\"{}\" stepSize=\"{}\"/>\n",
        sc.duration_secs, sc.timing.period_secs
    ));
    x.push_str(&format!(
        "  <!-- physics step {} s: a communication step is a whole number of them -->\n",
        physics_step_secs(loaded)
    ));
    x.push_str("  <ModelVariables>\n");
    let mut outputs = Vec::new();
    for (i, v) in vars.iter().enumerate() {
        let (causality, variability, initial) = match v.causality {
            Causality::Input => ("input", "continuous", None),
            Causality::Output => ("output", "discrete", Some("calculated")),
            Causality::Parameter => ("parameter", "fixed", Some("exact")),
        };
        if v.causality == Causality::Output {
            outputs.push(i + 1);
        }
        let initial = initial.map_or(String::new(), |s| format!(" initial=\"{s}\""));
        x.push_str(&format!(
            "    <!-- {} --><ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{causality}\" \
             variability=\"{variability}\"{initial}>",
            i + 1,
            esc(&v.name),
            v.value_reference,
            esc(&v.description)
        ));
        let start =
            |s: String| if v.causality == Causality::Output { String::new() } else { format!(" start=\"{s}\"") };
        let unit = v.unit.map_or(String::new(), |u| format!(" unit=\"{}\"", esc(u)));
        x.push_str(&match v.start {
            Value::Real(r) => format!("<Real{}{unit}/>", start(format!("{r:?}"))),
            Value::Integer(n) => format!("<Integer{}/>", start(n.to_string())),
            Value::Boolean(b) => format!("<Boolean{}/>", start(b.to_string())),
        });
        x.push_str("</ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    for i in &outputs {
        // No output depends on an input within a step: each is read at the step's end.
        x.push_str(&format!("      <Unknown index=\"{i}\" dependencies=\"\"/>\n"));
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for i in &outputs {
        x.push_str(&format!("      <Unknown index=\"{i}\"/>\n"));
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}
