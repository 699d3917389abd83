"""flexlink's closed loop as a gymnasium environment (``pip install flexlink[gym]``).

The agent sees what the hardware gives (the encoder's angle, the tip accelerometer) and the
reference, and sets the command at each control sample. Episodes follow gymnasium's conventions:
the scenario's time running out *truncates* an episode (a time limit: the state would go on), the
simulation diverging or the hub leaving ``max_angle_rad`` *terminates* it (a failure, scored
``failure_reward``).

The reward at each step is::

    -(tracking_weight * |angle - reference| + vibration_weight * |tip deflection| / L
      + command_weight * (u / max_command)^2)

with the encoder's angle and the reference in rad, the *true* tip deflection over the link's
length L (rad: the environment knows the truth, the agent does not see it) and the command as a
fraction of its range. The defaults (1, 0, 0) are the tracking error alone.

Shipped scenarios are registered: ``gymnasium.make("flexlink/hub-pd-v0")``,
``"flexlink/paper-intelligent-v0"``, ... (``flexlink.gym.IDS``), each taking the keyword arguments
of ``FlexlinkEnv`` and ``set={...}`` overrides (``set={"physics.backend": "lumped"}``).
"""

from pathlib import Path

import gymnasium as gym
import numpy as np

from . import RunError, Sim, load

__all__ = ["FlexlinkEnv", "IDS", "SHIPPED", "make_scenario_env", "scenario_file"]

#: Standard gravity (m/s^2), the accelerometer's range unit.
G0 = 9.80665

_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


class FlexlinkEnv(gym.Env):
    """``FlexlinkEnv(scenario, max_command=3.0, max_angle_rad=2 pi, tracking_weight=1.0,
    vibration_weight=0.0, command_weight=0.0, failure_reward=-100.0, render_mode=None)``.

    Observation (float32): ``[hub_angle_rad, tip_accel_mps2, reference_rad, reference_radps,
    reference_radps2]``, bounded by ``max_angle_rad``, the accelerometer's range (``range_g`` g)
    and the largest reference the scenario takes (5% over). Action (float32, in ``[-1, 1]``): the
    command as a fraction of ``max_command``. ``info`` holds the time and the truth (hub angle and
    rate, tip deflection and acceleration), and ``error`` on a failure.
    """

    metadata = {"render_modes": [], "render_fps": None}

    def __init__(
        self,
        scenario,
        max_command=3.0,
        max_angle_rad=2 * np.pi,
        tracking_weight=1.0,
        vibration_weight=0.0,
        command_weight=0.0,
        failure_reward=-100.0,
        render_mode=None,
    ):
        super().__init__()
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: FlexlinkEnv renders nothing (record an MCAP with flexlink.run)")
        self.render_mode = None
        self.scenario = scenario
        self.sim = Sim(scenario)
        self.max_command = float(max_command)
        self.max_angle_rad = float(max_angle_rad)
        self.weights = (float(tracking_weight), float(vibration_weight), float(command_weight))
        self.failure_reward = float(failure_reward)
        self.link_length_m = float(scenario.value("model.beam.length_m") or 1.0)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        accel = float(scenario.value("sensors.accel.range_g") or 2) * G0
        pos, vel, acc = scenario.reference_bounds()
        high = np.array([self.max_angle_rad, accel, 1.05 * pos + 1e-6, 1.05 * vel + 1e-6, 1.05 * acc + 1e-6],
                        dtype=np.float32)
        self.observation_space = gym.spaces.Box(-high, high, dtype=np.float32)
        self._obs = None

    @staticmethod
    def _vector(o):
        return np.array(
            [o.hub_angle_rad, o.tip_accel_mps2, o.reference_rad, o.reference_radps, o.reference_radps2],
            dtype=np.float32,
        )

    @staticmethod
    def _info(o):
        t = o.truth
        return {
            "t_secs": o.t_secs,
            "hub_angle_rad": t.hub_angle_rad,
            "hub_rate_radps": t.hub_rate_radps,
            "tip_deflection_m": t.tip_deflection_m,
            "tip_accel_mps2": t.tip_accel_mps2,
        }

    def _clipped(self, o):
        return np.clip(self._vector(o), self.observation_space.low, self.observation_space.high)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(0, 2**63 - 1))
        self._obs = self.sim.reset(seed=seed)
        return self._clipped(self._obs), self._info(self._obs)

    def reward(self, obs, u):
        """The reward of arriving at observation ``obs`` under command ``u`` (the module's formula)."""
        wt, wv, wu = self.weights
        e = abs(obs.hub_angle_rad - obs.reference_rad)
        v = abs(obs.truth.tip_deflection_m) / self.link_length_m
        return -(wt * e + wv * v + wu * (u / self.max_command) ** 2)

    def step(self, action):
        u = self.max_command * float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -1.0, 1.0))
        try:
            nxt = self.sim.step(u)
        except RunError as e:
            # A failure: terminated, scored, the last observation kept.
            return self._clipped(self._obs), self.failure_reward, True, False, {**self._info(self._obs), "error": str(e)}
        if nxt is None:
            # The scenario's time is up: a time limit, not a failure.
            return self._clipped(self._obs), 0.0, False, True, self._info(self._obs)
        self._obs = nxt
        if abs(nxt.hub_angle_rad) > self.max_angle_rad:
            info = {**self._info(nxt), "error": f"the hub left |angle| <= {self.max_angle_rad} rad"}
            return self._clipped(nxt), self.failure_reward, True, False, info
        return self._clipped(nxt), float(self.reward(nxt, u)), False, False, self._info(nxt)


#: The shipped scenarios (``scenarios/*.toml`` of a clone), each registered as ``flexlink/<name>-v0``.
SHIPPED = (
    "elements-study",
    "higher-modes",
    "hub-pd",
    "paper-adaptive",
    "paper-as-run-adaptive",
    "paper-as-run-adaptive-facts",
    "paper-as-run-adaptive-two-inertia",
    "paper-as-run-adaptive-two-inertia-facts",
    "paper-as-run-intelligent",
    "paper-as-run-intelligent-facts",
    "paper-as-run-intelligent-two-inertia",
    "paper-as-run-intelligent-two-inertia-facts",
    "paper-intelligent",
    "rotary-flexible-link",
)


def scenario_file(name):
    """Where the shipped scenario ``name`` is: in ``$FLEXLINK_SCENARIOS``, else in the ``scenarios/``
    folder of the working folder or one above it, else in the clone this package was built from."""
    import os

    places = []
    if os.environ.get("FLEXLINK_SCENARIOS"):
        places.append(Path(os.environ["FLEXLINK_SCENARIOS"]))
    here = Path.cwd().resolve()
    places += [d / "scenarios" for d in (here, *here.parents)]
    places.append(_SCENARIOS)
    for d in places:
        f = d / f"{name}.toml"
        if f.is_file():
            return f
    raise FileNotFoundError(
        f"the shipped scenario {name}.toml is in none of {', '.join(str(p) for p in places[:3])}, ...: "
        "run from a clone of flexlink or set FLEXLINK_SCENARIOS to its scenarios/ folder"
    )


def make_scenario_env(scenario_file, set=None, **kwargs):
    """A ``FlexlinkEnv`` of a scenario file with overrides: what the registered ids make."""
    return FlexlinkEnv(load(scenario_file, set=set), **kwargs)


def _make_shipped(*, name: str = "hub-pd", set=None, **kwargs) -> FlexlinkEnv:
    return make_scenario_env(scenario_file(name), set=set, **kwargs)


#: The registered ids, ``flexlink/<name>-v0`` for each shipped scenario.
IDS = tuple(f"flexlink/{n}-v0" for n in SHIPPED)

for _name, _id in zip(SHIPPED, IDS):
    if _id not in gym.registry:
        gym.register(id=_id, entry_point=_make_shipped, kwargs={"name": _name})
