"""flexlink's closed loop as gymnasium environments (``pip install flexlink[gym]``).

The agent sees what the hardware gives (the encoder's angle, the tip accelerometer, a strain
gauge where the scenario has one) and the reference, and sets the command at each control sample.
Episodes follow gymnasium's conventions: the scenario's time running out *truncates* an episode (a
time limit: the state would go on), the simulation diverging or the hub leaving ``max_angle_rad``
*terminates* it (a failure, scored ``failure_reward``).

The reward at each step is::

    -(tracking_weight * |angle - reference| + vibration_weight * |tip deflection| / L
      + command_weight * (u / max_command)^2)

with the encoder's angle and the reference in rad, the *true* tip deflection over the link's
length L (rad: the environment knows the truth, the agent does not see it) and the command as a
fraction of its range. The defaults (1, 0, 0) are the tracking error alone.

``FlexlinkVectorEnv(scenario, num_envs=K)`` steps K copies in one call, in Rust, on a thread pool
(gymnasium's ``VectorEnv``, next-step autoreset). Both environments take ``randomize={key: pct}``:
at every episode each named scenario value is drawn afresh as ``value * (1 + pct/100 U(-1, 1))``
(the jitter of ``flexlink sweep --monte-carlo``), and ``info`` reports the draws under their keys.

Shipped scenarios are registered: ``gymnasium.make("flexlink/hub-pd-v0")``,
``"flexlink/paper-intelligent-v0"``, ... (``flexlink.gym.IDS``), each taking the keyword arguments
of ``FlexlinkEnv`` and ``set={...}`` overrides (``set={"physics.backend": "lumped"}``);
``gymnasium.make_vec("flexlink/hub-pd-v0", num_envs=K, vectorization_mode="vector_entry_point")``
makes the vector environment.
"""

from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import VecSim, load

__all__ = ["FlexlinkEnv", "FlexlinkVectorEnv", "IDS", "SHIPPED", "make_scenario_env", "scenario_file"]

_SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

_SHAPING = ("max_command", "max_angle_rad", "tracking_weight", "vibration_weight", "command_weight", "failure_reward")


def _entropy_seeds(n):
    """``n`` seeds from the operating system's entropy (each a 64-bit unsigned number)."""
    return [int(s) for s in np.random.SeedSequence().generate_state(n, np.uint64)]


class FlexlinkEnv(gym.Env):
    """``FlexlinkEnv(scenario, max_command=3.0, max_angle_rad=2 pi, tracking_weight=1.0,
    vibration_weight=0.0, command_weight=0.0, failure_reward=-100.0, randomize=None,
    render_mode=None)``.

    Observation (float32): ``[hub_angle_rad, tip_accel_mps2, reference_rad, reference_radps,
    reference_radps2]`` and ``link_deflection_rad`` last where the scenario has a strain gauge
    (``observation_names``), bounded by ``max_angle_rad``, the accelerometer's range (``range_g``
    g), the largest reference the scenario takes (5% over) and pi/2 for the gauge. Action (float32,
    in ``[-1, 1]``): the command as a fraction of ``max_command``. ``info`` holds the time, the
    truth (hub angle and rate, tip deflection and acceleration), the episode's randomised values
    and ``error`` on a failure.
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
        randomize=None,
        render_mode=None,
    ):
        super().__init__()
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: FlexlinkEnv renders nothing (record an MCAP with flexlink.run)")
        self.render_mode = None
        self.scenario = scenario
        self._core = VecSim(
            scenario,
            1,
            max_command=max_command,
            max_angle_rad=max_angle_rad,
            tracking_weight=tracking_weight,
            vibration_weight=vibration_weight,
            command_weight=command_weight,
            failure_reward=failure_reward,
            randomize=randomize,
            autoreset_mode="Disabled",
            threads=1,
        )
        self.max_command = float(max_command)
        self.max_angle_rad = float(max_angle_rad)
        self.observation_names = tuple(self._core.observation_names)
        high = np.array(self._core.observation_high, dtype=np.float32)
        self.observation_space = gym.spaces.Box(-high, high, dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self._truth_names = tuple(self._core.truth_names)
        self._randomized = tuple(self._core.randomized)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        obs, infos = self._core.reset([int(self.np_random.integers(0, 2**63 - 1))])
        # The step's info, in its order: the truth, the time, the episode's randomised values.
        info = {key: float(infos[key][0]) for key in (*self._truth_names, "t_secs", *self._randomized)}
        return obs[0], info

    def reward(self, hub_angle_rad, reference_rad, tip_deflection_m, u):
        """The reward of a step arriving at that encoder angle, reference and true tip deflection
        under command ``u`` (the module's formula)."""
        return self._core.reward(hub_angle_rad, reference_rad, tip_deflection_m, u)

    def step(self, action):
        return self._core.step1(action)


class FlexlinkVectorEnv(VectorEnv):
    """``FlexlinkVectorEnv(scenario, num_envs=8, threads=None, **kwargs)``: ``num_envs`` copies of
    ``FlexlinkEnv(scenario, **kwargs)`` stepped in one call in Rust, on ``threads`` threads (the
    machine's cores when None).

    gymnasium's ``VectorEnv`` with next-step autoreset: the step after a copy's episode ends starts
    its next episode (its action ignored, reward 0, neither flag set). ``reset(seed=s)`` seeds copy
    ``i`` with ``s + i`` (or ``seed=[s_0, ...]`` one each): every episode's run seed and randomised
    values come from its copy's seeded stream, so a seed reproduces the copy's episodes.
    ``reset()`` without a seed continues each stream. ``infos`` holds, per key an array over the
    copies with its ``_key`` mask: ``t_secs``, the truth (``hub_angle_rad``, ``hub_rate_radps``,
    ``tip_deflection_m``, ``tip_accel_mps2``), each randomised key's episode value, ``run_seed``,
    and ``error`` where a copy failed.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, scenario, num_envs=8, threads=None, render_mode=None, **kwargs):
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: FlexlinkVectorEnv renders nothing")
        unknown = set(kwargs) - set(_SHAPING) - {"randomize"}
        if unknown:
            raise TypeError(f"FlexlinkVectorEnv: unknown arguments {sorted(unknown)}")
        self.scenario = scenario
        self._core = VecSim(scenario, int(num_envs), threads=threads, autoreset_mode="NextStep", **kwargs)
        self.num_envs = self._core.num_envs
        self.render_mode = None
        self.observation_names = tuple(self._core.observation_names)
        high = np.array(self._core.observation_high, dtype=np.float32)
        self.single_observation_space = gym.spaces.Box(-high, high, dtype=np.float32)
        self.single_action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    @property
    def threads(self):
        """Threads the copies are stepped on."""
        return self._core.threads

    def reset(self, *, seed=None, options=None):
        """Starts every copy's episode; see the class for seeds."""
        if seed is None:
            seeds = None if getattr(self, "_seeded", False) else _entropy_seeds(self.num_envs)
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = [int(s) for s in seed]
        if seeds is not None:
            self._np_random_seed = seeds[0]
        obs, infos = self._core.reset(seeds)
        self._seeded = True
        return obs, infos

    def step(self, actions):
        """One action per copy, ``(num_envs,)`` or ``(num_envs, 1)``, each in [-1, 1]."""
        return self._core.step(actions)

    def close_extras(self, **kwargs):
        self._core = None


#: The shipped scenarios (``scenarios/*.toml`` of a clone), each registered as ``flexlink/<name>-v0``.
SHIPPED = (
    "elements-study",
    "higher-modes",
    "hub-pd",
    "paper-adaptive",
    "paper-as-run-adaptive",
    "paper-as-run-adaptive-facts",
    "paper-as-run-adaptive-heavy-hub",
    "paper-as-run-adaptive-two-inertia",
    "paper-as-run-adaptive-two-inertia-facts",
    "paper-as-run-intelligent",
    "paper-as-run-intelligent-facts",
    "paper-as-run-intelligent-heavy-hub",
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


def _make_shipped_vec(*, num_envs: int = 8, name: str = "hub-pd", set=None, **kwargs) -> "FlexlinkVectorEnv":
    return FlexlinkVectorEnv(load(scenario_file(name), set=set), num_envs=num_envs, **kwargs)


#: The registered ids, ``flexlink/<name>-v0`` for each shipped scenario.
IDS = tuple(f"flexlink/{n}-v0" for n in SHIPPED)

for _name, _id in zip(SHIPPED, IDS):
    if _id not in gym.registry:
        gym.register(id=_id, entry_point=_make_shipped, vector_entry_point=_make_shipped_vec, kwargs={"name": _name})
