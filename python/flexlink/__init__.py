"""flexlink: single-link flexible manipulators in closed loop, from Python.

A Rust core (the same code as the ``flexlink`` command line) with a thin layer:

- ``load(path, set={...})`` reads and checks a scenario, with overrides as ``--set`` applies them;
- ``run(scenario, controller=None, mcap=None, csv=None)`` runs it closed loop, with its own
  controller or yours (a callable, or an object with ``step``, called at every control sample with
  an ``Observation``), and returns every logged column as a NumPy array and the metrics;
- ``Sim(scenario)`` is the same loop stepped from Python: ``reset(seed)``, ``step(u)``;
- ``VecSim(scenario, K)`` steps K copies of it in one call, scored for learning;
- ``Estimator(scenario)`` gives the controller crate's estimators as the scenario configures them;
- ``linearize(scenario)`` gives the plant as a linear model, continuous and discretised;
- ``sweep(...)`` and ``calibrate(...)`` run studies; ``chatter(time, u, span)`` measures a
  command's chatter (a run's metrics carry it over the scenario's ``[metrics]`` span);
- ``flexlink.gym.FlexlinkEnv`` and ``FlexlinkVectorEnv`` (with ``gymnasium`` installed) are its
  environments.

Errors are ``FlexlinkError`` (``ScenarioError``, ``RunError``, ``ControllerError``) carrying
flexlink's messages; Ctrl-C raises ``KeyboardInterrupt``.
"""

from ._flexlink import (
    ControllerError,
    Estimates,
    Estimator,
    FlexlinkError,
    Observation,
    RunError,
    RunResult,
    Scenario,
    ScenarioError,
    Sim,
    Truth,
    VecSim,
    calibrate,
    chatter,
    load,
    run,
    sweep,
)
from ._flexlink import linearize as _linearize

__all__ = [
    "ControllerError",
    "Estimates",
    "Estimator",
    "FlexlinkError",
    "LinearModel",
    "Observation",
    "RunError",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "Sim",
    "Truth",
    "VecSim",
    "calibrate",
    "chatter",
    "linearize",
    "load",
    "run",
    "sweep",
]


class LinearModel:
    """The plant as a linear model (``flexlink linearize``).

    ``A, B, C, D`` is the continuous model ``x' = A x + B w``, ``y = C x + D w`` (it unpacks as that
    tuple); ``Ad, Bd, Cd, Dd`` its zero-order-hold discretisation at ``dt``, the control period.
    The inputs are ``w = [u, hub_torque_nm]``, the outputs ``[hub_angle_rad, tip_deflection_m,
    tip_accel_mps2]``; ``states``, ``inputs`` and ``outputs`` name them. ``control.ss(*m)`` and
    ``control.ss(*m.discrete)`` build python-control systems.
    """

    def __init__(self, d):
        self.A, self.B, self.C, self.D = d["A"], d["B"], d["C"], d["D"]
        self.Ad, self.Bd, self.Cd, self.Dd = d["Ad"], d["Bd"], d["Cd"], d["Dd"]
        self.dt = d["dt"]
        self.states, self.inputs, self.outputs = d["states"], d["inputs"], d["outputs"]

    @property
    def continuous(self):
        """``(A, B, C, D)``."""
        return (self.A, self.B, self.C, self.D)

    @property
    def discrete(self):
        """``(Ad, Bd, Cd, Dd, dt)``."""
        return (self.Ad, self.Bd, self.Cd, self.Dd, self.dt)

    def __iter__(self):
        return iter(self.continuous)

    def __len__(self):
        return 4

    def __getitem__(self, i):
        """``m[0]`` is ``A``, ... ``m[3]`` is ``D``, slices too: as the tuple ``(A, B, C, D)``."""
        return self.continuous[i]

    def __repr__(self):
        return f"LinearModel({len(self.states)} states, inputs {self.inputs}, outputs {self.outputs}, dt={self.dt})"


def linearize(scenario):
    """The plant of ``scenario`` as a ``LinearModel`` (the lumped chain with the actuator's linear
    part, about the straight link at rest)."""
    return LinearModel(_linearize(scenario))
