"""One communication step of the FMU from Python (FMPy's FMU2Slave: setReal, doStep, getReal of
the encoder), against one ``flexlink.Sim.step`` (which returns the whole observation), per control
period on the lumped backend (hub PD scenario, N = 8, 1.2 kHz), medians of several runs. The
Rust-level comparison, without either binding, is ``cargo bench --bench fmu``.

    target/py-venv/bin/python tools/bench/fmu_step.py [--repeats 7] [--steps 12000]
"""

import argparse
import shutil
import subprocess
import tempfile
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

import flexlink
from python_overhead import median_secs  # this folder's, beside this script

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios/hub-pd.toml"
SETS = {"physics.backend": "lumped", "duration_secs": 1000.0}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--steps", type=int, default=12000)
    p.add_argument("--bin", default=str(ROOT / "target/release/flexlink"))
    a = p.parse_args()
    tmp = Path(tempfile.mkdtemp())
    fmu = tmp / "plant.fmu"
    sets = sum((["--set", f'{k}="{v}"' if isinstance(v, str) else f"{k}={v}"] for k, v in SETS.items()), [])
    subprocess.run([a.bin, "fmu", str(SCENARIO), "--out", str(fmu), "--quiet", *sets], check=True, capture_output=True)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    d = extract(str(fmu))
    h = md.defaultExperiment.stepSize
    sim = flexlink.Sim(flexlink.load(SCENARIO, set=SETS))

    def fmu_run():
        # FMPy unloads the library when the instance is freed: a new slave for each run.
        slave = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="flexlink", instanceName="bench")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        t = 0.0
        for k in range(a.steps):
            slave.setReal([vr["command_u"]], [0.5 if k % 2400 < 1200 else -0.5])
            slave.doStep(t, h)
            slave.getReal([vr["encoder_angle_rad"]])
            t += h
        slave.terminate()
        slave.freeInstance()

    def sim_run():
        sim.reset()
        for k in range(a.steps):
            sim.step(0.5 if k % 2400 < 1200 else -0.5)

    f = median_secs(fmu_run, a.repeats) / a.steps
    s = median_secs(sim_run, a.repeats) / a.steps
    print(f"per control period: FMPy setReal + doStep + getReal {f * 1e6:.2f} us, Sim.step {s * 1e6:.2f} us "
          f"(ratio {f / s:.2f})")
    shutil.rmtree(d, ignore_errors=True)
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
