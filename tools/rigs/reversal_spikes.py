"""How spiky a command's chatter is, and how much of it falls at the hub's reversals.

The residual is flexlink's chatter residual (``flexlink.chatter``'s definition: the command held on a
1 kHz grid over 4-10 s, its 51-point centred mean taken out). Printed per record: the residual's
excess kurtosis (0 for a Gaussian, -1.5 for a sine), its largest magnitude, and the share of its
energy within 60 ms of the paper reference's reversals (theta_d = (pi/4) cos(pi t) turns at whole
seconds), against the share of time those windows take (0.11).

    python3 tools/rigs/reversal_spikes.py data/paper-logs/results_int.txt run.csv ...

A file is a 10-column log (whitespace) or a run's CSV (``flexlink run --csv``).
"""

import sys

import numpy as np
import scipy.stats


def record(path):
    if path.endswith(".csv"):
        d = np.genfromtxt(path, delimiter=",", names=True)
        return d["time_s"], d["u"]
    d = np.loadtxt(path)
    return d[:, 0], d[:, 9]


def residual(t, u, a=4.0, b=10.0):
    rel = t - t[0]
    b = min(b, rel[-1])
    grid = a + np.arange(int(np.floor((b - a) * 1000.0 + 1e-9)) + 1) / 1000.0
    held = u[np.clip(np.searchsorted(rel, grid, side="right") - 1, 0, len(u) - 1)]
    r = held[25:-25] - np.convolve(held, np.ones(51) / 51.0, mode="valid")
    return grid[25:-25], r


for path in sys.argv[1:]:
    g, r = residual(*record(path))
    near = np.min(np.abs(g[:, None] - np.arange(4, 11)[None, :]), axis=1) < 0.06
    share = (r[near] ** 2).sum() / (r**2).sum()
    print(
        f"{path}: kurtosis {scipy.stats.kurtosis(r):.1f}, peak |r| {abs(r).max():.2f} u, "
        f"{share:.2f} of the energy within 60 ms of reversals ({near.mean():.2f} of the time)"
    )
