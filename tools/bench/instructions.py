"""Instructions a step costs, counted by valgrind's callgrind (docs/performance.md): steady where
wall time on a shared 2-core machine is not. Each figure is the difference of two runs of different
lengths over the difference of their steps, so that starting up (Python's imports, the modal form,
building K copies) cancels.

- ``loop``: one control sample of the Rust loop, ``Sim::step`` on the hub PD's lumped backend
  (N = 8, 1.2 kHz), metrics skipped (``examples/loop_steps.rs``, built here);
- ``vector``: one ``FlexlinkVectorEnv.step`` of K = 64 copies on one thread (threads would only
  move the instructions around), and per copy;
- ``single``: one ``FlexlinkEnv.step``.

    target/py-venv/bin/python tools/bench/instructions.py [--only loop,vector,single]

Needs valgrind; runs a few minutes (callgrind is some 50 times slower than the machine). The
Python figures vary by about 1% from run to run (the interpreter's hashing and collection), the
loop's not at all.
"""

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

VECTOR = """
import sys, numpy as np, flexlink
from flexlink.gym import FlexlinkEnv, FlexlinkVectorEnv
n = int(sys.argv[2])
if sys.argv[1] == "vector":
    sc = flexlink.load(sys.argv[3], set={"physics.backend": "lumped"})
    env = FlexlinkVectorEnv(sc, num_envs=64, threads=1)
    act = np.full((64, 1), 0.1, dtype=np.float32)
else:
    sc = flexlink.load(sys.argv[3], set={"physics.backend": "lumped", "duration_secs": 1000.0})
    env = FlexlinkEnv(sc)
    act = np.array([0.1], dtype=np.float32)
env.reset(seed=0)
for _ in range(n):
    env.step(act)
"""


def instructions(cmd, env=None):
    """Instructions callgrind counts over the whole of ``cmd``."""
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={d}/cg.out", *cmd],
            capture_output=True, text=True, env=env, check=True,
        )
    return int(re.search(r"Collected : (\d+)", out.stderr).group(1))


def per_step(cmd_of, short, long, env=None):
    return (instructions(cmd_of(long), env) - instructions(cmd_of(short), env)) / (long - short)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--only", default="loop,vector,single")
    only = p.parse_args().only.split(",")
    if "loop" in only:
        subprocess.run(["cargo", "build", "--release", "--quiet", "--example", "loop_steps"], cwd=ROOT, check=True)
        example = ROOT / "target/release/examples/loop_steps"
        print(f"loop: {per_step(lambda n: [str(example), str(n)], 2000, 22000):.0f} instructions a control sample")
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    scenario = str(ROOT / "scenarios/hub-pd.toml")
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
        f.write(VECTOR)
    try:
        script = lambda what: lambda n: [sys.executable, f.name, what, str(n), scenario]
        if "vector" in only:
            call = per_step(script("vector"), 200, 1200, env)
            print(f"vector: {call:.0f} instructions a FlexlinkVectorEnv.step at K = 64, {call / 64:.0f} a copy")
        if "single" in only:
            print(f"single: {per_step(script('single'), 1000, 11000, env):.0f} instructions a FlexlinkEnv.step")
    finally:
        os.unlink(f.name)


if __name__ == "__main__":
    main()
