//! Exact planar kinematics of the chain from its generalised coordinates.
//!
//! Body `b` turns by the absolute angle `Theta_b = theta + phi_1 + .. + phi_b`. A point fixed on body
//! `b` at rest offset `o` from joint `b` is at `p = sum_{j<b} R(Theta_j) l_j + R(Theta_b) o`, where
//! `l_j = a_{j+1} - a_j` joins consecutive joints; differentiating,
//! `p' = sum Theta_j' J R l` and `p'' = sum (Theta_j'' J R l - Theta_j'^2 R l)` (`J` = rotation by
//! +90 degrees). These are exact (not linearised): the rapier backend reports its coordinates and
//! these functions turn them into poses, tip motion and energy, identically for every backend.

use super::model::LinkModel;

/// Planar vector.
pub type V2 = [f64; 2];

fn rot(a: f64, v: V2) -> V2 {
    let (s, c) = a.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

fn perp(v: V2) -> V2 {
    [-v[1], v[0]]
}

/// Position, velocity and acceleration of the tip point, and the acceleration resolved in the tip
/// body's frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TipKinematics {
    /// Position in the plane frame (m).
    pub position_m: V2,
    /// Velocity (m/s).
    pub velocity_mps: V2,
    /// Acceleration (m/s^2).
    pub acceleration_mps2: V2,
    /// Acceleration along the tip body's `+y` (tangential, positive with increasing angle) (m/s^2).
    pub tangential_mps2: f64,
    /// Acceleration along the tip body's `+x` (radial, positive outwards) (m/s^2).
    pub radial_mps2: f64,
    /// Deflection of the tip from the line through the hub at angle `theta` (m).
    pub deflection_m: f64,
}

/// What the run loop reads of the tip: deflection and the acceleration at the sensor, resolved in
/// the tip body's frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TipReading {
    /// Deflection of the tip from the line through the hub at angle `theta` (m).
    pub deflection_m: f64,
    /// Acceleration at the sensor along the tip body's `+y` (m/s^2).
    pub tangential_mps2: f64,
    /// Acceleration at the sensor along the tip body's `+x`, outwards (m/s^2).
    pub radial_mps2: f64,
}

impl From<TipKinematics> for TipReading {
    fn from(t: TipKinematics) -> Self {
        Self { deflection_m: t.deflection_m, tangential_mps2: t.tangential_mps2, radial_mps2: t.radial_mps2 }
    }
}

/// The tip's outputs linearised about the straight rest configuration (relative angles, rates and
/// accelerations small; the hub angle arbitrary, since frames turn with it): what a linear model
/// of the chain gives.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearTip {
    /// Deflection = `deflection_rest_m + deflection_per_q . q` (the hub entry is 0).
    pub deflection_per_q: Vec<f64>,
    /// Deflection at rest (m): 0 for a straight chain.
    pub deflection_rest_m: f64,
    /// Tangential acceleration at the sensor = `tangential_per_qdd . q''`.
    pub tangential_per_qdd: Vec<f64>,
    /// Lever of each body's absolute rate in the radial acceleration of the straight chain:
    /// `radial = -sum_b lever_b (theta_0' + .. + theta_b')^2`.
    pub radial_lever_m: Vec<f64>,
}

/// Pose of one body's joint frame in the plane.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlanarPose {
    /// Joint position (m).
    pub position_m: V2,
    /// Absolute angle (rad).
    pub angle_rad: f64,
}

/// Precomputed planar geometry of a [`LinkModel`].
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarChain {
    /// `l_b`: from joint b to joint b+1 (the tip for the last body), rest frame (m).
    pub links_m: Vec<V2>,
    /// Centre of mass of body b relative to joint b (m).
    pub com_offset_m: Vec<V2>,
    /// Mass of body b (kg).
    pub mass_kg: Vec<f64>,
    /// Centroidal inertia of body b about the axis (kg m^2).
    pub izz_kgm2: Vec<f64>,
    /// Joint stiffnesses, hub first (N m/rad).
    pub stiffness: Vec<f64>,
    /// Spring rest angles, hub first (rad).
    pub reference_rad: Vec<f64>,
}

impl PlanarChain {
    /// Geometry of `model`.
    pub fn new(model: &LinkModel) -> Self {
        let nb = model.bodies.len();
        let a = |j: usize| {
            let p = model.joint_position_m(j);
            [p[0], p[1]]
        };
        let links = (0..nb)
            .map(|b| {
                let next = if b + 1 < nb { a(b + 1) } else { [model.tip_m[0], model.tip_m[1]] };
                [next[0] - a(b)[0], next[1] - a(b)[1]]
            })
            .collect();
        let com = model
            .bodies
            .iter()
            .enumerate()
            .map(|(b, body)| [body.mass.com_m[0] - a(b)[0], body.mass.com_m[1] - a(b)[1]])
            .collect();
        Self {
            links_m: links,
            com_offset_m: com,
            mass_kg: model.bodies.iter().map(|b| b.mass.mass_kg).collect(),
            izz_kgm2: model.bodies.iter().map(|b| b.mass.inertia_kgm2[2][2]).collect(),
            stiffness: model.stiffness_vector(),
            reference_rad: std::iter::once(0.0).chain(model.elastic.iter().map(|j| j.spring_reference_rad)).collect(),
        }
    }

    /// Absolute angle of every body, and its first two derivatives, into the given buffers.
    fn absolute(q: &[f64], out: &mut [f64]) {
        let mut acc = 0.0;
        for (o, v) in out.iter_mut().zip(q) {
            acc += v;
            *o = acc;
        }
    }

    /// Joint-frame poses of every body.
    pub fn poses(&self, q: &[f64]) -> Vec<PlanarPose> {
        let mut th = vec![0.0; q.len()];
        Self::absolute(q, &mut th);
        let mut p = [0.0, 0.0];
        let mut out = Vec::with_capacity(q.len());
        for (b, &t) in th.iter().enumerate() {
            out.push(PlanarPose { position_m: p, angle_rad: t });
            let l = rot(t, self.links_m[b]);
            p = [p[0] + l[0], p[1] + l[1]];
        }
        out
    }

    /// Kinematics of a point on body `body` at rest offset `offset_m` from its joint.
    fn point(&self, body: usize, offset_m: V2, q: &[f64], qd: &[f64], qdd: &[f64]) -> (V2, V2, V2) {
        let (mut th, mut w, mut al) = (0.0, 0.0, 0.0);
        let (mut p, mut v, mut a) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        for b in 0..=body {
            th += q[b];
            w += qd[b];
            al += qdd[b];
            let l = rot(th, if b == body { offset_m } else { self.links_m[b] });
            let jl = perp(l);
            for i in 0..2 {
                p[i] += l[i];
                v[i] += w * jl[i];
                a[i] += al * jl[i] - w * w * l[i];
            }
        }
        (p, v, a)
    }

    /// Tip kinematics.
    pub fn tip(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> TipKinematics {
        self.tip_inset(q, qd, qdd, 0.0)
    }

    /// Kinematics of the point `inset_m` inwards from the tip along the last body (where an
    /// accelerometer is mounted); the deflection is still the tip's.
    pub fn tip_inset(&self, q: &[f64], qd: &[f64], qdd: &[f64], inset_m: f64) -> TipKinematics {
        let last = q.len() - 1;
        let l = self.links_m[last];
        let len = (l[0] * l[0] + l[1] * l[1]).sqrt();
        let scale = if len > 0.0 { (len - inset_m).max(0.0) / len } else { 0.0 };
        let (p, v, a) = self.point(last, [l[0] * scale, l[1] * scale], q, qd, qdd);
        let (p_tip, _, _) = if inset_m == 0.0 { (p, v, a) } else { self.point(last, l, q, qd, qdd) };
        let theta_tip: f64 = q.iter().sum();
        let ex = rot(theta_tip, [1.0, 0.0]);
        let ey = perp(ex);
        let hub_y = rot(q[0], [0.0, 1.0]);
        TipKinematics {
            position_m: p,
            velocity_mps: v,
            acceleration_mps2: a,
            tangential_mps2: a[0] * ey[0] + a[1] * ey[1],
            radial_mps2: a[0] * ex[0] + a[1] * ex[1],
            deflection_m: p_tip[0] * hub_y[0] + p_tip[1] * hub_y[1],
        }
    }

    /// The tip's outputs to first order about the straight configuration, for the sensor `inset_m`
    /// inwards from the tip: with `Theta_b` the absolute angles and every relative angle zero, the
    /// tangential acceleration is `sum_b Theta_b'' l_b,x` and the deflection `sum_b (Theta_b -
    /// theta) l_b,x + l_b,y` (the rate-squared terms are of second order). The radial acceleration
    /// has no first-order part; its leading term, `-sum_b Theta_b'^2 l_b,x`, is kept as levers.
    pub fn linear_tip(&self, inset_m: f64) -> LinearTip {
        let n = self.links_m.len();
        let last = n - 1;
        let l = self.links_m[last];
        let len = (l[0] * l[0] + l[1] * l[1]).sqrt();
        let scale = if len > 0.0 { (len - inset_m).max(0.0) / len } else { 0.0 };
        let sensor_x: Vec<f64> =
            (0..n).map(|b| if b == last { self.links_m[b][0] * scale } else { self.links_m[b][0] }).collect();
        // Theta_b'' = sum_{j <= b} q_j'': the coefficient of q_j'' is the sum of the levers outboard.
        let tangential_per_qdd = (0..n).map(|j| sensor_x[j..].iter().sum()).collect();
        let deflection_per_q =
            (0..n).map(|j| if j == 0 { 0.0 } else { self.links_m[j..].iter().map(|l| l[0]).sum() }).collect();
        LinearTip {
            deflection_per_q,
            deflection_rest_m: self.links_m.iter().map(|l| l[1]).sum(),
            tangential_per_qdd,
            radial_lever_m: sensor_x,
        }
    }

    /// The tip's distance from the hub axis with every relative angle zero (m).
    pub fn straight_tip_radius_m(&self) -> f64 {
        let (x, y) = self.links_m.iter().fold((0.0, 0.0), |(x, y), l| (x + l[0], y + l[1]));
        (x * x + y * y).sqrt()
    }

    /// Exact kinetic energy (J).
    pub fn kinetic_energy_j(&self, q: &[f64], qd: &[f64]) -> f64 {
        let zeros = vec![0.0; q.len()];
        let mut w = 0.0;
        let mut e = 0.0;
        for b in 0..q.len() {
            w += qd[b];
            let (_, v, _) = self.point(b, self.com_offset_m[b], q, qd, &zeros);
            e += 0.5 * self.mass_kg[b] * (v[0] * v[0] + v[1] * v[1]) + 0.5 * self.izz_kgm2[b] * w * w;
        }
        e
    }

    /// Spring energy (J).
    pub fn spring_energy_j(&self, q: &[f64]) -> f64 {
        q.iter().zip(&self.stiffness).zip(&self.reference_rad).map(|((q, k), r)| 0.5 * k * (q - r) * (q - r)).sum()
    }

    /// Centre of mass of every body in the plane (m).
    pub fn com_positions_m(&self, q: &[f64]) -> Vec<V2> {
        let zeros = vec![0.0; q.len()];
        (0..q.len()).map(|b| self.point(b, self.com_offset_m[b], q, &zeros, &zeros).0).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::beam::BeamSpec;
    use crate::plant::lumped::LumpedModel;

    #[test]
    fn kinetic_energy_at_rest_configuration_equals_the_lumped_quadratic_form() {
        // At q = 0 the exact kinetic energy is q'^T M q' / 2 with the linearised M.
        let model = BeamSpec::default_device(4).build().unwrap();
        let chain = PlanarChain::new(&model);
        let lm = LumpedModel::from_model(&model);
        let q = vec![0.0; 5];
        let qd = [0.3, -0.2, 0.5, 0.1, -0.4];
        let exact = chain.kinetic_energy_j(&q, &qd);
        let linear = lm.kinetic_energy_j(&qd);
        assert!((exact / linear - 1.0).abs() < 1e-12, "{exact} vs {linear}");
    }

    #[test]
    fn the_linear_tip_is_the_first_order_of_the_exact_one() {
        // Small relative angles and accelerations, a large hub angle (frames turn with it) and no
        // rates: the linear rows agree with the exact kinematics to second order in the small
        // quantities (here 1e-4, so within 1e-7 relative), and the radial levers give the exact
        // centripetal term of a straight link spinning at w.
        let model = BeamSpec::default_device(4).build().unwrap();
        let chain = PlanarChain::new(&model);
        let lin = chain.linear_tip(0.01);
        let q = [1.3, 1e-4, -2e-4, 1.5e-4, 1e-4];
        let qdd = [2.0, 1e-3, -3e-3, 2e-3, 1e-3];
        let exact = chain.tip_inset(&q, &[0.0; 5], &qdd, 0.01);
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let defl = lin.deflection_rest_m + dot(&lin.deflection_per_q, &q);
        let tang = dot(&lin.tangential_per_qdd, &qdd);
        assert!((defl - exact.deflection_m).abs() < 1e-7 * exact.deflection_m.abs(), "{defl} vs {exact:?}");
        assert!((tang - exact.tangential_mps2).abs() < 1e-6 * exact.tangential_mps2.abs(), "{tang} vs {exact:?}");
        let w = 2.5;
        let spin = chain.tip_inset(&[0.4, 0.0, 0.0, 0.0, 0.0], &[w, 0.0, 0.0, 0.0, 0.0], &[0.0; 5], 0.01);
        let radial = -lin.radial_lever_m.iter().map(|l| l * w * w).sum::<f64>();
        assert!((radial - spin.radial_mps2).abs() < 1e-12, "{radial} vs {}", spin.radial_mps2);
    }

    #[test]
    fn rigid_rotation_gives_centripetal_tip_acceleration() {
        // Straight link spinning at w: radial acceleration -w^2 L, tangential alpha L.
        let model = BeamSpec::default_device(3).build().unwrap();
        let chain = PlanarChain::new(&model);
        let tip = chain.tip(&[0.7, 0.0, 0.0, 0.0], &[2.0, 0.0, 0.0, 0.0], &[3.0, 0.0, 0.0, 0.0]);
        assert!((tip.radial_mps2 + 4.0 * 0.5).abs() < 1e-12);
        assert!((tip.tangential_mps2 - 3.0 * 0.5).abs() < 1e-12);
        assert!(tip.deflection_m.abs() < 1e-15);
    }
}
