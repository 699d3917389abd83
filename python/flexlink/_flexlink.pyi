"""Types of flexlink's extension module (the Rust core): what ``flexlink`` re-exports."""

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "ControllerError",
    "Estimates",
    "Estimator",
    "FlexlinkError",
    "Observation",
    "RunError",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "Sim",
    "VecSim",
    "Truth",
    "calibrate",
    "chatter",
    "linearize",
    "load",
    "run",
    "sweep",
]

_Path = str | os.PathLike[str]
_Value = float | int | bool | str

class FlexlinkError(Exception): ...
class ScenarioError(FlexlinkError): ...
class RunError(FlexlinkError): ...
class ControllerError(FlexlinkError): ...

@final
class Scenario:
    """A scenario, checked and resolved against its files."""

    @property
    def file(self) -> str: ...
    @property
    def text(self) -> str: ...
    @property
    def urdf(self) -> str: ...
    @property
    def duration_secs(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def period_secs(self) -> float: ...
    @property
    def controller_kind(self) -> str: ...
    @property
    def elements(self) -> int: ...
    def value(self, key: str) -> _Value | None: ...
    def reference_bounds(self) -> tuple[float, float, float]: ...

@final
class Estimates:
    """The estimates the scenario's estimators made of a sample."""

    @property
    def dt_secs(self) -> float: ...
    @property
    def theta_rad(self) -> float: ...
    @property
    def theta_dot_radps(self) -> float: ...
    @property
    def theta_ddot_radps2(self) -> float: ...
    @property
    def tip_accel_mps2(self) -> float: ...
    @property
    def phi_rad(self) -> float: ...
    @property
    def phi_dot_radps(self) -> float: ...
    @property
    def phi_ddot_radps2(self) -> float: ...

@final
class Truth:
    """The plant's truth at a sample."""

    @property
    def hub_angle_rad(self) -> float: ...
    @property
    def hub_rate_radps(self) -> float: ...
    @property
    def tip_deflection_m(self) -> float: ...
    @property
    def tip_accel_mps2(self) -> float: ...

@final
class Observation:
    """One control sample: what the controller may see, the reference, and (in a Sim) the truth."""

    @property
    def t_secs(self) -> float: ...
    @property
    def timestamp_us(self) -> int: ...
    @property
    def hub_angle_rad(self) -> float: ...
    @property
    def tip_accel_mps2(self) -> float: ...
    @property
    def link_deflection_rad(self) -> float | None: ...
    @property
    def encoder_count(self) -> int | None: ...
    @property
    def accel_counts(self) -> int | None: ...
    @property
    def reference_rad(self) -> float: ...
    @property
    def reference_radps(self) -> float: ...
    @property
    def reference_radps2(self) -> float: ...
    @property
    def reference_radps3(self) -> float: ...
    @property
    def estimates(self) -> Estimates | None: ...
    @property
    def truth(self) -> Truth | None: ...

@final
class Estimator:
    """The controller crate's estimators, as a scenario configures them."""

    def __new__(cls, scenario: Scenario) -> Estimator: ...
    def update(self, obs: Observation) -> Estimates: ...
    def reset(self) -> None: ...

@final
class Sim:
    """The closed loop stepped from Python."""

    def __new__(cls, scenario: Scenario) -> Sim: ...
    def reset(self, seed: int | None = None) -> Observation | None: ...
    def step(self, u: float) -> Observation | None: ...
    @property
    def observation(self) -> Observation | None: ...
    def metrics(self) -> dict[str, Any]: ...

_F64 = npt.NDArray[np.float64]

@final
class VecSim:
    """K copies of the closed loop stepped in one call, scored for learning."""

    def __new__(
        cls,
        scenario: Scenario,
        num_envs: int,
        *,
        max_command: float = 3.0,
        max_angle_rad: float = ...,
        tracking_weight: float = 1.0,
        vibration_weight: float = 0.0,
        command_weight: float = 0.0,
        failure_reward: float = ...,
        randomize: Mapping[str, float] | None = None,
        autoreset_mode: str = "NextStep",
        threads: int | None = None,
    ) -> VecSim: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def threads(self) -> int: ...
    @property
    def observation_names(self) -> list[str]: ...
    @property
    def observation_high(self) -> list[float]: ...
    @property
    def truth_names(self) -> list[str]: ...
    @property
    def randomized(self) -> list[str]: ...
    @property
    def max_command(self) -> float: ...
    def reward(self, hub_angle_rad: float, reference_rad: float, tip_deflection_m: float, u: float) -> float: ...
    def reset(self, seeds: Sequence[int] | None = None) -> tuple[npt.NDArray[np.float32], dict[str, Any]]: ...
    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[
        npt.NDArray[np.float32], _F64, npt.NDArray[np.bool_], npt.NDArray[np.bool_], dict[str, Any]
    ]: ...
    def step1(self, action: float | npt.ArrayLike) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]: ...

@final
class RunResult:
    """A closed-loop run's columns and metrics."""

    columns: dict[str, npt.NDArray[Any]]
    metrics: dict[str, Any]
    categories: dict[str, list[str]]
    @property
    def samples(self) -> int: ...
    def __getitem__(self, key: str, /) -> npt.NDArray[Any]: ...
    def keys(self) -> Any: ...

_Controller = Callable[[Observation], float] | Any

def load(path: _Path, set: Mapping[str, Any] | None = None) -> Scenario: ...
def run(
    scenario: Scenario,
    controller: _Controller | None = None,
    mcap: _Path | None = None,
    csv: _Path | None = None,
    force: bool = False,
    columns: bool = True,
) -> RunResult: ...
def linearize(scenario: Scenario) -> dict[str, Any]: ...
def sweep(
    scenario: Scenario,
    elements: Sequence[int] | None = None,
    set: Mapping[str, Sequence[Any]] | None = None,
    runs: int = 1,
    jitter: Mapping[str, float] | None = None,
    seed: int = 1,
    jobs: int | None = None,
) -> dict[str, np.ndarray]: ...
def chatter(
    time: Sequence[float] | npt.NDArray[np.float64],
    u: Sequence[float] | npt.NDArray[np.float64],
    span: tuple[float, float] | None = None,
) -> dict[str, Any] | None: ...
def calibrate(
    targets: Sequence[tuple[_Path, _Path]],
    fit: Mapping[str, tuple[float, float]],
    cost: str = "windows",
    window_secs: float = ...,
    validate: Sequence[tuple[_Path, _Path]] = ...,
    fit_span: tuple[float, float] | None = None,
    validate_span: tuple[float, float] | None = None,
    starts: int = ...,
    max_evals: int = ...,
    budget_secs: float = ...,
    draws: int = ...,
    set: Mapping[str, Any] | None = None,
    deflection_weight: float = ...,
    spectral_weight: float = ...,
    chatter_span: tuple[float, float] | None = None,
) -> dict[str, Any]: ...
