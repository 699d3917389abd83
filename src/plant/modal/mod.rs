//! The lumped model as a simulation backend, stepped in its modal coordinates: exact for a torque
//! held over each step, any step length at O(N), no per-length cache, no allocation per step.
//!
//! With `q = Phi eta` on the undamped modes (mass-normalised, [`crate::plant::lumped::LumpedModel::modes`] for the
//! flexible ones and the rigid hub mode `e_0 / sqrt(M_00)` exactly), `M q'' + D q' + K q = b tau`
//! becomes `eta'' + C eta' + Omega^2 eta = Phi^T b tau` with `C = Phi^T D Phi`. The state
//! `x = [Omega_f eta_f, eta']` (energy-scaled, `2N + 1` long; the rigid mode's position `eta_0` apart,
//! since it feeds nothing back) obeys `x' = A x + B tau` with `A` nearly skew-symmetric, so its
//! eigenvectors are well conditioned. In the coordinates `z = V^-1 x` of its eigenvectors
//! (`A = V Lambda V^-1`), a step of any length `h` under a held torque is, per mode,
//!
//! `z <- e^{lambda h} z + beta h phi_1(lambda h) tau`, with `phi_1(x) = (e^x - 1)/x`,
//!
//! and the rigid position integrates its rate exactly,
//! `eta_0 += sum_k v_k (z_k h phi_1(lambda_k h) + beta_k tau h^2 phi_2(lambda_k h))`,
//! `phi_2(x) = (e^x - 1 - x)/x^2`. Conjugate pairs are carried by one member (twice its real part),
//! so a step is about `N + 1` complex multiply-adds; the coefficients of the last step length are
//! kept, so equal steps cost no exponentials.
//!
//! Outputs are rows over the modal coordinates, formed once: any linear function of `q`, `q'` or
//! `q''` (the hub angle and rate, the tip's deflection and tangential acceleration, the energy of
//! each undamped mode) costs one pass over the modes that carry it (one pair for each mode's energy
//! when the damping is proportional). The full state is reconstructed only when asked
//! ([`ModalStepper::state`]).
//!
//! [`numerics`] holds the complex arithmetic, [`form`] the modal form and its output rows,
//! [`stepper`] the stepper itself.

pub mod form;
pub mod numerics;
pub mod stepper;

pub use form::{Order, OutputRow};
pub use numerics::ModalError;
pub use stepper::{ModalStepper, StepStart};
