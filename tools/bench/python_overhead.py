"""What calling flexlink from Python costs, medians of several runs.

- a Python controller: a 10-s, 1.2 kHz lumped run of the hub PD scenario with a Python callable
  that returns a constant, against the same run with the built-in PID (both keeping only the
  metrics), the difference divided by the control samples (the callable's own time, measured
  alone, is subtracted);
- ``Sim.step`` from a Python loop, the same way;
- ``flexlink.run`` against the command line for the as-run scenario (its MCAP written by both).

    target/py-venv/bin/python tools/bench/python_overhead.py [--repeats 7]
"""

import argparse
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import flexlink

ROOT = Path(__file__).resolve().parents[2]


def median_secs(f, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=7)
    a = p.parse_args()
    sc = flexlink.load(ROOT / "scenarios/hub-pd.toml", set={"physics.backend": "lumped"})
    n = flexlink.run(sc).samples

    def constant(obs):
        return 0.0

    # Metrics only (no columns), so the runs are the loop and the controller and nothing else.
    builtin = median_secs(lambda: flexlink.run(sc, columns=False), a.repeats)
    python = median_secs(lambda: flexlink.run(sc, controller=constant, columns=False), a.repeats)
    probe = flexlink.Sim(sc).observation
    own = median_secs(lambda: [constant(probe) for _ in range(n)], a.repeats)
    print(f"{n} control samples; built-in PID run {builtin * 1e3:.1f} ms, Python callable {python * 1e3:.1f} ms, "
          f"the callable alone {own * 1e3:.2f} ms")
    print(f"  a Python controller costs {(python - builtin - own) / n * 1e6:.2f} us per sample beyond its own time")

    sim = flexlink.Sim(sc)

    def stepped():
        obs = sim.reset(seed=1)
        while obs is not None:
            obs = sim.step(0.0)

    step = median_secs(stepped, a.repeats)
    loop = median_secs(lambda: [None for _ in range(n)], a.repeats)
    print(f"  Sim.step loop {step * 1e3:.1f} ms: {(step - builtin - loop) / n * 1e6:.2f} us per sample beyond the built-in run")

    as_run = ROOT / "scenarios/paper-as-run-intelligent.toml"
    binary = ROOT / "target/release/flexlink"
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "run.mcap"
        cli = median_secs(lambda: subprocess.run([binary, "run", as_run, "--out", out, "--force", "--quiet"],
                                                 check=True, capture_output=True), a.repeats)
        py = median_secs(lambda: flexlink.run(flexlink.load(as_run), mcap=out, force=True), a.repeats)
    print(f"  as-run scenario with its MCAP: command line {cli * 1e3:.1f} ms, flexlink.load + run {py * 1e3:.1f} ms "
          f"({100 * (py / cli - 1):+.1f}%)")


if __name__ == "__main__":
    main()
