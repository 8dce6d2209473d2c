#!/usr/bin/python3
"""Plot training curves from a CSV file: the first column is the x axis (e.g. step or episode), every
other column is one curve, named by the header. Empty cells and nan are gaps.

    /usr/bin/python3 scripts/plot_training.py out/sfr.loss.csv --out out/sfr.loss.png [--logy] [--title T]
    /usr/bin/python3 scripts/plot_training.py run.csv --columns reward,huber --out run.png

Columns whose names share a prefix before '_' do not share axes automatically; pass --separate to draw
each curve in its own panel (useful when the scales differ, e.g. reward and loss).
"""
import argparse
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        sys.exit(f"plot_training: {path}: empty file")
    header, body = rows[0], rows[1:]
    cols = {name: [] for name in header}
    for line_no, row in enumerate(body, start=2):
        if len(row) != len(header):
            sys.exit(f"plot_training: {path}:{line_no}: {len(row)} cells, the header has {len(header)}")
        for name, cell in zip(header, row):
            try:
                cols[name].append(float(cell) if cell.strip() else math.nan)
            except ValueError:
                sys.exit(f"plot_training: {path}:{line_no}: column {name}: not a number: {cell!r}")
    return header, cols


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("--out", help="PNG file (default: the CSV name with .png)")
    ap.add_argument("--columns", help="comma-separated curves to draw (default: all but the first)")
    ap.add_argument("--title", default="")
    ap.add_argument("--logy", action="store_true", help="log y axis (curves with values <= 0 stay linear)")
    ap.add_argument("--separate", action="store_true", help="one panel per curve")
    ap.add_argument("--smooth", type=int, default=0, help="moving-average window in rows (0: none)")
    args = ap.parse_args()

    header, cols = read_csv(args.csv)
    xname = header[0]
    names = args.columns.split(",") if args.columns else header[1:]
    for n in names:
        if n not in cols:
            sys.exit(f"plot_training: {args.csv}: no column {n!r} (have {', '.join(header)})")
    out = args.out or (args.csv[:-4] if args.csv.endswith(".csv") else args.csv) + ".png"

    def smooth(v):
        if args.smooth <= 1:
            return v
        res, acc, win = [], [], args.smooth
        for x in v:
            acc.append(x)
            if len(acc) > win:
                acc.pop(0)
            good = [a for a in acc if not math.isnan(a)]
            res.append(sum(good) / len(good) if good else math.nan)
        return res

    panels = len(names) if args.separate else 1
    fig, axes = plt.subplots(panels, 1, figsize=(7, 2.6 * panels + 1.2), squeeze=False, sharex=True)
    for k, n in enumerate(names):
        ax = axes[k if args.separate else 0][0]
        y = smooth(cols[n])
        ax.plot(cols[xname], y, label=n, linewidth=1.2)
        positive = all(v > 0 for v in y if not math.isnan(v))
        if args.logy and positive:
            ax.set_yscale("log")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1][0].set_xlabel(xname)
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
