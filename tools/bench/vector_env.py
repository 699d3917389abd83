"""What the learning environments cost, medians of several repeats in one run (docs/performance.md).

- ``FlexlinkVectorEnv.step`` (the gymnasium wrapper, infos included) and the bare ``VecSim.step``
  it calls, on the hub PD scenario's lumped backend (N = 8, 1.2 kHz, 10-s episodes: an autoreset
  every 12,000 steps), in env-steps per second for K copies on 1 and on all threads;
- ``FlexlinkEnv.step``, ``VecSim.step1`` (its core) and ``Sim.step`` (the loop from Python), in us
  per step, with the loop's own cost in Rust to compare (``cargo bench --bench fmu``'s
  ``sim_step``, which this script does not run);
- an episode's reset with and without domain randomisation (the randomised scenario is re-read and
  its plant rebuilt).

    target/py-venv/bin/python tools/bench/vector_env.py [--repeats 7] [--steps 2000]
"""

import argparse
import os
from pathlib import Path

import numpy as np

import flexlink
from flexlink.gym import FlexlinkEnv, FlexlinkVectorEnv
from python_overhead import median_secs  # this folder's: the scripts time alike

ROOT = Path(__file__).resolve().parents[2]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--steps", type=int, default=2000)
    a = p.parse_args()
    sc = flexlink.load(ROOT / "scenarios/hub-pd.toml", set={"physics.backend": "lumped"})
    cores = os.cpu_count() or 1
    print(f"hub-pd, lumped, N = {sc.elements}, {cores} cores; medians of {a.repeats} x {a.steps} steps")
    print("| copies K | threads | FlexlinkVectorEnv.step | VecSim.step |")
    print("|---|---|---|---|")
    for k in (1, 8, 64, 256):
        for threads in sorted({1, cores}):
            env = FlexlinkVectorEnv(sc, num_envs=k, threads=threads)
            env.reset(seed=0)
            act = np.full((k, 1), 0.1, dtype=np.float32)
            flat = np.full(k, 0.1)
            core = env._core
            wrapped = median_secs(lambda: [env.step(act) for _ in range(a.steps)], a.repeats)
            bare = median_secs(lambda: [core.step(flat) for _ in range(a.steps)], a.repeats)
            rate = lambda s: f"{k * a.steps / s / 1e6:.2f} M/s ({s / a.steps * 1e6:.1f} us a call)"
            print(f"| {k} | {threads} | {rate(wrapped)} | {rate(bare)} |")

    long = flexlink.load(ROOT / "scenarios/hub-pd.toml", set={"physics.backend": "lumped", "duration_secs": 1000.0})
    env = FlexlinkEnv(long)
    env.reset(seed=0)
    act = np.array([0.1], dtype=np.float32)
    single = median_secs(lambda: [env.step(act) for _ in range(a.steps)], a.repeats) / a.steps
    core = env._core
    step1 = median_secs(lambda: [core.step1(0.1) for _ in range(a.steps)], a.repeats) / a.steps
    sim = flexlink.Sim(long)
    sim.reset(seed=0)
    bare = median_secs(lambda: [sim.step(0.3) for _ in range(a.steps)], a.repeats) / a.steps
    print(f"FlexlinkEnv.step {single * 1e6:.2f} us, VecSim.step1 {step1 * 1e6:.2f} us, Sim.step {bare * 1e6:.2f} us")

    for randomize in (None, {"actuator.drive.resistance_ohm": 20.0, "sensors.accel.offset_g": 50.0}):
        env = FlexlinkVectorEnv(sc, num_envs=1, threads=1, randomize=randomize)
        env.reset(seed=0)
        reset = median_secs(lambda: [env.reset() for _ in range(50)], a.repeats) / 50
        print(f"an episode's reset, randomize={randomize}: {reset * 1e3:.3f} ms")


if __name__ == "__main__":
    main()
