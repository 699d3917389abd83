//! URDF in and out: [`mod@write`] (masses and inertias in `<inertial>`, boxes in `<visual>`, damping
//! in `<dynamics damping>`, springs in the Gazebo convention, `<gazebo reference="J">
//! <springStiffness>`, `<springReference>`, and the beam's physical properties in a
//! `<flexlink:beam .../>` element, namespace `urn:flexlink`, that other parsers ignore; the tip point
//! a massless `tip` link on a fixed joint) and [`read`] (urdf-rs for the standard elements, roxmltree
//! beside it for what urdf-rs drops; everything the simulator cannot honour refused with an error
//! naming the file, the element and the reason).

pub mod read;
pub mod write;

pub use read::{load_urdf, parse_urdf};
pub use write::write_urdf;

/// The XML namespace of flexlink's extension elements.
pub const FLEXLINK_NS: &str = "urn:flexlink";

/// Why a model file was refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The XML is malformed.
    #[error("{file}:{line}:{column}: malformed XML: {reason}")]
    Xml {
        /// The file.
        file: String,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        column: u32,
        /// What the XML parser said.
        reason: String,
    },
    /// The XML is well formed but urdf-rs does not accept it as a URDF.
    #[error("{file}: not a valid URDF: {reason}")]
    Urdf {
        /// The file.
        file: String,
        /// What urdf-rs said.
        reason: String,
    },
    /// A URDF the simulator cannot honour.
    #[error("{file}: {element}: {reason}")]
    Invalid {
        /// The file.
        file: String,
        /// The element, e.g. `joint "joint_3"` or `link "hub"`.
        element: String,
        /// Why.
        reason: String,
    },
}
