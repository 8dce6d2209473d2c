#!/usr/bin/python3
"""Plot an operator trajectory (CSV t,x,y,z in s and Touch mm): the path in 3-D coloured by pen speed,
and the speed profile over time. Writes a PNG (matplotlib Agg, no display needed).

Usage: /usr/bin/python3 scripts/plot_trajectory.py FILE.csv [--out FILE.png] [--start S] [--seconds N]
                                                    [--title TEXT] [--dpi N]
Defaults: the first 20 s of the file, PNG next to the CSV (same name, .png).
Exit code 0 on success, 1 on a bad or unreadable file (one-line message), 2 on bad usage.
"""
import argparse
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path):
    with open(path, "r", encoding="utf-8") as f:
        header = f.readline().strip().split(",")
        if [h.strip().lower() for h in header[:4]] != ["t", "x", "y", "z"]:
            raise ValueError(f"{path}:1: header must start with t,x,y,z, got {','.join(header)!r}")
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=(0, 1, 2, 3), ndmin=2, comments="#")
    if data.shape[0] < 3:
        raise ValueError(f"{path}: needs at least 3 samples, has {data.shape[0]}")
    if not np.all(np.isfinite(data)):
        raise ValueError(f"{path}: contains non-finite values")
    return data[:, 0], data[:, 1:4]


def speeds(t, p):
    v = np.zeros(len(t))
    v[1:-1] = np.linalg.norm(p[2:] - p[:-2], axis=1) / (t[2:] - t[:-2])
    v[0] = np.linalg.norm(p[1] - p[0]) / (t[1] - t[0])
    v[-1] = np.linalg.norm(p[-1] - p[-2]) / (t[-1] - t[-2])
    return v


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv")
    ap.add_argument("--out", help="PNG to write (default: CSV name with .png)")
    ap.add_argument("--start", type=float, default=0.0, help="first second to show (default 0)")
    ap.add_argument("--seconds", type=float, default=20.0, help="length of the window in s (default 20, <=0: all)")
    ap.add_argument("--title", default=None)
    ap.add_argument("--dpi", type=int, default=110)
    a = ap.parse_args()
    try:
        t, p = load(a.csv)
    except (OSError, ValueError) as e:
        print(f"plot_trajectory: {e}", file=sys.stderr)
        return 1
    v = speeds(t, p)
    t_rel = t - t[0]
    sel = t_rel >= a.start
    if a.seconds > 0:
        sel &= t_rel <= a.start + a.seconds
    if sel.sum() < 3:
        print(f"plot_trajectory: {a.csv}: no samples in [{a.start}, {a.start + a.seconds}] s", file=sys.stderr)
        return 1
    ts, ps, vs = t_rel[sel], p[sel], v[sel]
    out = a.out or os.path.splitext(a.csv)[0] + ".png"

    fig = plt.figure(figsize=(10, 10))
    grid = fig.add_gridspec(2, 1, height_ratios=[2.3, 1])
    ax = fig.add_subplot(grid[0], projection="3d")
    # Segments coloured by speed: pen lifts and fast moves stand out from slow drawing.
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    segs = np.stack([ps[:-1], ps[1:]], axis=1)
    vmax = max(1.0, float(np.percentile(vs, 99)))
    lc = Line3DCollection(segs, cmap="viridis", norm=plt.Normalize(0, vmax), linewidths=0.8)
    lc.set_array(0.5 * (vs[:-1] + vs[1:]))
    ax.add_collection3d(lc)
    lo, hi = ps.min(axis=0), ps.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.5 * max(1.0, float((hi - lo).max()))
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.set_box_aspect((1, 1, 1))
    cb = fig.colorbar(lc, ax=ax, shrink=0.6, pad=0.1)
    cb.set_label("pen speed (mm/s)")
    title = a.title or os.path.basename(a.csv)
    ax.set_title(f"{title}: {ts[0]:.1f}-{ts[-1]:.1f} s of {t_rel[-1]:.1f} s (Touch space)")

    ax2 = fig.add_subplot(grid[1])
    ax2.plot(ts, vs, lw=0.7, color="tab:blue")
    med = float(np.median(v))
    ax2.axhline(med, color="tab:orange", lw=0.8, ls="--", label=f"median of file {med:.1f} mm/s")
    ax2.set_xlabel("time (s)")
    ax2.set_ylabel("pen speed (mm/s)")
    ax2.set_xlim(ts[0], ts[-1])
    ax2.set_ylim(0, vmax * 1.05)
    ax2.grid(alpha=0.3)
    ax2.legend(loc="upper right")
    fig.tight_layout()
    tmp = out + ".tmp.png"
    fig.savefig(tmp, dpi=a.dpi)
    os.replace(tmp, out)  # a whole picture or none
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
