//! A controller named by its parameters, and built without a heap: what a scenario, a
//! configuration message or a firmware's constants hold.

use crate::estimators::EstimatorParams;
use crate::pid::{HubPid, PidParams};
use crate::smc::{AdaptiveSmc, Intelligent, SmcParams};
use crate::{Command, Controller, Measurement, ParamError, Real, Reference};

/// The controller and its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "kebab-case"))]
pub enum ControllerSpec {
    /// The paper's intelligent controller (sliding modes + Gaussian network).
    Intelligent(SmcParams),
    /// The paper's adaptive sliding-mode baseline.
    Adaptive(SmcParams),
    /// Collocated hub PID.
    Pid(PidParams),
    /// No law: an open-loop experiment, whose command the host plays (a rig's identification run:
    /// a square wave, a chirp); the estimators still run, for what is recorded. [`ControllerSpec::build`]
    /// refuses it ([`ParamError::NoLaw`]).
    OpenLoop(OpenLoopParams),
}

/// An open-loop experiment's parameters: the estimators its recorded estimates come from.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct OpenLoopParams {
    /// The estimators in front of the (absent) law. (default: [`EstimatorParams::default`])
    pub estimator: EstimatorParams,
}

/// Neuron counts [`AnyController`] can hold (N is a const generic of the controller).
pub const SUPPORTED_NEURON_COUNTS: [usize; 8] = [1, 3, 5, 7, 9, 11, 15, 21];

impl ControllerSpec {
    /// Checks the parameters, and that [`AnyController`] holds the neuron count.
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            ControllerSpec::Intelligent(p) => {
                p.validate()?;
                if !SUPPORTED_NEURON_COUNTS.contains(&p.neuron_count) {
                    return Err(ParamError::UnsupportedNeuronCount { got: p.neuron_count });
                }
                Ok(())
            }
            ControllerSpec::Adaptive(p) => p.validate(),
            ControllerSpec::Pid(p) => p.validate(),
            ControllerSpec::OpenLoop(p) => p.estimator.validate(),
        }
    }

    /// The estimators in front of the law (every kind has them).
    pub fn estimator(&self) -> &EstimatorParams {
        match self {
            ControllerSpec::Intelligent(p) | ControllerSpec::Adaptive(p) => &p.estimator,
            ControllerSpec::Pid(p) => &p.estimator,
            ControllerSpec::OpenLoop(p) => &p.estimator,
        }
    }

    /// The same, to change.
    pub fn estimator_mut(&mut self) -> &mut EstimatorParams {
        match self {
            ControllerSpec::Intelligent(p) | ControllerSpec::Adaptive(p) => &mut p.estimator,
            ControllerSpec::Pid(p) => &mut p.estimator,
            ControllerSpec::OpenLoop(p) => &mut p.estimator,
        }
    }

    /// The controller's kind, as scenario files name it.
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerSpec::Intelligent(_) => "intelligent",
            ControllerSpec::Adaptive(_) => "adaptive",
            ControllerSpec::Pid(_) => "pid",
            ControllerSpec::OpenLoop(_) => "open-loop",
        }
    }

    /// The controller these parameters name, in arithmetic `F`.
    pub fn build<F: Real>(&self) -> Result<AnyController<F>, ParamError> {
        macro_rules! intelligent {
            ($p:expr, $($n:literal => $v:ident),*) => {
                match $p.neuron_count {
                    $($n => AnyController::$v(Intelligent::<F, $n>::intelligent(*$p)?),)*
                    got => return Err(ParamError::UnsupportedNeuronCount { got }),
                }
            };
        }
        Ok(match self {
            ControllerSpec::Intelligent(p) => intelligent!(p,
                1 => Intelligent1, 3 => Intelligent3, 5 => Intelligent5, 7 => Intelligent7,
                9 => Intelligent9, 11 => Intelligent11, 15 => Intelligent15, 21 => Intelligent21),
            ControllerSpec::Adaptive(p) => AnyController::Adaptive(AdaptiveSmc::<F>::adaptive(*p)?),
            ControllerSpec::Pid(p) => AnyController::Pid(HubPid::<F>::new(*p)?),
            ControllerSpec::OpenLoop(_) => return Err(ParamError::NoLaw),
        })
    }
}

/// Any controller a [`ControllerSpec`] names, held by value (no heap): the size of the largest.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum AnyController<F> {
    /// Intelligent, 1 neuron.
    Intelligent1(Intelligent<F, 1>),
    /// Intelligent, 3 neurons.
    Intelligent3(Intelligent<F, 3>),
    /// Intelligent, 5 neurons.
    Intelligent5(Intelligent<F, 5>),
    /// Intelligent, 7 neurons (published).
    Intelligent7(Intelligent<F, 7>),
    /// Intelligent, 9 neurons.
    Intelligent9(Intelligent<F, 9>),
    /// Intelligent, 11 neurons.
    Intelligent11(Intelligent<F, 11>),
    /// Intelligent, 15 neurons.
    Intelligent15(Intelligent<F, 15>),
    /// Intelligent, 21 neurons.
    Intelligent21(Intelligent<F, 21>),
    /// The adaptive baseline.
    Adaptive(AdaptiveSmc<F>),
    /// The hub PID.
    Pid(HubPid<F>),
}

macro_rules! each {
    ($self:expr, $c:ident => $e:expr) => {
        match $self {
            AnyController::Intelligent1($c) => $e,
            AnyController::Intelligent3($c) => $e,
            AnyController::Intelligent5($c) => $e,
            AnyController::Intelligent7($c) => $e,
            AnyController::Intelligent9($c) => $e,
            AnyController::Intelligent11($c) => $e,
            AnyController::Intelligent15($c) => $e,
            AnyController::Intelligent21($c) => $e,
            AnyController::Adaptive($c) => $e,
            AnyController::Pid($c) => $e,
        }
    };
}

impl<F: Real> Controller<F> for AnyController<F> {
    fn step(&mut self, m: &Measurement<F>, r: &Reference<F>) -> Command<F> {
        each!(self, c => c.step(m, r))
    }
    fn reset(&mut self) {
        each!(self, c => c.reset())
    }
    fn weights(&self) -> &[F] {
        each!(self, c => c.weights())
    }
}
