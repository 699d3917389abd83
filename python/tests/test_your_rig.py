"""A rig of one's own, end to end: logs written by an independent model of a Quanser-style rotary
flexible link (``tools/rigs/rotary_flexible_link.py``: its two-DOF equations integrated there, in
numpy, not by flexlink), in the rig's own layout (milliseconds, degrees, a header of its own names),
fitted by ``flexlink calibrate`` on the square-wave experiment, and the fit scored on the chirp
experiment it did not see.

Run by ``tools/test-all`` (``FLEXLINK_BIN`` names the binary).
"""

import importlib.util
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("FLEXLINK_BIN", str(ROOT / "target" / "release" / "flexlink"))
SCENARIO = ROOT / "scenarios" / "rotary-flexible-link.toml"
DATA = ROOT / "data" / "rotary-flexible-link"


def rig():
    spec = importlib.util.spec_from_file_location("rig", ROOT / "tools" / "rigs" / "rotary_flexible_link.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("rig")
    m = rig()
    for kind in ("square", "chirp"):
        m.write(d / f"{kind}.csv", kind)
    return d


def test_the_shipped_logs_are_what_the_script_writes(logs):
    for kind in ("square", "chirp"):
        made = np.loadtxt(logs / f"{kind}.csv", delimiter=",", skiprows=2)
        shipped = np.loadtxt(DATA / f"{kind}.csv", delimiter=",", skiprows=2)
        assert made.shape == shipped.shape
        assert np.max(np.abs(made - shipped)) <= 1e-9, kind


# The true values of the script's rig, in flexlink's terms: its stiffness K_s is the beam's
# 4.1208 EI / L (the clamped first mode), so E = K_s L / (4.1208 w t^3 / 12) for the scenario's
# 20 mm x 1 mm strip; its hub J_eq is the beam's hub inertia.
K_S, LENGTH, WIDTH, THICKNESS, J_EQ = 1.3, 0.419, 0.02, 0.001, 0.0021
E_TRUE = K_S * LENGTH / (4.1208 * WIDTH * THICKNESS**3 / 12)


def calibrate(logs, *extra):
    args = [
        BIN, "calibrate", "--quiet", "--json",
        "--target", f"{SCENARIO},{logs / 'square.csv'}",
        "--validate", f"{SCENARIO},{logs / 'chirp.csv'}",
        # The box of docs/your-rig.md: half to twice the true modulus.
        "--fit", "model.beam.youngs_modulus_pa=3.97e10..1.59e11",
        "--fit", "model.beam.hub_inertia_kgm2=0.001..0.004",
        "--cost", "closed-loop", "--draws", "0", *extra,
    ]
    out = subprocess.run(args, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    c = json.loads(out.stdout)
    got = {p["key"]: p["value"] for p in c["params"]}
    e, j = got["model.beam.youngs_modulus_pa"], got["model.beam.hub_inertia_kgm2"]
    v = c["validations"][0]
    report = (
        f"E {e:.4e} ({e / E_TRUE - 1:+.2%}), J {j:.5f} ({j / J_EQ - 1:+.2%}); the chirp predicted: hub angle "
        f"{v['hub_angle_rms_rad']:.4g} rad RMS off ({v['hub_angle_rms_rad'] / v['log_hub_angle_rms_rad']:.2%} of "
        f"its RMS), deflection {v['deflection_rms_rad']:.4g} rad off "
        f"({v['deflection_rms_rad'] / v['log_deflection_rms_rad']:.1%} of its RMS)"
    )
    print(report)
    return e, j, v, report


def test_the_hub_alone_recovers_the_rig_and_predicts_the_experiment_it_did_not_see(logs):
    # The encoder alone (the gauge weighed 0, so it only validates): the rig's stiffness within 2%
    # and its hub within 5%, the chirp's hub angle within 5% of its RMS, its deflection within 20%.
    e, j, v, report = calibrate(logs, "--deflection-weight", "0")
    assert abs(e / E_TRUE - 1) <= 0.02, report
    assert abs(j / J_EQ - 1) <= 0.05, report
    assert v["hub_angle_rms_rad"] <= 0.05 * v["log_hub_angle_rms_rad"], report
    assert v["deflection_rms_rad"] <= 0.20 * v["log_deflection_rms_rad"], report


def test_the_gauge_weighed_in_moves_the_stiffness_by_the_models_difference(logs):
    # With the deflection weighed as the hub angle, the fit trades the two: flexlink's link is a
    # beam, the script's a rigid bar on a spring, and at the same clamped first mode the beam's tip
    # angle under a hub acceleration is 11 * 3 * 4.1208 / 120 = 1.133 times the bar's
    # (docs/your-rig.md#what-the-fit-finds). The stiffness the fit finds is stiffer than the bar's
    # by part of that, and the predictions stay within the same bounds.
    e, j, v, report = calibrate(logs)
    assert 0.02 < e / E_TRUE - 1 < 0.133, report
    assert abs(j / J_EQ - 1) <= 0.05, report
    assert v["hub_angle_rms_rad"] <= 0.05 * v["log_hub_angle_rms_rad"], report
    assert v["deflection_rms_rad"] <= 0.20 * v["log_deflection_rms_rad"], report


def test_the_pages_commands_run_as_written(tmp_path):
    # docs/your-rig.md's shell blocks, in order, in a scratch copy of what they read, with this
    # build's `flexlink` first on the PATH: each exits 0, and the figures the page quotes are printed.
    for d in ("scenarios", "data", "models"):
        shutil.copytree(ROOT / d, tmp_path / d)
    page = (ROOT / "docs" / "your-rig.md").read_text()
    blocks = re.findall(r"```sh\n(.*?)```", page, re.S)
    assert len(blocks) >= 3
    env = dict(os.environ, PATH=f"{Path(BIN).resolve().parent}{os.pathsep}{os.environ['PATH']}")
    printed = ""
    for block in blocks:
        out = subprocess.run(["bash", "-ec", block], cwd=tmp_path, env=env, capture_output=True, text=True)
        assert out.returncode == 0, f"{block}\n{out.stderr}"
        printed += out.stdout
    assert "hub angle RMS difference 0.0009 rad" in printed, printed
    assert "model.beam.youngs_modulus_pa = 79" in printed, printed
    assert (tmp_path / "scenarios" / "rig-fitted.toml").exists() and (tmp_path / "flexlink-out" / "rig.npz").exists()
