#!/usr/bin/python3
"""The paper's figures (docs/spec.md §8) from an isc3 results CSV, and a Markdown report embedding them.

  /usr/bin/python3 scripts/plot_results.py --results results.csv --out DIR \
      [--models assets/models] [--traces DIR] [--tuning results.tuning.csv] [--bound bound.csv]

--bound takes the CSV of scripts/receiver_bound.py (the receiver references of docs/rl.md); with it the
report has the frontier figure (frontier.png): per PSNR, the tuned baselines' curves, the learned schemes'
seeds, the rate knob's runs over their target duty cycles, and the Kalman receivers without the robot.

Called by `isc3 report`. Needs numpy and matplotlib (Debian's /usr/bin/python3). Figures that need
inputs that do not exist (training curves, traces, runs with other T and delta_l) are listed in the
report as missing, with what would produce them; nothing is invented.
"""
import argparse
import csv
import math
import os
import re
import sys
from collections import OrderedDict, defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from seed_stats import mean_ci  # noqa: E402

PAPER = ["case1", "case2:s=2", "case2:s=3", "case2:s=4", "case3", "case4", "case5", "case6", "case7", "hr-madrl"]
LEARNED_PROPOSED = ["hr-madrl", "hr-madrl_ff", "case6", "case7", "case5", "case4", "case3"]


def save(fig, path):
    """PNG written whole or not at all (temp file, then rename)."""
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def read_results(path):
    rows = []
    with open(path, newline="") as f:
        for i, r in enumerate(csv.DictReader(f), start=2):
            try:
                rows.append({"scheme": r["scheme"], "psnr": float(r["psnr_db"]), "dc": float(r["dc"]),
                             "se": float(r["se_mm"]), "p95": float(r["p95_mm"]), "max": float(r["max_mm"]),
                             "dcw": float(r.get("dc_after_warmup", "nan") or "nan"),
                             "ret": float(r.get("return_update", "nan") or "nan")})
            except (KeyError, ValueError) as e:
                sys.exit(f"{path}:{i}: bad row ({e})")
    if not rows:
        sys.exit(f"{path}: no rows")
    return rows


SEEDED = re.compile(r"^(.+)/seed(\d+)$")


def group(rows):
    """Rows by scheme and PSNR. A scheme labelled <name>/seed<S> (a training run of `isc3 sweep`'s training
    grid) is grouped under <name> with one entry per training seed, the mean of that seed's episodes: the
    tables' intervals are then over training seeds, the unit of replication of a learned scheme."""
    g = OrderedDict()
    per_seed = OrderedDict()
    for r in rows:
        m = SEEDED.match(r["scheme"])
        if m:
            per_seed.setdefault(m.group(1), OrderedDict()).setdefault(int(m.group(2)), defaultdict(list))[r["psnr"]].append(r)
            g.setdefault(m.group(1), defaultdict(list))
        else:
            g.setdefault(r["scheme"], defaultdict(list))[r["psnr"]].append(r)
    for name, seeds in per_seed.items():
        for seed, per in seeds.items():
            for p, rs in per.items():
                mean = {k: float(np.mean([x[k] for x in rs])) for k in ("dc", "se", "p95", "max", "dcw", "ret")}
                g[name][p].append(dict(mean, scheme=name, psnr=p, seed=seed, episodes=len(rs)))
    return g


def seeds_of(per):
    """The training seeds of a grouped scheme (empty for a scheme without seeds)."""
    return sorted({r["seed"] for rs in per.values() for r in rs if "seed" in r})


def style(name, i):
    markers = "osD^v<>pPX*h"
    return dict(marker=markers[i % len(markers)], linestyle="-" if name in PAPER else "--", markersize=5)


def plot_vs_psnr(g, key, ylabel, path, title, logy=False, only=None):
    fig, ax = plt.subplots(figsize=(8, 5.2))
    for i, (name, per) in enumerate(g.items()):
        if only and name not in only:
            continue
        ps = sorted(per)
        m = [mean_ci([r[key] for r in per[p]]) for p in ps]
        seeds = seeds_of(per)
        label = f"{name} ({len(seeds)} seeds)" if seeds else name
        line = ax.errorbar(ps, [a for a, _ in m], yerr=[b for _, b in m], label=label, capsize=2, **style(name, i))
        if seeds:  # each training seed's point beside the mean over seeds
            xs = [p for p in ps for _ in per[p]]
            ax.plot(xs, [r[key] for p in ps for r in per[p]], style(name, i)["marker"], color=line[0].get_color(),
                    alpha=0.35, markersize=3, linestyle="none")
    ax.set_xlabel("PSNR (dB)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if logy:
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)


def dc_panels(psnrs, width, height):
    """One panel per PSNR, three per row; the panels past the last PSNR are switched off."""
    cols = min(len(psnrs), 3)
    rowsn = int(math.ceil(len(psnrs) / cols))
    fig, axes = plt.subplots(rowsn, cols, figsize=(width * cols, height * rowsn), squeeze=False)
    for k in range(len(psnrs), rowsn * cols):
        axes[k // cols][k % cols].axis("off")
    return fig, axes, [axes[k // cols][k % cols] for k in range(len(psnrs))]


def tuned_points(pts, p):
    """A tuning sweep's (DC, S_e) points at PSNR p, by DC."""
    return sorted((float(t["dc"]), float(t["se_mm"])) for t in pts if t["psnr_db"] != "all" and float(t["psnr_db"]) == p)


def format_dc_panel(ax, p, xmin):
    ax.set_title(f"{p:g} dB")
    ax.set_xlabel("duty cycle")
    ax.set_ylabel("S_e (mm)")
    ax.set_yscale("log")
    ax.set_xlim(xmin, 1.05)
    ax.grid(True, which="both", alpha=0.3)


def plot_error_vs_dc(g, tuning, path):
    psnrs = sorted({p for per in g.values() for p in per})
    fig, axes, panels = dc_panels(psnrs, 5.2, 4.3)
    for ax, p in zip(panels, psnrs):
        for i, (name, per) in enumerate(g.items()):
            if p not in per:
                continue
            dc = mean_ci([r["dc"] for r in per[p]])[0]
            se = mean_ci([r["se"] for r in per[p]])[0]
            st = style(name, i)
            pt = ax.plot([dc], [se], st["marker"], label=name, markersize=6)
            if seeds_of(per):  # each training seed's operating point
                ax.plot([r["dc"] for r in per[p]], [r["se"] for r in per[p]], st["marker"], color=pt[0].get_color(),
                        alpha=0.35, markersize=3)
            ax.annotate(name, (dc, se), fontsize=6, xytext=(3, 3), textcoords="offset points")
        for base, pts in tuning.items():
            sel = tuned_points(pts, p)
            if sel:
                ax.plot([a for a, _ in sel], [b for _, b in sel], "-", lw=1, alpha=0.7, label=f"{base} (tuned)")
        format_dc_panel(ax, p, -0.03)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=6, fontsize=7)
    fig.suptitle("Control error versus duty cycle (every scheme; lower left is better)")
    fig.tight_layout(rect=(0, 0.08, 1, 0.96))
    save(fig, path)
    plt.close(fig)


# A rate-knob run: rate_dc<D>/<scheme> or rate_<family>_dc<D>/<scheme> (e.g. rate_greedy_dc30/hr-madrl).
RATE_VARIANT = re.compile(r"^rate_(?:(.+?)_)?dc(\d+)/(.+)$")
FRONTIER_POINTS = ["case1", "case1:gain=15", "case1:sched=1", "kalman", "kalman:sched=1", "kalman_ff", "case3"]
# The shipped rate points (docs/shipped.md), drawn as stars joined over their DC, and the paper's configuration.
SHIPPED = ["hr-madrl-dc15", "hr-madrl-dc30", "hr-madrl-dc50"]
# The classical designs (docs/classic.md), each family joined over its DC: one-way, and with the feedback link.
CLASSIC = {"classic-dc": ("classic-dc15/30/50/100 (best fixed design, one-way)", "navy", "s"),
           "classic-fb-dc": ("classic-fb-dc15/30/50 (with the feedback link)", "seagreen", "D")}


def read_bound(path):
    """scripts/receiver_bound.py's rows by PSNR: {psnr: {"every": [(dc, err)], "trigger": [...], "smoother": [...]}}"""
    out = defaultdict(lambda: defaultdict(list))
    with open(path, newline="") as f:
        for i, r in enumerate(csv.DictReader(f), start=2):
            try:
                p, dc, err, name = float(r["psnr_db"]), float(r["dc"]), float(r["err_mm"]), r["receiver"]
            except (KeyError, ValueError) as e:
                sys.exit(f"{path}:{i}: bad row ({e})")
            kind = "smoother" if "smoother" in name else "trigger" if name.startswith("trigger") else "every"
            out[p][kind].append((dc, err))
    if not out:
        sys.exit(f"{path}: no rows")
    return out


def rate_curves(g, p):
    """The rate knob's runs at PSNR p joined over the target D: {label: [(D, dc mean, se mean)]} sorted by D,
    one curve per variant family and scheme ("hr-madrl", "hr-madrl (greedy)"), means over training seeds."""
    curves = defaultdict(list)
    for name, per in g.items():
        m = RATE_VARIANT.match(name)
        if not m or p not in per or not seeds_of(per):
            continue
        label = m.group(3) + (f" ({m.group(1)})" if m.group(1) else "")
        curves[label].append((int(m.group(2)), float(np.mean([r["dc"] for r in per[p]])),
                              float(np.mean([r["se"] for r in per[p]]))))
    return {label: sorted(pts) for label, pts in curves.items()}


def plot_frontier(g, tuning, bound, path):
    """Per PSNR: error versus DC of the tuned baselines (lines), a few fixed points, every learned scheme's
    training seeds (small) and seed mean (large), the rate knob's runs joined over D (rate_curves),
    and the receiver references of scripts/receiver_bound.py (estimation error only, without the robot:
    the best constant-velocity Kalman filter on every S-th sample or on an event trigger, a reference
    for a receiver of that kind, not a bound on every scheme)."""
    psnrs = sorted({p for per in g.values() for p in per})
    fig, axes, panels = dc_panels(psnrs, 5.4, 4.4)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, p in zip(panels, psnrs):
        ci = 0
        for base, pts in tuning.items():
            sel = tuned_points(pts, p)
            if sel:
                ax.plot([a for a, _ in sel], [b for _, b in sel], "-", lw=1.2, color="0.45", marker=".", label=f"{base} (tuned)")
        for i, name in enumerate(n for n in FRONTIER_POINTS if n in g and p in g[n]):
            dc = mean_ci([r["dc"] for r in g[name][p]])[0]
            se = mean_ci([r["se"] for r in g[name][p]])[0]
            ax.plot([dc], [se], "osD^v<>"[i % 7], color="0.2", markerfacecolor="none", markersize=7, label=name)
        ship = [(mean_ci([r["dc"] for r in g[n][p]])[0], mean_ci([r["se"] for r in g[n][p]])[0], n)
                for n in SHIPPED if n in g and p in g[n]]
        if ship:
            ship.sort()
            ax.plot([d for d, _, _ in ship], [e for _, e, _ in ship], "*-", color="crimson", markersize=13, lw=1.4,
                    label="shipped rate points (hr-madrl-dc15/30/50)", zorder=5)
            for d, e, n in ship:
                ax.annotate(n.replace("hr-madrl-", ""), (d, e), fontsize=7, color="crimson", xytext=(4, -9),
                            textcoords="offset points")
        for prefix, (label, color, marker) in CLASSIC.items():
            pts = sorted((mean_ci([r["dc"] for r in g[n][p]])[0], mean_ci([r["se"] for r in g[n][p]])[0])
                         for n in g if n.startswith(prefix) and n[len(prefix):].isdigit() and p in g[n])
            if pts:
                ax.plot([d for d, _ in pts], [e for _, e in pts], "-", marker=marker, color=color, markersize=5, lw=1.2,
                        label=label, zorder=4)
        if "hr-madrl" in g and p in g["hr-madrl"] and not seeds_of(g["hr-madrl"]):
            ax.plot([mean_ci([r["dc"] for r in g["hr-madrl"][p]])[0]], [mean_ci([r["se"] for r in g["hr-madrl"][p]])[0]],
                    "*", color="crimson", markerfacecolor="none", markersize=12, label="hr-madrl (the paper's configuration)")
        for name, per in g.items():
            if p not in per or not seeds_of(per):
                continue
            color = colors[ci % len(colors)]
            ci += 1
            dcs, ses = [r["dc"] for r in per[p]], [r["se"] for r in per[p]]
            ax.plot(dcs, ses, "o", color=color, alpha=0.4, markersize=3.5)
            ax.plot([np.mean(dcs)], [np.mean(ses)], "o", color=color, markersize=7, label=f"{name} ({len(dcs)} seeds)")
        for k, (label, pts) in enumerate(sorted(rate_curves(g, p).items())):
            if len(pts) > 1:
                # dash-dot in dark colours of their own, apart from the variants' dots (the colour cycle)
                ax.plot([d for _, d, _ in pts], [s for _, _, s in pts], "-.", color=("crimson", "darkorange", "darkviolet")[k % 3],
                        lw=1.6, alpha=0.9, label=f"{label} over target DC")
        if bound and p in bound:
            for kind, st, label in (("every", "k--", "Kalman receiver, every S-th (no robot)"),
                                    ("trigger", "k:", "Kalman receiver, event trigger (no robot)"),
                                    ("smoother", "kx", "smoother, every S-th (not causal, no robot)")):
                pts = sorted(bound[p][kind])
                if pts:
                    ax.plot([a for a, _ in pts], [b for _, b in pts], st, lw=1, label=label)
        format_dc_panel(ax, p, 0)
    seen = OrderedDict()
    for ax in axes.flat:
        for h, l in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(l, h)
    free_panel = len(psnrs) < axes.size
    if free_panel:  # the legend in the free panel
        axes.flat[-1].legend(list(seen.values()), list(seen.keys()), loc="center", fontsize=7)
    else:
        fig.legend(list(seen.values()), list(seen.keys()), loc="lower center", ncol=4, fontsize=7)
    fig.suptitle("The frontier: control error versus duty cycle (lower left is better; black: receivers without the robot)")
    fig.tight_layout(rect=(0, 0 if free_panel else 0.1, 1, 0.96))
    save(fig, path)
    plt.close(fig)


def find_curve(models, name):
    for c in (f"{name}.curve.csv", f"{name}_curve.csv", f"{name}/curve.csv", f"rl/{name}/curve.csv"):
        p = os.path.join(models, c)
        if os.path.isfile(p):
            return p
    return None


def plot_training(models, path):
    found = OrderedDict()
    for name in ("hr-madrl", "case6", "case7"):
        p = find_curve(models, name)
        if p:
            with open(p, newline="") as f:
                found[name] = list(csv.DictReader(f))
    if not found:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for name, rows in found.items():
        ep = np.array([float(r["episode"]) for r in rows])
        huber_key = "mean_v_mm2" if "mean_v_mm2" in rows[0] else "mean_v"
        for ax, key, label in ((axes[0], "return_r", "episode return of T (sum r_i)"), (axes[1], huber_key, "mean Huber loss v_i (mm^2)")):
            if key not in rows[0]:
                continue
            y = np.array([float(r[key]) for r in rows])
            w = max(1, len(y) // 20)
            smooth = np.convolve(y, np.ones(w) / w, mode="valid")
            ax.plot(ep, y, alpha=0.25)
            ax.plot(ep[w - 1:], smooth, label=name)
            ax.set_xlabel("episode")
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
    axes[0].legend()
    axes[1].legend()
    fig.suptitle("Training curves (moving average over 5 % of the episodes)")
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return list(found)


def read_trace(p):
    with open(p, newline="") as f:
        rows = list(csv.DictReader(f))
    a = lambda k: np.array([float(r[k]) for r in rows])  # noqa: E731
    return {k: a(k) for k in rows[0].keys()}


def plot_paths(traces, path, psnr):
    if not traces or not os.path.isdir(traces):
        return None
    files = {}
    for fn in sorted(os.listdir(traces)):
        m = re.match(r"(.+)_([0-9.]+)dB\.csv$", fn)
        if m and abs(float(m.group(2)) - psnr) < 1e-9:
            files[m.group(1)] = os.path.join(traces, fn)
    if not files:
        return None
    shown = ["case1"] if "case1" in files else []
    # the shipped rate point and Case 1 with the schedule first (trace names: isc3 eval's safe file names)
    for cand in ["hr-madrl-dc15", "case1_sched_1"] + LEARNED_PROPOSED + ["kalman", "scpc", "semccc", "deadband_pred", "noise_free"]:
        if cand in files and cand not in shown:
            shown.append(cand)
        if len(shown) == 3:
            break
    if not shown:
        shown = list(files)[:3]
    fig, axes = plt.subplots(1, len(shown) + 1, figsize=(4.6 * (len(shown) + 1), 4.4))
    for ax, name in zip(axes, shown):
        t = read_trace(files[name])
        ax.plot(t["xhat_x"], t["xhat_y"], "k-", lw=1.2, label="pen (sensed target)")
        ax.plot(t["xbar_x"], t["xbar_y"], "-", lw=0.9, color="tab:red", alpha=0.8, label="Panda hand")
        sent = t["a"] > 0.5
        ax.plot(t["xhat_x"][sent], t["xhat_y"][sent], ".", ms=2, color="tab:blue", alpha=0.5, label="sent")
        ax.set_title(f"{name} at {psnr:g} dB (DC {sent.mean():.2f})")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=7)
    ax = axes[-1]
    for name in shown:
        t = read_trace(files[name])
        ax.plot(t["slot"] / 120.0, t["e_mm"], lw=0.8, label=name)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("error |x_bar - x_hat_b| (mm)")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return shown


def plot_compare(g, path):
    names = [n for n in ("hr-madrl", "scpc", "semccc", "case1") if n in g]
    if not any(n in g for n in ("scpc", "semccc")):
        return None
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for i, name in enumerate(names):
        per = g[name]
        ps = sorted(per)
        for ax, key in ((axes[0], "se"), (axes[1], "dc")):
            m = [mean_ci([r[key] for r in per[p]]) for p in ps]
            ax.errorbar(ps, [a for a, _ in m], yerr=[b for _, b in m], label=name, capsize=2, **style(name, i))
    axes[0].set_ylabel("S_e (mm)")
    axes[0].set_yscale("log")
    axes[1].set_ylabel("duty cycle")
    for ax in axes:
        ax.set_xlabel("PSNR (dB)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Comparison with SCPC and SemCCC")
    fig.tight_layout()
    save(fig, path)
    plt.close(fig)
    return names


def table(g, key, fmt):
    psnrs = sorted({p for per in g.values() for p in per})
    out = ["| scheme | " + " | ".join(f"{p:g} dB" for p in psnrs) + " |", "|---|" + "---|" * len(psnrs)]
    for name, per in g.items():
        seeds = seeds_of(per)
        if seeds:
            name = f"{name} ({len(seeds)} seeds)"
        cells = []
        for p in psnrs:
            if p in per:
                m, c = mean_ci([r[key] for r in per[p]])
                cells.append(fmt.format(m, c) if not seeds or "±" in fmt else fmt.format(m) + " ± " + fmt.format(c))
            else:
                cells.append("")
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def return_table(g):
    """The update agents' return (the hybrid reward they are trained on, summed over the episode) against
    the best fixed schedule every_s_sfr:s=k at each PSNR, as the fraction best / scheme (1 = as good as
    the best fixed schedule; returns are negative). None without return_update or without the schedules."""
    fixed = {n: per for n, per in g.items() if re.match(r"^every_s_sfr:s=\d+$", n)}
    if not fixed:
        return None
    psnrs = sorted({p for per in fixed.values() for p in per})
    best = {}
    for p in psnrs:
        vals = [(float(np.mean([r["ret"] for r in per[p]])), n) for n, per in fixed.items() if p in per]
        if not vals or any(math.isnan(v) for v, _ in vals):
            return None
        best[p] = max(vals)
    out = ["| scheme | " + " | ".join(f"{p:g} dB" for p in psnrs) + " |", "|---|" + "---|" * len(psnrs),
           "| best fixed schedule: s, return (k mm²) | " + " | ".join(
               f"s = {best[p][1].split('=')[1]}, {best[p][0] / 1000:.0f}" for p in psnrs) + " |"]
    for name, per in g.items():
        if name in fixed or not seeds_of(per) and name not in ("case1", "case4", "hr-madrl_ff"):
            continue
        cells = []
        for p in psnrs:
            if p not in per:
                cells.append("")
                continue
            if seeds_of(per):  # one ratio per training seed (its mean return), then over seeds
                m, c = mean_ci([best[p][0] / r["ret"] for r in per[p] if r["ret"] < 0])
                cells.append(f"{m:.2f} ± {c:.2f}")
            else:
                cells.append(f"{best[p][0] / np.mean([r['ret'] for r in per[p]]):.2f}")
        seeds = seeds_of(per)
        out.append(f"| {name}{f' ({len(seeds)} seeds)' if seeds else ''} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--models", default="assets/models")
    ap.add_argument("--traces", default="")
    ap.add_argument("--tuning", default="")
    ap.add_argument("--trace-psnr", type=float, default=20.0)
    ap.add_argument("--bound", default="", help="CSV of scripts/receiver_bound.py: the frontier figure with the bound")
    a = ap.parse_args()
    # Paths inside the working directory read (and print in report.md) relative to it, so that a report
    # names no absolute path of this machine.
    for k in ("results", "out", "models", "traces", "tuning", "bound"):
        v = getattr(a, k)
        if v and os.path.abspath(v).startswith(os.getcwd() + os.sep):
            setattr(a, k, os.path.relpath(v))
    os.makedirs(a.out, exist_ok=True)
    rows = read_results(a.results)
    g = group(rows)
    tuning = defaultdict(list)
    if a.tuning:
        with open(a.tuning, newline="") as f:
            for r in csv.DictReader(f):
                # the tuned scheme without the swept parameter ("every_s_sfr:sched=1,s=4" -> "every_s_sfr:sched=1")
                base = re.sub(r"[:,]" + re.escape(r["param"]) + r"=[^,]*", "", r["scheme"])
                tuning[base].append(r)

    md = ["# isc3 evaluation report", "",
          f"Results: `{a.results}` ({len(rows)} episodes, {len(g)} schemes, PSNR "
          f"{min(r['psnr'] for r in rows):g}-{max(r['psnr'] for r in rows):g} dB). Means with 95 % confidence "
          "intervals (Student t over seeds x trajectories; for a learned scheme trained with several seeds, "
          "\"(n seeds)\", over its training seeds: each seed's mean over the episodes is one sample, and the "
          "figures draw each seed's point). S_e is the mean of |x_hat_b - x_bar| after the warm-up, "
          "DC includes the warm-up slots (docs/spec.md §4).", ""]
    plot_vs_psnr(g, "se", "S_e (mm)", os.path.join(a.out, "error_vs_psnr.png"), "Control error versus PSNR", logy=True)
    plot_vs_psnr(g, "dc", "duty cycle", os.path.join(a.out, "dc_vs_psnr.png"), "Duty cycle versus PSNR")
    plot_error_vs_dc(g, tuning, os.path.join(a.out, "error_vs_dc.png"))
    md += ["## Control error versus PSNR", "", "![error vs PSNR](error_vs_psnr.png)", "",
           table(g, "se", "{:.2f} ± {:.2f}"), "",
           "## Duty cycle versus PSNR", "", "![DC vs PSNR](dc_vs_psnr.png)", "", table(g, "dc", "{:.3f}"), "",
           "## Error versus duty cycle", "", "![error vs DC](error_vs_dc.png)", ""]
    if tuning:
        md += ["Lines: tuning sweeps of " + ", ".join(tuning) + f" (`{a.tuning}`).", ""]
    if a.bound or tuning:
        plot_frontier(g, tuning, read_bound(a.bound) if a.bound else None, os.path.join(a.out, "frontier.png"))
        md += ["## The frontier", "",
               "Per PSNR: the tuned baselines (grey lines: " + ", ".join(tuning) + "), fixed points (open markers), "
               "the shipped rate points hr-madrl-dc15/30/50 (red stars, joined over their DC) and the paper's "
               "configuration hr-madrl (open red star), the classical designs of docs/classic.md (navy: one-way; "
               "green: with the feedback link), each learned scheme's training seeds (small) and their "
               "mean (large), the rate knob's runs joined over their target duty cycle"
               + (f", and the receiver references of docs/rl.md from `{a.bound}` (black: the estimation error of "
                  "the best constant-velocity Kalman filter on every S-th sample or on an event trigger, without the "
                  "robot; a reference for receivers of that kind, not a bound on every scheme)" if a.bound else "")
               + ".", "", "![frontier](frontier.png)", ""]
    rt = return_table(g)
    if rt:
        md += ["## The update agents' return against the best fixed schedule", "",
               "The hybrid reward r_i summed over an episode (what the update agents are trained to maximise), "
               "for the best of the fixed schedules every_s_sfr:s=1..8 (every s-th sample, the SFR at the receiver, "
               "fixed gain) at each PSNR, and for each scheme the ratio best / scheme (returns are negative: "
               "1.00 is as good as the best fixed schedule, 0.50 twice its cost); over training seeds where "
               "there are several. The fixed schedules keep Case 1's gain, so for a scheme with a learned gain "
               "the ratio mixes both agents.", "", rt, ""]

    md += ["## Training curves (Cases 6, 7 and the proposed method)", ""]
    tr = plot_training(a.models, os.path.join(a.out, "training_curves.png"))
    if tr:
        md += [f"From the trainers' curve files in `{a.models}` ({', '.join(tr)}).", "", "![training](training_curves.png)", ""]
    else:
        md += [f"Missing: no curve files (`<case>.curve.csv` or `<case>/curve.csv`) in `{a.models}`; "
               "`isc3 train hr-madrl|case6|case7` writes them.", ""]

    md += [f"## The hand's path against the pen's at {a.trace_psnr:g} dB", ""]
    shown = plot_paths(a.traces, os.path.join(a.out, "path_20db.png"), a.trace_psnr)
    if shown:
        md += [f"Schemes: {', '.join(shown)} (seed 0, first trajectory; traces from `{a.traces}`).", "",
               "![paths](path_20db.png)", ""]
    else:
        md += [f"Missing: no traces at {a.trace_psnr:g} dB; run `isc3 eval ... --traces DIR` with {a.trace_psnr:g} in --psnr.", ""]

    md += ["## Effect of T and delta_l", ""]
    tl = [n for n in g if re.search(r"(^|[:,])(T|delta_l)=", n)]
    if tl:
        plot_vs_psnr(g, "se", "S_e (mm)", os.path.join(a.out, "effect_T_delta.png"), "Effect of T and delta_l", True, tl)
        plot_vs_psnr(g, "dc", "duty cycle", os.path.join(a.out, "effect_T_delta_dc.png"), "Effect of T and delta_l on DC",
                     False, tl)
        md += ["![T and delta_l](effect_T_delta.png)", "", "![T and delta_l, DC](effect_T_delta_dc.png)", ""]
        md += ["S_e (mm):", "", table({n: g[n] for n in tl}, "se", "{:.2f} ± {:.2f}"), "", "DC:", "",
               table({n: g[n] for n in tl}, "dc", "{:.3f}"), ""]
    else:
        md += ["Missing: this needs policies trained with other T and delta_l (the HR-MADRL issue); "
               "none are in the results.", ""]

    md += ["## Comparison with SCPC and SemCCC", ""]
    cmp = plot_compare(g, os.path.join(a.out, "compare_scpc_semccc.png"))
    if cmp:
        md += [f"Schemes: {', '.join(cmp)}.", "", "![SCPC and SemCCC](compare_scpc_semccc.png)", ""]
    else:
        md += ["Missing: neither scpc nor semccc is in the results.", ""]

    with open(os.path.join(a.out, "report.md.tmp"), "w") as f:
        f.write("\n".join(md) + "\n")
    os.replace(os.path.join(a.out, "report.md.tmp"), os.path.join(a.out, "report.md"))


if __name__ == "__main__":
    main()
