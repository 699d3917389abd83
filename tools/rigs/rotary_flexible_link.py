#!/usr/bin/env python3
"""A rotary flexible link (Quanser-style) as its two-DOF model, integrated here on its own, logging
open-loop experiments in the rig's layout: a stand-in for a researcher's own rig and its logs.

It shares no code with flexlink: the model is the textbook one those rigs are described by, a
rigid link of inertia J_l = m L^2 / 3 on a torsional spring K_s at the hub, the hub (inertia J_eq,
viscous damping B_eq) driven by a geared DC motor whose electrical time constant is neglected:

    J_eq th'' + J_l (th'' + al'') + B_eq th' = tau
    J_l (th'' + al'') + K_s al = 0
    tau = eta_g K_g eta_m k_t (V - K_g k_m th') / R_m

integrated by fourth-order Runge-Kutta at a tenth of the log's period, the voltage held from each
logged sample to the next. The log is the rig's: `t_ms` (milliseconds), `theta_deg` (the hub
encoder, 4096 counts a revolution, in degrees), `alpha_deg` (the strain gauge's deflection angle,
with noise and a 12-bit converter's step, in degrees), `Vm` (the commanded voltage).

    python3 tools/rigs/rotary_flexible_link.py square OUT.csv   # a square wave, 0.5 Hz, +-1.5 V
    python3 tools/rigs/rotary_flexible_link.py chirp OUT.csv    # a chirp, 0.2 -> 8 Hz, 1 V

Needs numpy only.
"""

import sys

import numpy as np

# The published values of a Quanser SRV02 rotary flexible link (the values docs/your-rig.md uses).
LINK_MASS_KG = 0.065
LINK_LENGTH_M = 0.419
K_S = 1.3  # link stiffness (N m/rad)
J_EQ = 0.0021  # hub equivalent inertia, motor and gears included (kg m^2)
B_EQ = 0.015  # hub equivalent viscous damping (N m s/rad)
K_G = 70.0  # gear ratio
ETA_G = 0.9  # gearbox efficiency
ETA_M = 0.69  # motor efficiency
K_T = 7.68e-3  # torque constant (N m/A)
K_M = 7.68e-3  # back-EMF constant (V s/rad)
R_M = 2.6  # armature resistance (ohm)
ENCODER_COUNTS = 4096
GAUGE_NOISE_RAD = 5e-4
GAUGE_STEP_RAD = 2.0 * 0.2 / 4096  # a 12-bit converter over +-0.2 rad

J_L = LINK_MASS_KG * LINK_LENGTH_M**2 / 3.0
PERIOD_S = 1e-3
DURATION_S = 10.0


def command(kind, t):
    """The voltage of the experiment at times t (s)."""
    if kind == "square":
        return np.where(np.floor(t / 1.0) % 2 == 0, 1.5, -1.5)
    if kind == "chirp":
        f0, f1 = 0.2, 8.0
        k = (f1 - f0) / DURATION_S
        return 1.0 * np.sin(2 * np.pi * (f0 * t + 0.5 * k * t * t))
    raise SystemExit(f"unknown experiment {kind!r}: square or chirp")


def derivative(x, v):
    """d/dt of x = (th, al, th', al') at voltage v."""
    _, al, th_d, al_d = x
    tau = ETA_G * K_G * ETA_M * K_T * (v - K_G * K_M * th_d) / R_M
    # [[J_eq + J_l, J_l], [J_l, J_l]] [th'', al''] = [f1, f2]: subtracting the rows,
    # J_eq th'' = f1 - f2, then al'' = f2 / J_l - th''.
    f1, f2 = tau - B_EQ * th_d, -K_S * al
    th_dd = (f1 - f2) / J_EQ
    return (th_d, al_d, th_dd, f2 / J_L - th_dd)


def rk4(x, v, h):
    """One fourth-order Runge-Kutta step of h seconds at voltage v."""
    k1 = derivative(x, v)
    k2 = derivative(tuple(a + 0.5 * h * b for a, b in zip(x, k1)), v)
    k3 = derivative(tuple(a + 0.5 * h * b for a, b in zip(x, k2)), v)
    k4 = derivative(tuple(a + h * b for a, b in zip(x, k3)), v)
    return tuple(a + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))


def simulate(kind, seed=7):
    """The logged experiment: times, encoder angle, gauge angle, voltage."""
    rng = np.random.default_rng(seed)
    n = int(round(DURATION_S / PERIOD_S)) + 1
    t = np.arange(n) * PERIOD_S
    v = command(kind, t)
    x = (0.0, 0.0, 0.0, 0.0)
    sub = 10
    h = PERIOD_S / sub
    theta, alpha = np.empty(n), np.empty(n)
    for k in range(n):
        theta[k], alpha[k] = x[0], x[1]
        vk = float(v[k])
        for _ in range(sub):
            x = rk4(x, vk, h)
    counts = np.floor(theta * ENCODER_COUNTS / (2 * np.pi))
    theta_meas = counts * 2 * np.pi / ENCODER_COUNTS
    alpha_meas = np.round((alpha + GAUGE_NOISE_RAD * rng.standard_normal(n)) / GAUGE_STEP_RAD) * GAUGE_STEP_RAD
    return t, theta_meas, alpha_meas, v


def write(path, kind):
    t, theta, alpha, v = simulate(kind)
    with open(path, "w") as f:
        f.write(f"# rotary flexible link, {kind} experiment (tools/rigs/rotary_flexible_link.py)\n")
        f.write("t_ms,theta_deg,alpha_deg,Vm\n")
        for row in zip(t * 1e3, np.degrees(theta), np.degrees(alpha), v):
            f.write("{:.3f},{:.6f},{:.6f},{:.6f}\n".format(*row))


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    write(sys.argv[2], sys.argv[1])
