//! `flexlink model beam`: a URDF for a hub and a strip of N rigid segments.

use flexlink::io::staged::Existing;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};

use flexlink::io::staged::write_atomically;
use flexlink::plant::beam::{BeamSpec, Damping, Layout};
use flexlink::plant::model::BeamProperties;
use flexlink::plant::urdf::write_urdf;

/// `flexlink model ...`
#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Write a URDF for a hub and a strip of N rigid segments from physical properties.
    #[command(allow_negative_numbers = true)]
    Beam(BeamArgs),
}

/// Arguments of `flexlink model beam`. Defaults: the default device (steel 0.5 m x 20 mm x 1 mm).
#[derive(Debug, Args)]
pub struct BeamArgs {
    /// Output URDF file (refuses to overwrite unless --force).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Overwrite an existing output file.
    #[arg(long)]
    pub force: bool,
    /// Number of elastic elements N.
    #[arg(long, default_value_t = 8)]
    pub elements: usize,
    /// Segment layout: midpoint (springs at segment midpoints, 2nd order), naive (first spring at the
    /// root, 1st order), root-2ei (naive with a 2EI/d root spring, 2nd order).
    #[arg(long, value_enum, default_value_t = Layout::Midpoint)]
    pub layout: Layout,
    /// Link length (m).
    #[arg(long, default_value_t = 0.5)]
    pub length_m: f64,
    /// Strip width, out of the bending plane (m).
    #[arg(long, default_value_t = 0.020)]
    pub width_m: f64,
    /// Strip thickness, in the bending plane (m).
    #[arg(long, default_value_t = 0.001)]
    pub thickness_m: f64,
    /// Density (kg/m^3).
    #[arg(long, default_value_t = 7850.0)]
    pub density_kgpm3: f64,
    /// Young's modulus (Pa).
    #[arg(long, default_value_t = 200e9)]
    pub youngs_modulus_pa: f64,
    /// Hub inertia about the axis (kg m^2).
    #[arg(long, default_value_t = 2e-3)]
    pub hub_inertia_kgm2: f64,
    /// Tip point mass (kg).
    #[arg(long, default_value_t = 0.0)]
    pub tip_mass_kg: f64,
    /// Tip payload inertia about its centre (kg m^2).
    #[arg(long, default_value_t = 0.0)]
    pub tip_inertia_kgm2: f64,
    /// Structural damping as the damping ratio of the first free-hub mode (stiffness-proportional).
    #[arg(long, conflicts_with = "joint_damping_nms")]
    pub damping_ratio: Option<f64>,
    /// Structural damping as the same viscous damping on every elastic joint (N m s/rad).
    #[arg(long)]
    pub joint_damping_nms: Option<f64>,
}

pub(super) fn model_beam(a: &BeamArgs, s: &super::Session) -> Result<()> {
    let layout = a.layout;
    let damping = match (a.damping_ratio, a.joint_damping_nms) {
        (Some(z), _) => Damping::FirstModeRatio(z),
        (_, Some(c)) => Damping::PerJoint(c),
        _ => Damping::None,
    };
    let spec = BeamSpec {
        props: BeamProperties {
            length_m: a.length_m,
            width_m: a.width_m,
            thickness_m: a.thickness_m,
            density_kgpm3: a.density_kgpm3,
            youngs_modulus_pa: a.youngs_modulus_pa,
            hub_inertia_kgm2: a.hub_inertia_kgm2,
            tip_mass_kg: a.tip_mass_kg,
            tip_inertia_kgm2: a.tip_inertia_kgm2,
        },
        elements: a.elements,
        layout,
        damping,
    };
    let model = spec.build().context("flexlink model beam")?;
    let comment = format!(
        "flexlink model beam: layout {}, {} elements, damping {:?}. Edit the properties, not the chain: regenerate with `flexlink model beam`.",
        layout.name(),
        a.elements,
        damping
    );
    write_atomically(&a.out, write_urdf(&model, &comment).as_bytes(), Existing::replace_if(a.force))?;
    s.note(format!("wrote {} ({} elements, layout {})", a.out.display(), a.elements, layout.name()));
    Ok(())
}
