"""The command's chatter (``closed_loop::metrics::chatter``) against an independent computation.

The definition (docs/scenarios.md, ``[metrics]``): the command held between samples (zero-order
hold) on a 1 kHz grid on the record's own clock over the span, its 51-point (50 ms) centred moving
mean taken out; the residual's RMS, and the peak of its Welch density (scipy's defaults: 2048-point
Hann segments overlapping by half, each de-meaned) between 5 and 60 Hz, refined by a parabola
through the logarithm of the largest bin and its neighbours. Here that is written again with numpy
and scipy, from the CSV a run writes and from the published logs.
"""

from pathlib import Path

import numpy as np
import pytest
import scipy.signal

import flexlink

ROOT = Path(__file__).resolve().parents[2]
LOGS = ROOT / "data" / "paper-logs"


def chatter_numpy(t, u, a, b):
    rel = t - t[0]
    b = min(b, rel[-1])
    grid = a + np.arange(int(np.floor((b - a) * 1000.0 + 1e-9)) + 1) / 1000.0
    held = u[np.clip(np.searchsorted(rel, grid, side="right") - 1, 0, len(u) - 1)]
    mean = np.convolve(held, np.ones(51) / 51.0, mode="valid")
    r = held[25 : len(held) - 25] - mean
    f, p = scipy.signal.welch(r, fs=1000.0, nperseg=min(2048, len(r)))
    k = np.flatnonzero((f >= 5.0) & (f <= 60.0))
    k = k[np.argmax(p[k])]
    y0, y1, y2 = np.log(p[k - 1 : k + 2])
    den = y0 - 2.0 * y1 + y2
    peak = f[k] + (0.5 * (y0 - y2) / den if den < 0 else 0.0) * (f[1] - f[0])
    return float(np.sqrt(np.mean(r**2))), float(peak), f, p


@pytest.mark.parametrize("log", ["results_int.txt", "results_ada.txt"])
def test_the_logs_chatter_equals_numpy_and_scipy(log):
    d = np.loadtxt(LOGS / log)
    t, u = d[:, 0], d[:, 9]
    rms, peak, f, p = chatter_numpy(t, u, 4.0, 10.0)
    c = flexlink.chatter(t, u, span=(4.0, 10.0))
    assert c is not None
    assert c["rms_u"] == pytest.approx(rms, rel=1e-12)
    assert c["peak_hz"] == pytest.approx(peak, abs=1e-9)
    np.testing.assert_allclose(c["freq_hz"], f, rtol=1e-12)
    np.testing.assert_allclose(c["psd"], p, rtol=1e-9, atol=1e-12 * p.max())
    # The logs' own figures: the intelligent run chatters at 13.1 Hz, the adaptive at 11.0 Hz.
    expected = {"results_int.txt": (0.407, 13.11), "results_ada.txt": (0.150, 10.99)}[log]
    assert (round(rms, 3), round(peak, 2)) == expected


def test_a_runs_chatter_metric_equals_numpy_and_scipy_on_its_csv(tmp_path):
    sc = flexlink.load(ROOT / "scenarios" / "paper-as-run-intelligent-two-inertia.toml")
    out = tmp_path / "run.csv"
    r = flexlink.run(sc, csv=out)
    d = np.genfromtxt(out, delimiter=",", names=True)
    rms, peak, _, _ = chatter_numpy(d["time_s"], d["u"], 4.0, 10.0)
    assert r.metrics["chatter_rms_u"] == pytest.approx(rms, rel=1e-9)
    assert r.metrics["chatter_peak_hz"] == pytest.approx(peak, abs=1e-6)


def test_too_short_a_span_has_no_chatter_and_bad_input_is_refused():
    t = np.arange(100) * 1e-3
    assert flexlink.chatter(t, np.sin(t), span=(0.0, 0.05)) is None
    with pytest.raises(flexlink.FlexlinkError, match="must match"):
        flexlink.chatter(t, t[:-1])
    with pytest.raises(flexlink.FlexlinkError, match="never decrease"):
        flexlink.chatter(t[::-1], t)
