#!/usr/bin/env python3
"""Plot an RL training curve (curve.csv of `isc3 train ...`): episode reward r, Huber cost v, DC, S_e, eps.

usage: /usr/bin/python3 scripts/plot_rl.py out/rl/hr-madrl/curve.csv out.png [more curve.csv ...]
"""
import csv
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{path}: no rows")
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def smooth(y, n=10):
    if len(y) < n:
        return y
    return np.convolve(y, np.ones(n) / n, mode="valid")


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    out = sys.argv[2]
    inputs = [sys.argv[1]] + sys.argv[3:]
    panels = [("return_r", "episode reward $\\sum r_i$"), ("mean_v_mm2", "mean Huber cost $v_i$ (mm$^2$)"),
              ("dc", "duty cycle"), ("se_mm", "$S_e$ (mm)"), ("eps", "$\\epsilon$")]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 11), sharex=True)
    for path in inputs:
        d = read(path)
        label = path.split("/")[-2] if "/" in path else path
        for ax, (key, title) in zip(axes, panels):
            y = d[key]
            ax.plot(d["episode"], y, alpha=0.25)
            ys = smooth(y)
            ax.plot(d["episode"][len(y) - len(ys):], ys, label=label, color=ax.lines[-1].get_color())
            ax.set_ylabel(title)
    axes[0].legend()
    axes[-1].set_xlabel("episode")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
