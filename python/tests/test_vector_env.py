"""The vector environment (``flexlink.gym.FlexlinkVectorEnv``): gymnasium's shapes and autoreset, seeds
that reproduce each copy's episodes whatever the threads, domain randomisation whose draws the
physics runs, and bad input refused by name. Its speed is measured by tools/bench/vector_env.py, not
here."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import flexlink
from flexlink.gym import FlexlinkEnv, FlexlinkVectorEnv

ROOT = Path(__file__).resolve().parents[2]
HUB_PD = ROOT / "scenarios" / "hub-pd.toml"
# 0.05 s at 1.2 kHz: 60 control samples, so an episode ends within a test.
SHORT = {"physics.backend": "lumped", "duration_secs": 0.05}
RANDOM = {"sensors.accel.offset_g": 50.0, "actuator.dead_band_u": 50.0}


def scenario(**more):
    return flexlink.load(HUB_PD, set={**SHORT, **more})


def actions(k, t):
    """A fixed, copy-dependent action sequence."""
    return np.array([[0.6 * np.sin(0.3 * t + i)] for i in range(k)], dtype=np.float32)


def roll(env, steps, seed):
    obs, info = env.reset(seed=seed)
    out = [(obs, None, None, None, info)]
    for t in range(steps):
        out.append(env.step(actions(env.num_envs, t)))
    return out


def test_reset_and_step_have_gymnasiums_shapes_and_spaces():
    env = FlexlinkVectorEnv(scenario(), num_envs=4)
    assert env.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, info = env.reset(seed=0)
    assert obs.shape == (4, 5) and obs.dtype == np.float32
    assert env.observation_space.contains(obs) and env.single_observation_space.shape == (5,)
    assert info["t_secs"].shape == (4,) and info["_t_secs"].all()
    obs, rew, term, trunc, info = env.step(env.action_space.sample())
    assert rew.shape == (4,) and rew.dtype == np.float64
    assert term.dtype == np.bool_ and trunc.dtype == np.bool_ and term.shape == trunc.shape == (4,)
    assert env.observation_space.contains(obs)
    assert set(env.observation_names) == {
        "hub_angle_rad", "tip_accel_mps2", "reference_rad", "reference_radps", "reference_radps2"
    }
    for key in ("hub_angle_rad", "hub_rate_radps", "tip_deflection_m", "tip_accel_mps2", "run_seed"):
        assert info[key].shape == (4,) and info["_" + key].all()
    env.close()


def test_the_time_limit_truncates_and_the_next_step_autoresets():
    env = FlexlinkVectorEnv(scenario(), num_envs=3)
    env.reset(seed=5)
    first_seeds = None
    for t in range(200):
        obs, rew, term, trunc, info = env.step(actions(3, t))
        if first_seeds is None:
            first_seeds = info["run_seed"].copy()
        if trunc.any():
            break
    # Every copy runs the same 0.05 s: all reach the time limit at the same step, none fails.
    assert trunc.all() and not term.any() and (rew == 0.0).all()
    end_t = info["t_secs"].copy()
    obs, rew, term, trunc, info = env.step(actions(3, 0))
    # The step after the end starts the next episode: its first sample, reward 0, no flag, a new
    # run seed from each copy's stream.
    assert (info["t_secs"] < end_t).all() and (rew == 0.0).all() and not term.any() and not trunc.any()
    assert (info["run_seed"] != first_seeds).all()
    env.close()


def test_seeds_reproduce_each_copys_episodes_whatever_the_threads_and_the_other_copies():
    a = roll(FlexlinkVectorEnv(scenario(), num_envs=4, threads=2), 130, seed=11)
    b = roll(FlexlinkVectorEnv(scenario(), num_envs=4, threads=1), 130, seed=11)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x[0], y[0])
        if x[1] is not None:
            np.testing.assert_array_equal(x[1], y[1])
    # Copy 2 of a batch seeded 11 is a lone copy seeded 13: through an autoreset (130 steps > 60).
    lone = FlexlinkVectorEnv(scenario(), num_envs=1)
    obs, _ = lone.reset(seed=13)
    np.testing.assert_array_equal(obs[0], a[0][0][2])
    for t in range(130):
        obs, *_ = lone.step(actions(4, t)[2:3])
        np.testing.assert_array_equal(obs[0], a[t + 1][0][2])
    # Another seed draws other accelerometer noise.
    c = roll(FlexlinkVectorEnv(scenario(), num_envs=4), 20, seed=12)
    assert not np.array_equal(a[20][0][:, 1], c[20][0][:, 1])


def test_domain_randomisation_draws_in_range_anew_per_episode_and_the_physics_runs_them():
    sc = scenario()
    env = FlexlinkVectorEnv(sc, num_envs=4, randomize=RANDOM)
    obs, info = env.reset(seed=3)
    base = {k: sc.value(k) for k in RANDOM}
    episodes = [{k: info[k].copy() for k in RANDOM}]
    seeds = [info["run_seed"].copy()]
    trace = [obs[:, 0].copy()]
    ended = np.zeros(4, dtype=bool)
    for t in range(200):
        obs, _, term, trunc, info = env.step(actions(4, t))
        if t < 58:
            trace.append(obs[:, 0].copy())
        if ended.all():
            # The step after every copy's end: the next episodes and their draws.
            episodes.append({k: info[k].copy() for k in RANDOM})
        ended = term | trunc
    assert len(episodes) >= 3
    for ep in episodes:
        for k, pct in RANDOM.items():
            lo, hi = base[k] * (1 - pct / 100), base[k] * (1 + pct / 100)
            assert ((ep[k] >= lo) & (ep[k] <= hi)).all(), (k, ep[k], lo, hi)
            assert len(set(ep[k].tolist())) == 4, "each copy draws its own"
    for k in RANDOM:
        assert not np.array_equal(episodes[0][k], episodes[1][k]), "each episode draws afresh"
    # The first episode of copy 1 is the scenario with its draws set, run with its run seed.
    v = {k: float(episodes[0][k][1]) for k in RANDOM}
    sim = flexlink.Sim(flexlink.load(HUB_PD, set={**SHORT, **v}))
    o = sim.reset(seed=int(seeds[0][1]))
    angles = [o.hub_angle_rad]
    for t in range(58):
        o = sim.step(3.0 * float(actions(4, t)[1, 0]))
        angles.append(o.hub_angle_rad)
    np.testing.assert_allclose(np.array(angles, dtype=np.float32), np.array(trace)[:, 1], rtol=0, atol=0)
    env.close()


def test_the_single_env_reports_its_draws_and_passes_check_env():
    from gymnasium.utils.env_checker import check_env

    env = FlexlinkEnv(scenario(), randomize=RANDOM)
    check_env(env, skip_render_check=True)
    _, info = env.reset(seed=1)
    _, info2 = env.reset(seed=2)
    for k in RANDOM:
        assert k in info and info[k] != info2[k]


def test_the_rapier_chain_steps_too():
    env = FlexlinkVectorEnv(flexlink.load(HUB_PD, set={"duration_secs": 0.01}), num_envs=2)
    obs, _ = env.reset(seed=0)
    for t in range(15):
        obs, rew, term, trunc, info = env.step(actions(2, t))
    assert np.isfinite(obs).all() and not term.any()
    assert (trunc | (info["t_secs"] < 0.005)).all()


def test_registered_ids_make_the_vector_env():
    env = gym.make_vec("flexlink/hub-pd-v0", num_envs=3, set=SHORT)
    assert isinstance(env, FlexlinkVectorEnv) and env.num_envs == 3
    obs, _ = env.reset(seed=0)
    assert obs.shape == (3, 5)
    env.close()


def test_bad_input_is_refused_by_name():
    sc = scenario()
    with pytest.raises(flexlink.ScenarioError, match="actuator.drive.resistnce_ohm"):
        FlexlinkVectorEnv(sc, num_envs=2, randomize={"actuator.drive.resistnce_ohm": 10})
    with pytest.raises(ValueError, match="percentage"):
        FlexlinkVectorEnv(sc, num_envs=2, randomize={"actuator.dead_band_u": -5})
    with pytest.raises(ValueError, match="num_envs"):
        FlexlinkVectorEnv(sc, num_envs=0)
    with pytest.raises(ValueError, match="max_command"):
        FlexlinkVectorEnv(sc, num_envs=2, max_command=0.0)
    env = FlexlinkVectorEnv(sc, num_envs=2)
    with pytest.raises(flexlink.RunError, match="reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"actions\[1\]"):
        env.step(np.array([0.0, np.nan]))
    # A draw the scenario refuses names the key and the value.
    bad = FlexlinkVectorEnv(sc, num_envs=2, randomize={"actuator.drive.resistance_ohm": 150})
    with pytest.raises(flexlink.ScenarioError, match="resistance_ohm"):
        for s in range(20):
            bad.reset(seed=s)


def test_a_failed_copy_terminates_with_its_reason_in_infos():
    # Copy 1 pushed hard leaves |angle| <= 0.01 rad; copy 0 at rest stays. Actions as a plain list.
    env = FlexlinkVectorEnv(scenario(), num_envs=2, max_angle_rad=0.01, failure_reward=-7.0)
    env.reset(seed=0)
    for _ in range(40):
        obs, rew, term, trunc, info = env.step([0.0, 1.0])
        if term.any():
            break
    assert term.tolist() == [False, True] and not trunc.any()
    assert rew[1] == -7.0 and rew.dtype == np.float64
    assert info["_error"].tolist() == [False, True]
    assert info["error"][0] is None and "0.01 rad" in info["error"][1]
    # The next step starts copy 1's next episode and reports no error.
    _, rew, term, _, info = env.step([0.0, 0.0])
    assert rew[1] == 0.0 and not term.any() and "error" not in info
    with pytest.raises(ValueError, match="actions"):
        env.step("not numbers")
