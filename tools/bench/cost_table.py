#!/usr/bin/env python3
"""The README's cost table from `cargo bench --bench run` (criterion's medians in target/criterion):
wall time per 10-s run of the hub PD against N and against the loop rate, with the growth exponent
fitted by least squares on log-log axes over the points given."""

import json
import math
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CRIT = os.path.join(ROOT, "target", "criterion")


def median(group, bench, param):
    """The median (s), or None where the benchmark has no result (it did not run, or stopped)."""
    path = os.path.join(CRIT, group, bench, str(param), "new", "estimates.json")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)["median"]["point_estimate"] * 1e-9


def slope(xs, ys):
    lx = [math.log(x) for x in xs]
    ly = [math.log(y) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


def main():
    ns = {"lumped": [1, 2, 4, 8, 16, 32, 64, 128], "rapier": [1, 2, 4, 8, 16, 32]}  # 128: "-" (refused)
    print("| N | " + " | ".join(str(n) for n in ns["lumped"]) + " | exponent (N >= 8) |")
    print("|---|" + "---|" * (len(ns["lumped"]) + 1))
    for backend, n_list in ns.items():
        walls = [median("pd_10s_vs_n", backend, n) for n in n_list]
        big = [(n, w) for n, w in zip(n_list, walls) if n >= 8 and w is not None]
        k = slope([n for n, _ in big], [w for _, w in big])
        cells = ["-" if w is None else f"{w * 1e3:.3g} ms / RTF {10.0 / w:.0f}" for w in walls]
        cells += ["-"] * (len(ns["lumped"]) - len(walls))
        print(f"| {backend} | " + " | ".join(cells) + f" | {k:.2f} |")
    print()
    hz = [300, 1200, 4800]
    print("| loop (Hz), N = 8 | " + " | ".join(str(h) for h in hz) + " | exponent |")
    print("|---|" + "---|" * (len(hz) + 1))
    for backend in ["lumped", "rapier"]:
        walls = [median("pd_10s_n8_vs_loop_hz", backend, h) for h in hz]
        have = [(h, w) for h, w in zip(hz, walls) if w is not None]
        k = f"{slope([h for h, _ in have], [w for _, w in have]):.2f}" if len(have) > 1 else "-"
        print(f"| {backend} | " + " | ".join("-" if w is None else f"{w * 1e3:.3g} ms" for w in walls) + f" | {k} |")


if __name__ == "__main__":
    sys.exit(main())
