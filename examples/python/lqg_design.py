"""A controller designed on flexlink's linear model, then run on the nonlinear rig model.

What a control researcher does with flexlink from Python:

1. take the plant as a linear model (``flexlink.linearize``: the lumped chain with the motor's
   linear part) and design on it with python-control: an LQR on the full state, and a Kalman filter
   that estimates that state from what the rig measures (the hub encoder and the tip
   accelerometer, whose zero-g offset it learns as a state of its own);
2. run that LQG controller closed loop on the rapier chain, through the encoder and accelerometer
   models and the actuator's saturation, dead band and friction, which the design never saw;
3. compare it with the paper's intelligent controller on the same scenario, and plot both.

    python examples/python/lqg_design.py [--duration 10] [--out flexlink-out/lqg.png]

Needs ``pip install ./python control matplotlib``.
"""

import argparse
from pathlib import Path

import control
import numpy as np

import flexlink

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "paper-intelligent.toml"


class Lqg:
    """LQR on the discrete model's state, a Kalman filter on [encoder angle, tip acceleration]."""

    def __init__(self, model, u_max=3.0, q_hub=1000.0, q_elastic=0.1, r=0.5):
        Ad, Bd, Cd, Dd, dt = model.discrete
        n = Ad.shape[0]
        nq = n // 2
        self.dt = dt
        # The command column only; the hub torque input is the plant's, not ours.
        self.A, self.B = Ad, Bd[:, :1]
        # LQR: the hub's tracking error and rate, the elastic angles and rates, the command's cost.
        Q = np.zeros((n, n))
        Q[0, 0], Q[nq, nq] = q_hub, 0.05 * q_hub
        for i in range(1, nq):
            Q[i, i], Q[nq + i, nq + i] = q_elastic * 1e3, q_elastic * 0.1
        self.K, _, _ = control.dlqr(self.A, self.B, Q, np.array([[r]]))
        # Kalman filter on the state and the accelerometer's offset (a random walk), measuring the
        # hub angle and the tip acceleration (the latter sees the command held before the sample).
        Aa = np.block([[self.A, np.zeros((n, 1))], [np.zeros((1, n)), np.ones((1, 1))]])
        Ca = np.vstack([np.r_[Cd[0], 0.0], np.r_[Cd[2], 1.0]])
        G = np.block([[Bd[:, 1:2], np.zeros((n, 1))], [np.zeros((1, 1)), np.ones((1, 1))]])
        Qn = np.diag([1e-4, 1e-8])  # a hub torque disturbance (N m)^2, the offset's drift
        enc = 2 * np.pi / 4096
        acc = 99e-6 * 9.80665 * np.sqrt(800 / 2)
        Rn = np.diag([enc**2 / 12, acc**2])
        # dlqe gives the predictor's gain, A M; the filter (correct, then act) uses M.
        L, _, _ = control.dlqe(Aa, G, Ca, Qn, Rn)
        self.M = np.linalg.solve(Aa, L)
        self.Aa, self.Ca, self.Dacc = Aa, Ca, Dd[2, 0]
        self.n, self.u_max = n, u_max
        self.reset()

    def reset(self):
        self.x = np.zeros(self.n + 1)
        self.u = 0.0

    def step(self, obs):
        # Predict with the command held since the last sample, correct with what was measured.
        prior = self.Aa @ self.x
        prior[: self.n] += self.B[:, 0] * self.u
        y = np.array([obs.hub_angle_rad, obs.tip_accel_mps2])
        y_hat = self.Ca @ prior + np.array([0.0, self.Dacc * self.u])
        self.x = prior + self.M @ (y - y_hat)
        # Regulate about the reference: the hub at theta_d turning at theta_d', the link straight.
        target = np.zeros(self.n)
        target[0], target[self.n // 2] = obs.reference_rad, obs.reference_radps
        # The drive saturates at u_max: command no more, so the filter predicts with what is applied.
        self.u = float(np.clip(-self.K[0] @ (self.x[: self.n] - target), -self.u_max, self.u_max))
        return self.u


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    p.add_argument("--out", type=Path, default=Path("flexlink-out/lqg.png"),
                   help="the figure (default flexlink-out/lqg.png, a folder git ignores)")
    a = p.parse_args()

    scenario = flexlink.load(SCENARIO, set={"duration_secs": a.duration})
    model = flexlink.linearize(scenario)
    lqg = Lqg(model)
    closed = control.ss(lqg.A - lqg.B @ lqg.K, lqg.B, np.eye(lqg.n), np.zeros((lqg.n, 1)), lqg.dt)
    print(f"{model}; LQR closed-loop poles within |z| < {max(abs(closed.poles())):.4f}")

    mine = flexlink.run(scenario, controller=lqg)
    paper = flexlink.run(scenario)
    for name, r in [("LQG on the linear model", mine), ("the paper's intelligent law", paper)]:
        m = r.metrics
        print(f"{name:30s} ITAE {m['itae']:7.3f}  max |u| {m['max_abs_u']:6.2f}  tip accel RMS {m['tip_accel_rms_mps2']:6.2f} m/s^2")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(6.7, 6.0), constrained_layout=True)
    t = mine["time_s"]
    ax[0].plot(t, mine["reference.theta_d_rad"], "k:", label="reference")
    ax[0].plot(t, mine["state.hub_angle_rad"], label="LQG")
    ax[0].plot(paper["time_s"], paper["state.hub_angle_rad"], "--", label="paper's law")
    ax[0].set_ylabel("hub angle (rad)")
    ax[0].legend(loc="upper right", fontsize="small")
    ax[1].plot(t, mine["state.tip_deflection_m"] * 1e3, label="LQG")
    ax[1].plot(paper["time_s"], paper["state.tip_deflection_m"] * 1e3, "--", label="paper's law")
    ax[1].set_ylabel("tip deflection (mm)")
    ax[2].plot(paper["time_s"], paper["control.u"], color="C1", lw=0.5, alpha=0.6, label="paper's law")
    ax[2].plot(t, mine["control.u"], color="C0", label="LQG")
    ax[2].set_ylabel("command (V)")
    ax[2].set_xlabel("time (s)")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=150)
    print(f"wrote {a.out}")
    return mine, paper


if __name__ == "__main__":
    main()
