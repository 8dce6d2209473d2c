#!/usr/bin/env python3
"""Plot an RL training curve (curve.csv of `isc3 train ...`): episode reward r, Huber cost v, DC, S_e, eps.
The reward, DC and S_e are drawn per band of the episode's PSNR (10-20, 20-30, 30-40, 40-50 dB): the
training PSNR is drawn per episode, and mixed together the bands hide each other's trends. The reward of
each band is divided by the magnitude of its mean over the first 20 % of the episodes (the bands differ by
orders of magnitude), so -1 is where a band started and a rising line is a band that improves.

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
    panels = [("return_r", "$\\sum r_i$ / |first 20 %|, by band"), ("mean_v_mm2", "mean Huber cost $v_i$ (mm$^2$)"),
              ("dc", "duty cycle, by PSNR band"), ("se_mm", "$S_e$ (mm), by PSNR band"), ("eps", "$\\epsilon$")]
    bands = [(10, 20), (20, 30), (30, 40), (40, 50.001)]
    band_colors = ["tab:red", "tab:orange", "tab:green", "tab:blue"]
    styles = ["-", "--", ":", "-."]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 11), sharex=True)
    for n_in, path in enumerate(inputs):
        d = read(path)
        base = path.split("/")[-1]
        # out/rl/<scheme>/curve.csv or assets/models/<scheme>.curve.csv
        label = (path.split("/")[-2] if "/" in path else path) if base == "curve.csv" else base.split(".curve")[0]
        style = styles[n_in % len(styles)]
        for ax, (key, title) in zip(axes, panels):
            y = d[key]
            if key in ("return_r", "dc", "se_mm"):
                for (lo, hi), color in zip(bands, band_colors):
                    sel = (d["psnr_db"] >= lo) & (d["psnr_db"] < hi)
                    if not sel.any():
                        continue
                    yb = y[sel]
                    if key == "return_r":
                        first = sel & (np.arange(len(y)) < len(y) // 5)
                        if not first.any():
                            continue
                        yb = yb / abs(y[first].mean())
                    ys = smooth(yb, 30 if key == "return_r" else 10)
                    ep = d["episode"][sel][len(y[sel]) - len(ys):]
                    name = f"{lo:.0f}-{hi:.0f} dB" + (f" ({label})" if len(inputs) > 1 else "")
                    ax.plot(ep, ys, style, color=color, label=name if key == "return_r" else None)
                if key == "se_mm":
                    ax.set_yscale("log")
            else:
                ax.plot(d["episode"], y, alpha=0.25)
                ys = smooth(y)
                ax.plot(d["episode"][len(y) - len(ys):], ys, style, label=label, color=ax.lines[-1].get_color())
            ax.set_ylabel(title)
    axes[0].legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel("episode")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
