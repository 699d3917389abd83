"""The Python package against the command line and against itself: the same runs, the same numbers.

Run by ``tools/test-all`` after the Rust tests (which build the ``flexlink`` binary this compares
with; ``FLEXLINK_BIN`` names it).
"""

import csv
import json
import math
import os
import signal
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import flexlink

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("FLEXLINK_BIN", str(ROOT / "target" / "release" / "flexlink"))
AS_RUN = ROOT / "scenarios" / "paper-as-run-intelligent.toml"
HUB_PD = ROOT / "scenarios" / "hub-pd.toml"


def cli(*args):
    return subprocess.run([BIN, *map(str, args)], capture_output=True, text=True, check=True).stdout


def pd(kp=6.0, kd=0.4):
    """The shipped hub PD, written in Python, on the scenario's own estimates."""

    def law(obs):
        e = obs.estimates
        return -(kp * (e.theta_rad - obs.reference_rad) + kd * (e.theta_dot_radps - obs.reference_radps))

    return law


def test_run_gives_the_cli_metrics_and_its_csv(tmp_path):
    out = tmp_path / "cli.csv"
    printed = json.loads(cli("run", AS_RUN, "--no-mcap", "--json", "--csv", out))
    res = flexlink.run(flexlink.load(AS_RUN))
    for key, value in printed.items():
        if key in ("wall_secs", "realtime_factor", "against_log"):
            continue
        assert res.metrics[key] == value, key
    rows = list(csv.reader(open(out)))
    header, data = rows[0], np.array(rows[1:], dtype=float)
    assert len(data) == res.samples == printed["samples"]
    # The CSV's columns: time (printed to the microsecond), the reference, what the controller used.
    np.testing.assert_allclose(data[:, 0], res["time_s"], rtol=0, atol=5e-7)
    same = {
        "theta_d_rad": "reference.theta_d_rad",
        "theta_rad": "control.est_theta_rad",
        "theta_d_dot_radps": "reference.theta_d_dot_radps",
        "theta_dot_est_radps": "control.est_theta_dot_radps",
        "theta_d_ddot_radps2": "reference.theta_d_ddot_radps2",
        "theta_ddot_est_radps2": "control.est_theta_ddot_radps2",
        "tip_accel_mps2": "control.est_tip_accel_mps2",
        "u": "control.u",
    }
    for col, name in same.items():
        assert np.array_equal(data[:, header.index(col)], res[name]), col
    np.testing.assert_array_equal(data[:, header.index("error_rad")], res["reference.theta_d_rad"] - res["control.est_theta_rad"])
    # The truth is there too, and the elastic angles as rows.
    assert res["state.elastic_angles_rad"].shape == (res.samples, 16)


def test_a_python_pd_reproduces_the_shipped_hub_pd():
    # In the scenario's own arithmetic (f32), the Python law in f64: float tolerance.
    sc = flexlink.load(HUB_PD, set={"physics.backend": "lumped"})
    builtin, mine = flexlink.run(sc), flexlink.run(sc, controller=pd())
    assert abs(mine.metrics["itae"] / builtin.metrics["itae"] - 1) < 1e-3
    assert np.max(np.abs(mine["state.hub_angle_rad"] - builtin["state.hub_angle_rad"])) < 2e-3
    # Both in f64: the same trajectory to the last bit.
    sc64 = flexlink.load(HUB_PD, set={"physics.backend": "lumped", "controller_precision": "f64"})
    builtin, mine = flexlink.run(sc64), flexlink.run(sc64, controller=pd())
    assert np.array_equal(mine["state.hub_angle_rad"], builtin["state.hub_angle_rad"])
    assert np.array_equal(mine["control.u"], builtin["control.u"])
    # An object with a step method works the same.

    class Pd:
        def __init__(self):
            self.law = pd()

        def step(self, obs):
            return self.law(obs)

    assert flexlink.run(sc64, controller=Pd()).metrics["itae"] == builtin.metrics["itae"]


def test_the_same_pd_in_a_sim_step_loop_and_reset_reruns():
    sc = flexlink.load(HUB_PD, set={"physics.backend": "lumped", "controller_precision": "f64"})
    builtin = flexlink.run(sc)
    sim, est, law = flexlink.Sim(sc), flexlink.Estimator(sc), pd()

    def episode(seed):
        est.reset()
        obs, angles, commands, accel = sim.reset(seed=seed), [], [], []
        while obs is not None:
            angles.append(obs.truth.hub_angle_rad)
            accel.append(obs.tip_accel_mps2)
            e = est.update(obs)
            u = -(6.0 * (e.theta_rad - obs.reference_rad) + 0.4 * (e.theta_dot_radps - obs.reference_radps))
            commands.append(u)
            obs = sim.step(u)
        return np.array(angles), np.array(commands), np.array(accel), sim.metrics()

    a, u, acc, m = episode(1)
    # The same commands to the bit; the truth a Sim shows is read from the plant's output rows,
    # the run's columns from its reconstructed state: equal to rounding.
    assert np.array_equal(u, builtin["control.u"])
    np.testing.assert_allclose(a, builtin["state.hub_angle_rad"], rtol=1e-12, atol=1e-15)
    assert m["itae"] == builtin.metrics["itae"]
    b, v, acc_b, _ = episode(1)
    assert np.array_equal(a, b) and np.array_equal(u, v) and np.array_equal(acc, acc_b), "reset(seed) reruns"
    _, _, acc_c, _ = episode(2)
    assert not np.array_equal(acc, acc_c), "another seed draws other accelerometer noise"
    assert law is not None


def test_gymnasium_check_env_passes():
    from gymnasium.utils.env_checker import check_env

    from flexlink.gym import FlexlinkEnv

    env = FlexlinkEnv(flexlink.load(HUB_PD, set={"physics.backend": "lumped", "duration_secs": 0.5}))
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=3)
    total, done = 0.0, False
    while not done:
        obs, r, terminated, truncated, info = env.step(np.array([0.5], dtype=np.float32))
        total += r
        done = terminated or truncated
    # The scenario's time running out is a time limit (gymnasium's truncation), not a failure.
    assert truncated and not terminated and math.isfinite(total)


def test_gymnasium_conventions_failure_reward_and_registered_ids():
    import gymnasium as gym

    from flexlink.gym import IDS, SHIPPED, FlexlinkEnv

    short = {"physics.backend": "lumped", "duration_secs": 0.5}
    sc = flexlink.load(HUB_PD, set=short)
    # A hub that leaves its range is a failure: terminated, scored failure_reward.
    env = FlexlinkEnv(sc, max_angle_rad=0.02, failure_reward=-7.0)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    steps = 0
    while True:
        obs, r, terminated, truncated, info = env.step(np.array([1.0], dtype=np.float32))
        steps += 1
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            break
    assert terminated and not truncated and r == -7.0 and "error" in info and steps < 600
    # The reward's terms, as documented: the command's alone.
    env = FlexlinkEnv(sc, tracking_weight=0.0, command_weight=2.0)
    env.reset(seed=1)
    _, r, *_ = env.step(np.array([0.5], dtype=np.float32))
    assert r == pytest.approx(-2.0 * 0.25)
    with pytest.raises(ValueError, match="render_mode"):
        FlexlinkEnv(sc, render_mode="human")
    # Every shipped scenario has its id, and the ids make environments.
    assert sorted(SHIPPED) == sorted(p.stem for p in (ROOT / "scenarios").glob("*.toml"))
    assert set(IDS) <= set(gym.registry)
    env = gym.make("flexlink/hub-pd-v0", set=short)
    obs, _ = env.reset(seed=2)
    assert obs.shape == (5,)
    env.close()


def test_linear_model_indexes_and_unpacks_as_its_tuple():
    m = flexlink.linearize(flexlink.load(HUB_PD))
    assert len(m) == 4 and m[0] is m.A and m[3] is m.D and m[-1] is m.D
    assert [x is y for x, y in zip(m[:2], (m.A, m.B))] == [True, True]
    A, B, C, D = m
    assert A is m.A and tuple(m) == m.continuous


def test_linearize_is_a_python_control_model():
    import control

    m = flexlink.linearize(flexlink.load(HUB_PD))
    A, B, C, D = m
    assert A.shape == (18, 18) and B.shape == (18, 2) and C.shape == (3, 18) and D.shape == (3, 2)
    assert m.inputs == ["u", "hub_torque_nm"] and m.outputs[0] == "hub_angle_rad"
    sys_c = control.ss(A, B, C, D)
    sys_d = control.ss(*m.discrete)
    assert sys_d.dt == pytest.approx(1 / 1200)
    # The discrete model is the continuous one sampled with a zero-order hold.
    ref = control.c2d(sys_c, m.dt, method="zoh")
    np.testing.assert_allclose(sys_d.A, ref.A, atol=1e-9)
    np.testing.assert_allclose(sys_d.B, ref.B, atol=1e-12)
    # The first flexible pole: the motor's reflected rotor makes the hub heavier than the bare
    # device's, so it lies between the clamped-hub mode (3.26 Hz) and the bare free-hub one (6.42 Hz).
    f = sorted(abs(p) / (2 * math.pi) for p in np.linalg.eigvals(A) if p.imag > 1e-6)
    assert 3.3 < f[0] < 6.4, f[:3]


@pytest.mark.parametrize(
    "returns, reason",
    [(None, "returned None"), (float("nan"), "returned NaN"), ("3", "returned '3' (str)"), ("raise", "raised ValueError")],
)
def test_a_bad_controller_names_the_sample_and_writes_nothing(tmp_path, returns, reason):
    sc = flexlink.load(HUB_PD, set={"physics.backend": "lumped"})
    calls = []

    def bad(obs):
        calls.append(obs.t_secs)
        if len(calls) < 5:
            return 0.0
        if returns == "raise":
            raise ValueError("no law today")
        return returns

    out = tmp_path / "run.mcap"
    with pytest.raises(flexlink.ControllerError) as e:
        flexlink.run(sc, controller=bad, mcap=out, csv=tmp_path / "run.csv")
    assert reason in str(e.value) and f"at t = {calls[-1]:.6f} s" in str(e.value), str(e.value)
    assert not out.exists() and not (tmp_path / "run.csv").exists()
    assert list(tmp_path.iterdir()) == [], "no partial file either"
    # The process goes on.
    assert flexlink.run(sc).samples == 12001


def test_bad_scenarios_and_overrides_raise_flexlinks_message():
    with pytest.raises(flexlink.ScenarioError, match="unknown field `nokey`"):
        flexlink.load(HUB_PD, set={"controller.nokey": 1})
    with pytest.raises(flexlink.ScenarioError, match="`duration_secs`: -1 must be finite and > 0"):
        flexlink.load(HUB_PD, set={"duration_secs": -1})
    with pytest.raises(flexlink.ScenarioError, match="cannot read"):
        flexlink.load(ROOT / "no-such.toml")


def test_ctrl_c_interrupts_a_run_and_the_next_run_is_not_interrupted():
    sc = flexlink.load(HUB_PD, set={"duration_secs": 60.0})  # the rapier chain: seconds of work
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        flexlink.run(sc)
    timer.join()
    # With a Python controller too.
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        flexlink.run(sc, controller=lambda o: 0.0)
    timer.join()
    short = flexlink.load(HUB_PD, set={"duration_secs": 0.2, "physics.backend": "lumped"})
    assert flexlink.run(short).samples > 0


def test_sweeps_monte_carlo_and_calibration_return_arrays_and_dicts():
    table = flexlink.sweep(HUB_PD, set={"controller.kd": [0.2, 0.4], "physics.backend": ["lumped"]})
    assert list(table["index"]) == [0, 1] and table["controller.kd"] == ["0.2", "0.4"]
    assert table["itae"].dtype == np.float64 and table["error"] == [None, None]
    mc = flexlink.sweep(HUB_PD, set={"physics.backend": ["lumped"]}, runs=4, jitter={"controller.kp": 2.0}, seed=3)
    assert len(mc["itae"]) == 4 and len(set(mc["itae"])) == 4
    with pytest.raises(flexlink.ScenarioError, match="point 0"):
        flexlink.sweep(HUB_PD, set={"controller.nokey": [1]})
    # The law alone fitted to a log flexlink wrote: the PD's kp back from its own run.
    log = ROOT / "target" / "py-test-pd.csv"
    flexlink.run(flexlink.load(HUB_PD, set={"physics.backend": "lumped", "duration_secs": 2.0}), csv=log, force=True)
    c = flexlink.calibrate([(HUB_PD, log)], {"controller.kp": (4.0, 8.0)}, cost="law", starts=2, max_evals=60, draws=0)
    assert c["params"][0]["key"] == "controller.kp" and abs(c["params"][0]["value"] - 6.0) < 0.05, c["params"]


def test_the_lqg_example_designs_on_the_linear_model_and_tracks(tmp_path):
    import importlib.util
    import sys

    spec = importlib.util.spec_from_file_location("lqg_design", ROOT / "examples" / "python" / "lqg_design.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "lqg.png"
    argv, sys.argv = sys.argv, ["lqg_design.py", "--duration", "3", "--out", str(out)]
    try:
        mine, paper = mod.main()
    finally:
        sys.argv = argv
    assert out.stat().st_size > 10_000
    # Designed on the linear model, run on the rapier chain with friction and saturation: it tracks
    # (within a third of the paper's published-gain law's ITAE on this plant) and stays within 3 V.
    assert mine.metrics["itae"] < paper.metrics["itae"] / 3, (mine.metrics["itae"], paper.metrics["itae"])
    assert mine.metrics["max_abs_u"] <= 3.0 + 1e-12
