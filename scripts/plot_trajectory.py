#!/usr/bin/python3
"""Plot an operator trajectory (CSV t,x,y,z in s and Touch mm): the path in 3-D coloured by pen speed,
and the speed profile over time. Or, with --runs, simulated runs (`isc3 demo` writes them: runs/NAME_PdB.csv
with slot,t,pen_x..z,hand_x..z,sent,predicted,e_mm,sigma_mm,warmup in Panda-space mm): the pen's and the
hand's paths from above, one panel per run (a row per PSNR, a column per scheme), each with the channel
noise's std as a circle. Writes a PNG (matplotlib Agg, no display needed).

Usage: /usr/bin/python3 scripts/plot_trajectory.py FILE.csv [--out FILE.png] [--start S] [--seconds N]
                                                    [--title TEXT] [--dpi N]
       /usr/bin/python3 scripts/plot_trajectory.py --runs RUN.csv... --out FILE.png [--dpi N]
Defaults: the first 20 s of the file, PNG next to the CSV (same name, .png).
Exit code 0 on success, 1 on a bad or unreadable file (one-line message), 2 on bad usage.
"""
import argparse
import math
import os
import re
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


RUN_COLUMNS = ["slot", "t", "pen_x", "pen_y", "pen_z", "hand_x", "hand_y", "hand_z", "sent", "predicted", "e_mm",
               "sigma_mm", "warmup"]


def load_run(path):
    m = re.match(r"(.+)_([0-9.]+)dB\.csv$", os.path.basename(path))
    if not m:
        raise ValueError(f"{path}: run files are named SCHEME_PSNRdB.csv")
    with open(path, "r", encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    if header != RUN_COLUMNS:
        raise ValueError(f"{path}:1: expected the columns {','.join(RUN_COLUMNS)}, got {','.join(header)}")
    d = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if d.shape[0] < 3 or not np.all(np.isfinite(d)):
        raise ValueError(f"{path}: needs at least 3 finite rows")
    col = {k: d[:, i] for i, k in enumerate(RUN_COLUMNS)}
    after = col["warmup"] < 0.5
    return {"scheme": m.group(1), "psnr": float(m.group(2)), "pen": d[:, 2:4], "hand": d[:, 5:7],
            "sent": col["sent"] > 0.5, "sigma": float(col["sigma_mm"][0]), "t": col["t"],
            "dc": float(np.mean(col["sent"])), "se": float(np.mean(col["e_mm"][after])) if after.any() else float("nan")}


def per_second_extent(r):
    """Median over 1 s windows (half overlapping) of the larger side of the pen's x-y box."""
    n = len(r["t"])
    w = max(2, int(round(1.0 / max(1e-9, r["t"][1] - r["t"][0]))))
    sides = [float(np.ptp(r["pen"][i:i + w], axis=0).max()) for i in range(0, n - w + 1, max(1, w // 2))]
    return float(np.median(sides)) if sides else float(np.ptp(r["pen"], axis=0).max())


def plot_runs(paths, out, dpi):
    runs = [load_run(p) for p in paths]
    psnrs = sorted(set(r["psnr"] for r in runs))
    # One row per PSNR, its runs in the order given (a row may show other schemes than the next).
    column = {}
    for r in runs:
        column[id(r)] = sum(1 for q in runs if q["psnr"] == r["psnr"] and id(q) in column)
    columns = max(column.values()) + 1
    lo, hi = np.min([r["pen"].min(axis=0) for r in runs], axis=0), np.max([r["pen"].max(axis=0) for r in runs], axis=0)
    # One scale per row (PSNR), large enough for the noise circle: at low PSNR it dwarfs the letters.
    mid, half_pen = 0.5 * (lo + hi), 0.5 * float((hi - lo).max()) * 1.35 + 5
    half_of = {p: max(half_pen, 1.15 * max(r["sigma"] for r in runs if r["psnr"] == p)) for p in psnrs}
    fig, axes = plt.subplots(len(psnrs), columns, figsize=(4.8 * columns, 4.8 * len(psnrs) + 1.3),
                             squeeze=False)
    for ax in axes.flat:
        ax.set_visible(False)
    for r in runs:
        ax = axes[psnrs.index(r["psnr"])][column[id(r)]]
        ax.set_visible(True)
        half = half_of[r["psnr"]]
        ax.plot(r["hand"][:, 0], r["hand"][:, 1], "-", lw=0.9, color="tab:orange", label="hand (Panda TCP)")
        ax.plot(r["pen"][:, 0], r["pen"][:, 1], "-", lw=1.1, color="tab:blue", label="pen (sensed, Panda space)")
        ax.plot(r["pen"][r["sent"], 0], r["pen"][r["sent"], 1], ".", ms=2.5, color="tab:green", alpha=0.6,
                label="sent samples")
        c = plt.Circle((mid[0], mid[1]), r["sigma"], fill=False, ls="--", color="0.3",
                       label=f"channel noise σ = {r['sigma']:.1f} mm")
        ax.add_patch(c)
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_aspect("equal")
        ax.set_title(f"{r['scheme']} at {r['psnr']:g} dB: DC {r['dc']:.2f}, S_e {r['se']:.1f} mm", fontsize=10)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    low = min(runs, key=lambda r: r["psnr"])
    extent, whole = per_second_extent(low), np.ptp(low["pen"], axis=0)
    verdict = ("larger than what the pen writes in a second" if low["sigma"] > extent
               else "smaller than what the pen writes in a second")
    fig.suptitle(f"The pen's and the hand's paths from above, first {low['t'][-1]:.1f} s of one test trajectory", fontsize=12)
    fig.text(0.5, 0.01, f"At {low['psnr']:g} dB the channel noise on every received sample (σ = {low['sigma']:.1f} mm per axis) "
             f"is {verdict}\n({extent:.0f} mm, the median over 1 s windows; the whole path spans {whole[0]:.0f} x "
             f"{whole[1]:.0f} mm): the hand's path cannot be the pen's there.\nThe dashed circle, of radius σ, is centred "
             "on the path; each row has its own scale.", ha="center", va="bottom", fontsize=9)
    fig.tight_layout(rect=(0, 0.07, 1, 0.97))
    tmp = out + ".tmp.png"
    fig.savefig(tmp, dpi=dpi)
    os.replace(tmp, out)
    print(out)
    return 0


def main():
    if "--runs" in sys.argv[1:]:
        ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
        ap.add_argument("--runs", nargs="+", required=True)
        ap.add_argument("--out", required=True)
        ap.add_argument("--dpi", type=int, default=110)
        a = ap.parse_args()
        try:
            return plot_runs(a.runs, a.out, a.dpi)
        except (OSError, ValueError) as e:
            print(f"plot_trajectory: {e}", file=sys.stderr)
            return 1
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
