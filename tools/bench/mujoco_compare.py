#!/usr/bin/env python3
"""flexlink beside MuJoCo on the same chain, timed in one run.

For each N, MuJoCo (the `mujoco` package from PyPI) loads flexlink's own URDF of the default
device (`flexlink model beam --elements N --damping-ratio 0.01`), with the Gazebo springs that
MuJoCo's URDF reader drops set on its joints, gravity off and a motor on the hub joint, and steps
at flexlink's physics step in the paper scenario (two steps per 1/1200 s loop period). The script
measures the numerical damping of mode 1 on both sides: flexlink's rapier chain with its implicit
springs damps it by zeta = beta omega h / 2 over a substep h (docs/validation.md), with its explicit
springs (the default where stable, the scheme of MuJoCo's implicitfast) by about 1e-5
(tests/link.rs); MuJoCo's is
measured from free vibration (log decrement of the modal coordinate, less the physical damping
ratio of mode 1) and is nil: its implicitfast integrator steps springs semi-implicitly, so "equal
numerical damping" cannot be met by choosing MuJoCo's step; equal steps can. MuJoCo then
rolls out 10 s in C (`mujoco.rollout`) under a hub torque like the scenario's, also at 1 ms (stable
up to N = 16 with the chains' 1% physical damping; a diverged rollout is reported), and flexlink runs the paper
scenario on the same model (rapier with each spring scheme, the explicit one with the MCAP too) and
on the lumped backend. Each
figure is the median of --repeats runs; ratios are flexlink over MuJoCo at the same step.

    python3 tools/bench/mujoco_compare.py [--flexlink target/release/flexlink] [--elements 8,16,32]

Build flexlink first (`cargo build --release`).
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np
from mujoco import rollout

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def mujoco_model(urdf_text, dt, physical_damping=True):
    springs = dict(
        re.findall(r'<gazebo reference="([^"]+)">\s*<springStiffness>([^<]+)</springStiffness>', urdf_text)
    )
    spec = mujoco.MjSpec.from_string(urdf_text)
    for j in spec.joints:
        if j.name in springs:
            j.stiffness = [float(springs[j.name]), 0.0, 0.0]
        if not physical_damping:
            j.damping = [0.0, 0.0, 0.0]
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.timestep = dt
    motor = spec.add_actuator()
    motor.target = spec.joints[0].name
    motor.trntype = mujoco.mjtTrn.mjTRN_JOINT
    return spec.compile()


def first_mode(m):
    """Mode 1's shape, angular frequency and physical damping ratio from MuJoCo's own mass matrix
    at rest and the joints' stiffness and damping."""
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    mass = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mass)
    k = np.diag(m.jnt_stiffness[:, 0] if m.jnt_stiffness.ndim == 2 else m.jnt_stiffness)
    c = np.diag(m.dof_damping)
    w2, vecs = np.linalg.eig(np.linalg.solve(mass, k))
    order = np.argsort(w2.real)
    i = order[1]  # order[0] is the rigid hub mode
    phi, w = vecs[:, i].real, np.sqrt(w2[i].real)
    zeta = (phi @ c @ phi) / (2.0 * w * (phi @ mass @ phi))
    return phi, w, zeta


def mujoco_zeta(urdf_text, dt):
    """Numerical damping of mode 1 at step dt: free vibration from the mode shape with the model's
    physical damping (without it MuJoCo's explicit springs make the stiff higher modes of N >= 16
    unstable at this step), log decrement of the modal coordinate's peaks over 2 s, less the
    physical damping ratio of mode 1. None if the step diverges."""
    m = mujoco_model(urdf_text, dt)
    shape, w, zeta_phys = first_mode(m)
    d = mujoco.MjData(m)
    d.qpos[:] = 1e-3 * shape / np.max(np.abs(shape[1:]))
    steps = int(2.0 / dt)
    x = np.empty(steps)
    for s in range(steps):
        mujoco.mj_step(m, d)
        x[s] = d.qpos[1:] @ shape[1:]
    if not np.all(np.isfinite(x)) or d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
        return None, w
    peaks = [i for i in range(1, steps - 1) if x[i] > x[i - 1] and x[i] >= x[i + 1] and x[i] > 0]
    a0, a1 = x[peaks[0]], x[peaks[-1]]
    cycles = len(peaks) - 1
    return np.log(a0 / a1) / (2 * np.pi * cycles) - zeta_phys, w


def time_mujoco(m, repeats):
    """Median wall time of a 10-s rollout, or None when the rollout diverges."""
    d = mujoco.MjData(m)
    steps = int(round(10.0 / m.opt.timestep))
    t = np.arange(steps) * m.opt.timestep
    # A hub torque like the scenario's drive output: a 0.5 Hz swing and a 20 Hz ripple.
    control = (0.1 * np.cos(np.pi * t) + 0.01 * np.sin(2 * np.pi * 20 * t)).reshape(1, steps, 1)
    state = np.zeros((1, mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    mujoco.mj_getState(m, d, state[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out, _ = rollout.rollout(m, d, state, control)
        walls.append(time.perf_counter() - t0)
        # MuJoCo resets a diverging simulation and counts it as a warning in the data it was given.
        if not np.all(np.isfinite(out)) or d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
            return None, steps
    return statistics.median(walls), steps


def time_flexlink(flexlink, scenario, repeats, out=None, scheme=None):
    walls = []
    for _ in range(repeats):
        args = [flexlink, "run", scenario, "--json", "--force", "--quiet"]
        args += ["--out", out] if out else ["--no-mcap"]
        if scheme:
            args += ["--set", f'physics.spring_scheme="{scheme}"']
        r = subprocess.run(args, capture_output=True, text=True, check=True)
        walls.append(json.loads(r.stdout)["wall_secs"])
    return statistics.median(walls)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--flexlink", default=os.path.join(ROOT, "target", "release", "flexlink"))
    p.add_argument("--elements", default="8,16,32")
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args()
    base = open(os.path.join(ROOT, "scenarios", "paper-intelligent.toml")).read()
    print(f"MuJoCo {mujoco.__version__}; flexlink {a.flexlink}; medians of {a.repeats}")
    print("| N | numerical zeta mode 1: implicit / explicit springs / MuJoCo | MuJoCo 10 s at 0.417 ms (s) | at 1 ms (s) "
          "| rapier explicit springs (s) | ratio | rapier implicit springs (s) | ratio | explicit + MCAP (s) | lumped (s) | ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    a.flexlink = os.path.abspath(a.flexlink)
    with tempfile.TemporaryDirectory() as tmp:
        # MuJoCo writes MUJOCO_LOG.TXT into the working folder when a probed step is unstable.
        os.chdir(tmp)
        for n in [int(x) for x in a.elements.split(",")]:
            urdf = os.path.join(tmp, f"n{n}.urdf")
            subprocess.run(
                [a.flexlink, "model", "beam", "--elements", str(n), "--damping-ratio", "0.01", "--out", urdf],
                check=True, capture_output=True,
            )
            text = open(urdf).read()
            # flexlink's step in the paper scenario: two equal steps per 1/1200 s period, each of
            # solver_iterations = 2 substeps; spring_theta beta = 0.5.
            dt = 1.0 / 1200 / 2
            zeta_mj, w1 = mujoco_zeta(text, dt)
            zeta_fl = 0.5 * w1 * (dt / 2) / 2
            mj, steps = time_mujoco(mujoco_model(text, dt), a.repeats)
            mj_1ms, _ = time_mujoco(mujoco_model(text, 1e-3), a.repeats)
            scen = os.path.join(tmp, f"paper-n{n}.toml")
            open(scen, "w").write(re.sub(r'urdf = "[^"]+"', f'urdf = "{urdf}"', base))
            fl_mcap = time_flexlink(a.flexlink, scen, a.repeats, out=os.path.join(tmp, "run.mcap"), scheme="explicit")
            fl_ex = time_flexlink(a.flexlink, scen, a.repeats, scheme="explicit")
            fl_im = time_flexlink(a.flexlink, scen, a.repeats, scheme="implicit")
            lumped = os.path.join(tmp, f"paper-n{n}-lumped.toml")
            open(lumped, "w").write(open(scen).read() + '\n[physics]\nbackend = "lumped"\n')
            fl_l = time_flexlink(a.flexlink, lumped, a.repeats)
            zeta_mj = "diverges" if zeta_mj is None else f"{zeta_mj:.0e}"
            mj_1ms = "diverges" if mj_1ms is None else f"{mj_1ms:.3f}"
            # The explicit springs' numerical damping: about 1e-5 at these steps (tests/link.rs measures it).
            ratio = (lambda x: f"{x / mj:.2f}") if mj is not None else (lambda x: "-")
            mj_text = f"{mj:.3f}" if mj is not None else "diverges"
            print(
                f"| {n} | {zeta_fl:.1e} / ~1e-5 / {zeta_mj} | {mj_text} | {mj_1ms} | {fl_ex:.3f} | {ratio(fl_ex)} | "
                f"{fl_im:.3f} | {ratio(fl_im)} | {fl_mcap:.3f} | {fl_l:.4f} | {ratio(fl_l)} |"
            )
            sys.stdout.flush()


if __name__ == "__main__":
    main()
