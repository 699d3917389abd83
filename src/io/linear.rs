//! The plant's linear model as a file Python and MATLAB read: NumPy's `.npz` (`numpy.load`; each
//! matrix an array, the signal names as string arrays) or JSON, chosen by the extension.
//!
//! Arrays in the `.npz`: `A`, `B`, `C`, `D` (continuous), `Ad`, `Bd`, `Cd`, `Dd` (ZOH at the control
//! period), `dt` (s), `states`, `inputs`, `outputs`.

use std::io::{Cursor, Write as _};
use std::path::Path;

use super::error::{IoError, Result};
use nalgebra::DMatrix;

use super::staged::{write_atomically, Existing};
use crate::closed_loop::linear::LinearModel;

/// One `.npy` file (format 1.0) of a little-endian f64 array in C order.
fn npy_f64(shape: &[usize], data: impl Iterator<Item = f64>) -> Vec<u8> {
    let shape_text = match shape {
        [n] => format!("({n},)"),
        dims => format!("({})", dims.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    };
    let mut out = npy_header("<f8", &shape_text);
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// One `.npy` file of fixed-width unicode strings (NumPy's `<U` dtype, UTF-32 little-endian).
fn npy_strings(items: &[String]) -> Vec<u8> {
    let width = items.iter().map(|s| s.chars().count()).max().unwrap_or(1).max(1);
    let mut out = npy_header(&format!("<U{width}"), &format!("({},)", items.len()));
    for s in items {
        let chars: Vec<char> = s.chars().collect();
        for i in 0..width {
            let c = chars.get(i).map_or(0, |&c| c as u32);
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
    out
}

/// The magic, version 1.0, and the header padded so the data starts on a 64-byte boundary.
fn npy_header(descr: &str, shape: &str) -> Vec<u8> {
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out
}

fn matrix_npy(m: &DMatrix<f64>) -> Vec<u8> {
    npy_f64(&[m.nrows(), m.ncols()], (0..m.nrows()).flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)])))
}

/// The model as `.npz` bytes.
pub fn to_npz(m: &LinearModel) -> Result<Vec<u8>> {
    let mut zip = zip::ZipWriter::new(Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    let (c, d) = (&m.continuous, &m.discrete);
    let arrays: [(&str, Vec<u8>); 12] = [
        ("A", matrix_npy(&c.a)),
        ("B", matrix_npy(&c.b)),
        ("C", matrix_npy(&c.c)),
        ("D", matrix_npy(&c.d)),
        ("Ad", matrix_npy(&d.a)),
        ("Bd", matrix_npy(&d.b)),
        ("Cd", matrix_npy(&d.c)),
        ("Dd", matrix_npy(&d.d)),
        ("dt", npy_f64(&[], std::iter::once(m.dt_secs))),
        ("states", npy_strings(&m.states)),
        ("inputs", npy_strings(&m.inputs)),
        ("outputs", npy_strings(&m.outputs)),
    ];
    for (name, bytes) in arrays {
        let encode = |e: &dyn std::fmt::Display| IoError::Encode { what: "the .npz archive", reason: e.to_string() };
        zip.start_file(format!("{name}.npy"), options).map_err(|e| encode(&e))?;
        zip.write_all(&bytes).map_err(|e| encode(&e))?;
    }
    Ok(zip.finish().map_err(|e| IoError::Encode { what: "the .npz archive", reason: e.to_string() })?.into_inner())
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|r| (0..m.ncols()).map(|c| m[(r, c)]).collect()).collect()
}

/// The model as JSON: `{"A": [[..]], .., "Ad": .., "dt_secs", "states", "inputs", "outputs"}`.
pub fn to_json(m: &LinearModel) -> Result<String> {
    let (c, d) = (&m.continuous, &m.discrete);
    serde_json::to_string_pretty(&serde_json::json!({
        "A": rows(&c.a), "B": rows(&c.b), "C": rows(&c.c), "D": rows(&c.d),
        "Ad": rows(&d.a), "Bd": rows(&d.b), "Cd": rows(&d.c), "Dd": rows(&d.d),
        "dt_secs": m.dt_secs, "states": m.states, "inputs": m.inputs, "outputs": m.outputs,
    }))
    .map_err(|e| IoError::Encode { what: "the linear model as JSON", reason: e.to_string() })
}

/// Writes the model to `path`, `.npz` or `.json` by its extension.
pub fn write(m: &LinearModel, path: &Path, existing: Existing) -> Result<()> {
    let bytes = match path.extension().and_then(|e| e.to_str()) {
        Some("npz") => to_npz(m)?,
        Some("json") => to_json(m)?.into_bytes(),
        _ => {
            let expected = "the linear model is written as .npz or .json; name the file so";
            return Err(IoError::Name { path: path.to_path_buf(), expected });
        }
    };
    write_atomically(path, &bytes, existing)
}
