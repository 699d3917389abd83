//! Segment shapes and their mass properties, through parry3d.
//!
//! This is the single conversion boundary between parry/rapier math types (glam based) and the rest
//! of flexlink, which uses plain `[f64; 3]` arrays and nalgebra. A segment is a parry
//! [`Cuboid`]; its [`parry3d_f64::mass_properties::MassProperties`] become the `<inertial>` written to
//! the URDF, the box written to `<visual>`, and, through [`MassProps::to_parry`], the body given to
//! rapier. One shape, three uses, no chance to disagree.

use parry3d_f64::mass_properties::MassProperties;
use parry3d_f64::math::{Matrix, Pose, Vector};
use parry3d_f64::shape::{Cuboid, Shape};

use super::model::{BoxVisual, MassProps};

impl MassProps {
    /// From parry's mass properties, as seen in the frame they are expressed in.
    pub fn from_parry(mp: &MassProperties) -> Self {
        let m = mp.reconstruct_inertia_matrix();
        let cols = m.to_cols_array_2d();
        let mut inertia = [[0.0; 3]; 3];
        for (r, row) in inertia.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = cols[c][r];
            }
        }
        let c = mp.local_com;
        Self { mass_kg: mp.mass(), com_m: [c.x, c.y, c.z], inertia_kgm2: inertia }
    }

    /// To parry's mass properties, with the centre of mass shifted by `-origin_m` (so the result is
    /// relative to a body frame placed at `origin_m` with the same axes).
    pub fn to_parry(&self, origin_m: [f64; 3]) -> MassProperties {
        let com = Vector::new(self.com_m[0] - origin_m[0], self.com_m[1] - origin_m[1], self.com_m[2] - origin_m[2]);
        let i = &self.inertia_kgm2;
        let m = Matrix::from_cols_array_2d(&[
            [i[0][0], i[1][0], i[2][0]],
            [i[0][1], i[1][1], i[2][1]],
            [i[0][2], i[1][2], i[2][2]],
        ]);
        MassProperties::with_inertia_matrix(com, self.mass_kg, m)
    }

    /// Sum of two mass properties in the same frame (parallel-axis theorem, through parry).
    pub fn combine(&self, other: &MassProps) -> MassProps {
        if self.mass_kg == 0.0 {
            return *other;
        }
        if other.mass_kg == 0.0 {
            return *self;
        }
        MassProps::from_parry(&(self.to_parry([0.0; 3]) + other.to_parry([0.0; 3])))
    }
}

/// A straight strip segment from `x0_m` to `x1_m` along the link, `thickness_m` in the bending plane
/// (y) and `width_m` out of it (z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StripSegment {
    /// Start along the link (m).
    pub x0_m: f64,
    /// End along the link (m).
    pub x1_m: f64,
    /// In-plane thickness (m).
    pub thickness_m: f64,
    /// Out-of-plane width (m).
    pub width_m: f64,
}

impl StripSegment {
    /// The parry shape of the segment, centred on its own origin.
    pub fn cuboid(&self) -> Cuboid {
        Cuboid::new(Vector::new(0.5 * (self.x1_m - self.x0_m), 0.5 * self.thickness_m, 0.5 * self.width_m))
    }

    /// Centre of the segment in the plane frame at rest (m).
    pub fn center_m(&self) -> [f64; 3] {
        [0.5 * (self.x0_m + self.x1_m), 0.0, 0.0]
    }

    /// Mass properties of the segment at `density_kgpm3`, in the plane frame at rest.
    pub fn mass_props(&self, density_kgpm3: f64) -> MassProps {
        let local = self.cuboid().mass_properties(density_kgpm3);
        let c = self.center_m();
        let placed = local.transform_by(&Pose::from_translation(Vector::new(c[0], c[1], c[2])));
        MassProps::from_parry(&placed)
    }

    /// The box to show for this segment.
    pub fn visual(&self) -> BoxVisual {
        let he = self.cuboid().half_extents;
        BoxVisual { center_m: self.center_m(), size_m: [2.0 * he.x, 2.0 * he.y, 2.0 * he.z] }
    }
}

/// Mass properties of a body about the joint axis z through `at_m` treated as a thin disk (for the hub
/// or a tip payload): inertia `(j/2, j/2, j)` about its centre.
pub fn disk_mass_props(mass_kg: f64, inertia_z_kgm2: f64, at_m: [f64; 3]) -> MassProps {
    let h = 0.5 * inertia_z_kgm2;
    MassProps { mass_kg, com_m: at_m, inertia_kgm2: [[h, 0.0, 0.0], [0.0, h, 0.0], [0.0, 0.0, inertia_z_kgm2]] }
}

/// The parry cuboid matching a box visual (half extents), for colliders.
pub fn box_cuboid(b: &BoxVisual) -> Cuboid {
    Cuboid::new(Vector::new(0.5 * b.size_m[0], 0.5 * b.size_m[1], 0.5 * b.size_m[2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_mass_props_match_the_closed_form() {
        // A 0.1 m x 1 mm x 20 mm steel segment from x = 0.2: m = rho V = 7850 * 2e-6 = 0.0157 kg,
        // Izz about its centre = m (a^2 + b^2) / 12 with a = 0.1, b = 1e-3.
        let s = StripSegment { x0_m: 0.2, x1_m: 0.3, thickness_m: 1e-3, width_m: 0.02 };
        let mp = s.mass_props(7850.0);
        let m = 7850.0 * 0.1 * 1e-3 * 0.02;
        assert!((mp.mass_kg - m).abs() < 1e-15);
        assert!((mp.com_m[0] - 0.25).abs() < 1e-15);
        let izz = m * (0.1f64.powi(2) + 1e-6) / 12.0;
        assert!((mp.inertia_kgm2[2][2] - izz).abs() < 1e-12 * izz.max(1.0));
    }

    #[test]
    fn combine_applies_the_parallel_axis_theorem() {
        // Two unit point-like disks at x = +-1 (j = 0): combined Izz about the joint centre = 2 * 1^2.
        let a = disk_mass_props(1.0, 0.0, [1.0, 0.0, 0.0]);
        let b = disk_mass_props(1.0, 0.0, [-1.0, 0.0, 0.0]);
        let c = a.combine(&b);
        assert!((c.mass_kg - 2.0).abs() < 1e-12);
        assert!(c.com_m[0].abs() < 1e-12);
        assert!((c.inertia_kgm2[2][2] - 2.0).abs() < 1e-12);
    }
}
