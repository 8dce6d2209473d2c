#!/usr/bin/env python3
"""Per-seed and frontier figures of a sweep's evaluation (docs/rl.md reports them).

Reads a sweep's results CSV (one row per episode; trained runs are named GROUP/seedS) and its tuning CSV
(the every-s-th schedules' error-versus-DC curve), and prints, per trained group and PSNR:
  - DC and S_e as mean +- Student-t 95 % interval over the training seeds, and the seeds' range;
  - how many (seed, PSNR) cells have a DC within 0.1 of the group's target (--target GROUP=D);
  - each seed's S_e against the every-s-th curve at the seed's DC (linear between the curve's points),
    in per cent (positive: above the curve);
and, per PSNR, the frontier check against the proposed curve, the groups' mean points (the --curve
groups, sorted by DC): each fixed scheme (an every-s-th point of the tuning CSV, or a scheme of the
results) that has both a lower DC and a lower S_e than one of the points, and each that lies below the
lines joining the points (its DC within their range and its S_e below the line there, or both below the
lowest-DC point).

  python3 scripts/frontier_table.py --results out/results/X/results.csv --tuning out/results/X/results.tuning.csv \
      [--target G=0.5 ...] [--curve G1,G2,...] [--tune-scheme every_s_sfr]
Plain Python 3 (no numpy).
"""
import argparse
import csv
import re
import sys
from collections import defaultdict

from seed_stats import mean_ci

def interp(curve, dc):
    """S_e of a polyline [(dc, se)] sorted by dc, at dc; None outside its range."""
    for (d0, s0), (d1, s1) in zip(curve, curve[1:]):
        if d0 <= dc <= d1:
            return s0 if d1 == d0 else s0 + (s1 - s0) * (dc - d0) / (d1 - d0)
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--results", required=True)
    ap.add_argument("--tuning", required=True)
    ap.add_argument("--target", action="append", default=[], help="GROUP=D: the group's target DC")
    ap.add_argument("--curve", default="", help="comma-separated groups whose means form the proposed curve")
    ap.add_argument("--tune-scheme", default="every_s_sfr")
    a = ap.parse_args()
    targets = {}
    for t in a.target:
        g, _, d = t.partition("=")
        try:
            targets[g] = float(d)
        except ValueError:
            sys.exit(f"--target {t}: expected GROUP=D with D a number")

    # per (group, seed, psnr): episode DC and S_e; fixed schemes per (scheme, psnr)
    runs = defaultdict(lambda: ([], []))
    fixed = defaultdict(lambda: ([], []))
    with open(a.results, newline="") as f:
        for row in csv.DictReader(f):
            if row.get("fault", "0") not in ("", "0"):  # 0: no fault
                continue
            p = float(row["psnr_db"])
            m = re.fullmatch(r"(.+)/seed(\d+)", row["scheme"])
            bucket = runs[(m.group(1), int(m.group(2)), p)] if m else fixed[(row["scheme"], p)]
            bucket[0].append(float(row["dc"]))
            bucket[1].append(float(row["se_mm"]))
    if not runs:
        sys.exit(f"{a.results}: no trained runs (schemes named GROUP/seedS)")
    tune = defaultdict(list)
    with open(a.tuning, newline="") as f:
        for row in csv.DictReader(f):
            if row["scheme"].split(":")[0] == a.tune_scheme and row["psnr_db"] not in ("", "all"):
                tune[float(row["psnr_db"])].append((float(row["dc"]), float(row["se_mm"]), row["value"]))
    for p in tune:
        tune[p].sort()

    groups = sorted({g for g, _, _ in runs})
    psnrs = sorted({p for _, _, p in runs})
    means = {}
    for g in groups:
        print(f"\n{g}" + (f" (target DC {targets[g]})" if g in targets else ""))
        near = total = 0
        for p in psnrs:
            seeds = sorted(s for gg, s, pp in runs if gg == g and pp == p)
            if not seeds:
                continue
            dcs = [sum(runs[(g, s, p)][0]) / len(runs[(g, s, p)][0]) for s in seeds]
            ses = [sum(runs[(g, s, p)][1]) / len(runs[(g, s, p)][1]) for s in seeds]
            dm, dci = mean_ci(dcs)
            sm, sci = mean_ci(ses)
            means[(g, p)] = (dm, sm)
            curve = [(d, s) for d, s, _ in tune.get(p, [])]
            dev = []
            for d, s in zip(dcs, ses):
                c = interp(curve, d)
                dev.append(None if c is None else 100 * (s / c - 1))
            devs = [x for x in dev if x is not None]
            if g in targets:
                near += sum(abs(d - targets[g]) <= 0.1 for d in dcs)
                total += len(dcs)
            dev_txt = (f"{min(devs):+.0f} to {max(devs):+.0f} %" if devs else "off the curve") + (
                f" ({len(dev) - len(devs)} off the curve)" if devs and len(devs) < len(dev) else "")
            print(f"  {p:4.0f} dB  {len(seeds)} seeds  DC {dm:.3f} +- {dci:.3f} ({min(dcs):.2f}-{max(dcs):.2f})"
                  f"  S_e {sm:.1f} +- {sci:.1f} ({min(ses):.1f}-{max(ses):.1f}) mm"
                  f" [+-{100 * sci / sm:.1f} %]  against {a.tune_scheme}: {dev_txt}")
            print("           per seed DC " + " ".join(f"{d:.3f}" for d in dcs) + "  S_e " + " ".join(f"{s:.1f}" for s in ses))
        if g in targets:
            print(f"  cells within 0.1 of {targets[g]}: {near} of {total}")

    curve_groups = [c for c in a.curve.split(",") if c]
    if not curve_groups:
        return
    print("\nfrontier: fixed schemes below the curve of " + ", ".join(curve_groups))
    for p in psnrs:
        pts = sorted(means[(g, p)] for g in curve_groups if (g, p) in means)
        if not pts:
            continue
        cands = [(d, s, f"{a.tune_scheme}:s={v}") for d, s, v in tune.get(p, [])]
        for (name, pp), (d, s) in fixed.items():
            if pp == p and name.split(":")[0] != a.tune_scheme:  # the schedules come from the tuning CSV
                cands.append((sum(d) / len(d), sum(s) / len(s), name))
        dominating, below = [], []
        for d, s, name in sorted(cands):
            beaten = [(pd, ps) for pd, ps in pts if d < pd and s < ps]
            if beaten:
                dominating.append(f"{name} (DC {d:.3f}, {s:.1f} mm) beats " +
                                  ", ".join(f"{pd:.3f}/{ps:.1f} by {100 * (1 - s / ps):.1f} %" for pd, ps in beaten))
            c = interp(pts, d)
            if c is not None and s < c:
                below.append(f"{name} ({d:.2f}, {s:.1f} mm: {100 * (s / c - 1):+.1f} %)")
            elif d < pts[0][0] and s < pts[0][1]:
                below.append(f"{name} ({d:.2f}, {s:.1f} mm: below the lowest point)")
        curve_txt = " -> ".join(f"{d:.3f}/{s:.1f}" for d, s in pts)
        print(f"  {p:4.0f} dB  curve {curve_txt}")
        print("           lower DC and lower S_e than a point of the curve: " + ("; ".join(dominating) if dominating else "none"))
        print("           below the lines joining the points: " + ("; ".join(below) if below else "none"))


if __name__ == "__main__":
    main()
