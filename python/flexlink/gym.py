"""flexlink's closed loop as a gymnasium environment (``pip install flexlink[gym]``).

The agent sees what the hardware gives (the encoder's angle, the tip accelerometer) and the
reference, and sets the command each control sample; the reward is the negative absolute tracking
error of the encoder's angle. An episode is the scenario's run; it ends (``terminated``) when the
scenario's time is up, and is cut short (``truncated``) if the simulation diverges.
"""

import gymnasium as gym
import numpy as np

from . import Sim, RunError

__all__ = ["FlexlinkEnv"]


class FlexlinkEnv(gym.Env):
    """``FlexlinkEnv(scenario, max_command=3.0)``.

    Observation (float32): ``[hub_angle_rad, tip_accel_mps2, reference_rad, reference_radps,
    reference_radps2]``. Action (float32, in ``[-1, 1]``): the command as a fraction of
    ``max_command``.
    ``info`` holds the time and the truth (hub angle and rate, tip deflection and acceleration).
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario, max_command=3.0):
        super().__init__()
        self.scenario = scenario
        self.sim = Sim(scenario)
        self.max_command = float(max_command)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        big = np.finfo(np.float32).max
        self.observation_space = gym.spaces.Box(-big, big, shape=(5,), dtype=np.float32)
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

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(0, 2**63 - 1))
        self._obs = self.sim.reset(seed=seed)
        return self._vector(self._obs), self._info(self._obs)

    def step(self, action):
        u = self.max_command * float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -1.0, 1.0))
        try:
            nxt = self.sim.step(u)
        except RunError as e:
            return self._vector(self._obs), -1e3, False, True, {**self._info(self._obs), "error": str(e)}
        if nxt is None:
            return self._vector(self._obs), 0.0, True, False, self._info(self._obs)
        self._obs = nxt
        reward = -abs(nxt.hub_angle_rad - nxt.reference_rad)
        return self._vector(nxt), float(reward), False, False, self._info(nxt)
