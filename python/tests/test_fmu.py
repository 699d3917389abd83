"""The FMU that ``flexlink fmu`` writes, checked and run by FMPy (a tool nobody here wrote).

FMPy validates every FMU written here and simulates it; stepped at the control period with given
commands, its outputs equal ``flexlink.Sim``'s to 1e-12 on both backends; two instances side by side
and a reset give the same trajectory; a PD around it equals ``flexlink.run`` with the same PD as a
callable; bad use gives ``fmi2Error`` with a logged reason and the process goes on.
"""

import ctypes
import os
import sys
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

import flexlink  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("FLEXLINK_BIN", str(ROOT / "target" / "release" / "flexlink"))
HUB_PD = ROOT / "scenarios" / "hub-pd.toml"
ROTARY = ROOT / "scenarios" / "rotary-flexible-link.toml"
SHORT = {"duration_secs": 2.0}
BACKENDS = {"rapier": {}, "lumped": {"physics.backend": "lumped"}}


def export(tmp_path, scenario, sets, name="plant.fmu"):
    out = tmp_path / name
    args = [BIN, "fmu", str(scenario), "--out", str(out), "--quiet"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v!r}" if isinstance(v, str) else f"{k}={v}"]
    subprocess.run(args, check=True, capture_output=True, text=True)
    return out


class Plant:
    """One FMU instance through FMPy's FMU2Slave, its log messages kept."""

    def __init__(self, fmu, name="plant"):
        self.md = read_model_description(str(fmu))
        self.dir = extract(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []

        def logger(env, instance, status, category, message):
            self.messages.append((status, message.decode()))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self.callbacks.allocateMemory = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t)(0)
        self.callbacks.freeMemory = ctypes.CFUNCTYPE(None, ctypes.c_void_p)(0)
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(callbacks=self.callbacks)
        self.h = self.md.defaultExperiment.stepSize
        self.t = 0.0

    def start(self, **parameters):
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for k, v in parameters.items():
            if isinstance(v, int):
                self.slave.setInteger([self.vr[k]], [v])
            else:
                self.slave.setReal([self.vr[k]], [v])
        self.slave.exitInitializationMode()
        self.t = 0.0

    def get(self, *names):
        return self.slave.getReal([self.vr[n] for n in names])

    def step(self, u, h=None):
        h = self.h if h is None else h
        self.slave.setReal([self.vr["command_u"]], [u])
        self.slave.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


OUTPUTS = ["encoder_angle_rad", "tip_accel_mps2", "hub_angle_rad", "hub_rate_radps", "tip_deflection_m"]


def sim_outputs(obs):
    return [obs.hub_angle_rad, obs.tip_accel_mps2, obs.truth.hub_angle_rad, obs.truth.hub_rate_radps,
            obs.truth.tip_deflection_m]


def commands(n, seed=3):
    """A command sequence that excites the link: steps and a chirp, within the drive's range."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 1200.0
    return 0.6 * np.sign(np.sin(2 * np.pi * 1.5 * t)) + 0.3 * np.sin(2 * np.pi * (2 + 10 * t) * t) \
        + 0.05 * rng.standard_normal(n)


@pytest.mark.parametrize("scenario", [HUB_PD, ROTARY])
def test_fmpy_validates_and_simulates_every_fmu_written(tmp_path, scenario):
    for backend, sets in BACKENDS.items():
        fmu = export(tmp_path, scenario, {**SHORT, **sets}, f"{backend}.fmu")
        assert validate_fmu(str(fmu)) == [], backend
        md = read_model_description(str(fmu), validate=True)
        names = {v.name: v for v in md.modelVariables}
        assert names["command_u"].causality == "input" and names["hub_torque_nm"].unit == "N.m"
        for out in OUTPUTS:
            assert names[out].causality == "output"
        assert names["seed"].causality == "parameter" and names["seed"].start == "1"
        assert ("link_deflection_rad" in names) == (scenario == ROTARY)
        table = np.array([(0.0, 0.5, 0.0), (0.5, 0.5, 0.0)],
                         dtype=[("time", float), ("command_u", float), ("hub_torque_nm", float)])
        res = simulate_fmu(str(fmu), stop_time=0.5, output=OUTPUTS, input=table)
        assert len(res) == round(0.5 / md.defaultExperiment.stepSize) + 1
        assert np.all(np.isfinite(res["hub_angle_rad"]))
        assert abs(res["hub_angle_rad"][-1]) > 1e-3  # the command moved the hub


@pytest.mark.parametrize("backend", BACKENDS)
def test_fmu_stepped_at_the_control_period_equals_sim(tmp_path, backend):
    sets = {**SHORT, **BACKENDS[backend]}
    fmu = export(tmp_path, HUB_PD, sets)
    sim = flexlink.Sim(flexlink.load(HUB_PD, set=sets))
    obs = sim.reset()
    a, b = Plant(fmu, "a"), Plant(fmu, "b")
    a.start()
    b.start()
    n = 2000
    us = commands(n)
    ya, yb, ys = [], [], []
    for u in us:
        ya.append(a.get(*OUTPUTS))
        yb.append(b.get(*OUTPUTS))
        ys.append(sim_outputs(obs))
        a.step(u)
        b.step(u)
        obs = sim.step(u)
    ya, yb, ys = map(np.array, (ya, yb, ys))
    scale = np.max(np.abs(ys), axis=0)
    assert np.all(scale > 0)
    np.testing.assert_allclose(ya, ys, rtol=0, atol=1e-12 * scale.max())
    assert np.array_equal(ya, yb)  # two instances side by side
    # A reset starts the same trajectory again.
    a.slave.reset()
    a.start()
    again = []
    for u in us[:500]:
        again.append(a.get(*OUTPUTS))
        a.step(u)
    assert np.array_equal(np.array(again), ya[:500])
    # A seed set as a parameter gives the Sim's run with that seed.
    a.slave.reset()
    a.start(seed=7)
    obs = sim.reset(seed=7)
    for u in us[:200]:
        np.testing.assert_allclose(a.get(*OUTPUTS), sim_outputs(obs), rtol=0, atol=1e-12 * scale.max())
        a.step(u)
        obs = sim.step(u)
    a.close()
    b.close()


def test_a_step_of_several_physics_steps_and_the_external_torque(tmp_path):
    sets = {**SHORT, **BACKENDS["lumped"]}
    fmu = export(tmp_path, HUB_PD, sets)
    p, q = Plant(fmu, "p"), Plant(fmu, "q")
    p.start()
    q.start()
    # Three control periods in one step (a whole number of physics steps) land where three steps do
    # (to the clock's nanosecond rounding of each period).
    for _ in range(40):
        p.step(2.5, 3 * p.h)
        for _ in range(3):
            q.step(2.5)
    np.testing.assert_allclose(p.get(*OUTPUTS), q.get(*OUTPUTS), rtol=1e-9, atol=1e-12)
    assert p.get("hub_rate_radps")[0] > 0.1
    p.close()
    q.close()
    # A torque from outside turns the hub with no command.
    r = Plant(fmu, "r")
    r.start()
    r.slave.setReal([r.vr["hub_torque_nm"]], [0.2])
    for _ in range(100):
        r.step(0.0)
    assert r.get("hub_rate_radps")[0] > 0.1
    r.close()


def test_a_pd_around_the_fmu_equals_run_with_the_same_pd(tmp_path):
    # The callable's command in double precision, as the FMU takes it.
    sets = {**SHORT, **BACKENDS["lumped"], "controller_precision": "f64"}
    fmu = export(tmp_path, HUB_PD, sets)
    kp, kd, target, h = 6.0, 0.4, 0.5, 1.0 / 1200.0

    def pd():
        prev = [None]

        def law(theta):
            rate = 0.0 if prev[0] is None else (theta - prev[0]) / h
            prev[0] = theta
            return kp * (target - theta) - kd * rate

        return law

    law = pd()
    res = flexlink.run(flexlink.load(HUB_PD, set=sets), controller=lambda obs: law(obs.hub_angle_rad))
    p = Plant(fmu)
    p.start()
    law = pd()
    us, hub = [], []
    for _ in range(res.samples):
        theta, truth = p.get("encoder_angle_rad", "hub_angle_rad")
        hub.append(truth)
        us.append(law(theta))
        p.step(us[-1])
    p.close()
    np.testing.assert_allclose(us, res["control.u"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(hub, res["state.hub_angle_rad"], rtol=0, atol=1e-12)
    assert abs(hub[-1] - target) < 0.05  # the PD got there


def test_bad_use_is_fmi2error_with_a_logged_reason(tmp_path):
    sets = {**SHORT, **BACKENDS["lumped"]}
    fmu = export(tmp_path, HUB_PD, sets)
    p = Plant(fmu)

    def refused(call, *words):
        p.messages.clear()
        with pytest.raises(FMICallException):
            call()
        text = " ".join(m for _, m in p.messages)
        assert all(w in text for w in words), text

    # Out of order: a step before initialisation.
    refused(lambda: p.slave.doStep(0.0, p.h), "fmi2DoStep", "initialised")
    p.start()
    # A step that is no whole number of physics steps.
    refused(lambda: p.slave.doStep(0.0, 0.7 * p.h), "whole number of physics steps")
    # A NaN input.
    refused(lambda: p.slave.setReal([p.vr["command_u"]], [float("nan")]), "command_u", "not a finite number")
    # A parameter after initialisation.
    refused(lambda: p.slave.setInteger([p.vr["seed"]], [3]), "seed", "before initialisation")
    # An output set.
    refused(lambda: p.slave.setReal([p.vr["hub_angle_rad"]], [1.0]), "output")
    # Unsupported: FMU state.
    refused(lambda: p.slave.getFMUstate(), "canGetAndSetFMUstate")
    # The instance still works after all that.
    p.step(0.2)
    assert np.isfinite(p.get("hub_angle_rad")[0])
    p.close()

    # A parameter the scenario refuses: the loader's reason, at initialisation.
    q = Plant(fmu, "q")
    q.slave.setupExperiment(startTime=0.0)
    q.slave.enterInitializationMode()
    q.slave.setReal([q.vr["actuator.saturation_u"]], [-1.0])
    q.messages.clear()
    with pytest.raises(FMICallException):
        q.slave.exitInitializationMode()
    assert "saturation_u" in " ".join(m for _, m in q.messages)
    q.slave.freeInstance()


@pytest.mark.parametrize("damage", ["missing", "malformed"])
def test_a_missing_or_malformed_scenario_fails_instantiation(tmp_path, damage):
    fmu = export(tmp_path, HUB_PD, SHORT)
    md = read_model_description(str(fmu))
    d = extract(str(fmu))
    scenario = Path(d) / "resources" / "scenario.toml"
    if damage == "missing":
        scenario.unlink()
    else:
        scenario.write_text(scenario.read_text().replace("kp = 6.0", "kp = = 6.0"))
    messages = []

    def logger(env, instance, status, category, message):
        messages.append(message.decode())

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t)(0)
    cb.freeMemory = ctypes.CFUNCTYPE(None, ctypes.c_void_p)(0)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="flexlink", instanceName="x")
    with pytest.raises(Exception):
        slave.instantiate(callbacks=cb)
    text = " ".join(messages)
    assert "fmi2Instantiate" in text and ("scenario" in text or "GUID" in text), text
    shutil.rmtree(d, ignore_errors=True)


def test_the_cli_refuses_bad_exports(tmp_path):
    def fails(*args):
        r = subprocess.run([BIN, "fmu", *map(str, args)], capture_output=True, text=True)
        assert r.returncode == 1 and "panicked" not in r.stderr, r.stderr
        return r.stderr

    assert "no-such.toml" in fails(tmp_path / "no-such.toml", "--out", tmp_path / "x.fmu")
    assert ".fmu" in fails(HUB_PD, "--out", tmp_path / "x.zip")
    out = export(tmp_path, HUB_PD, SHORT)
    before = out.read_bytes()
    assert "--force" in fails(HUB_PD, "--out", out)
    assert out.read_bytes() == before
    # The same export gives the same bytes.
    again = export(tmp_path, HUB_PD, SHORT, "again.fmu")
    assert again.read_bytes() == before


def test_the_pages_blocks_run_as_written():
    """docs/fmu.md's shell blocks, then its Python block, in the repository as a reader runs them."""
    import re

    page = (ROOT / "docs" / "fmu.md").read_text()
    env = {**os.environ, "PATH": f"{Path(BIN).parent}{os.pathsep}{os.environ['PATH']}"}
    for block in re.findall(r"```sh\n(.*?)```", page, re.S):
        subprocess.run(["bash", "-euo", "pipefail", "-c", block], cwd=ROOT, env=env, check=True, capture_output=True)
    for block in re.findall(r"```python\n(.*?)```", page, re.S):
        subprocess.run([sys.executable, "-c", block], cwd=ROOT, env=env, check=True, capture_output=True)
