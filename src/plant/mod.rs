//! The plant: the flexible link and the engines that move it.
//!
//! Owns the one model of the link ([`model::LinkModel`]), the files it comes from ([`urdf`], the beam
//! generator [`beam`]), the backends that step it ([`chain`]: rapier; [`lumped`]: the exact linear
//! model, stepped in its modes by [`modal`]; [`Plant`] picks one), its planar [`kinematics`], its [`modes`] and the continuum reference
//! ([`continuum`]). It knows nothing of sensors, controllers, scenarios or the run loop.

pub mod backend;
pub mod beam;
pub mod chain;
pub mod continuum;
pub mod geometry;
pub mod kinematics;
pub mod lumped;
pub mod modal;
pub mod model;
pub mod modes;
pub mod range;
pub mod urdf;

pub use backend::Plant;
