#!/usr/bin/env python3
"""The choices and the cards of the shipped models (scripts/ship_models.sh, docs/shipped.md).

  schedule  Case 1's best gain per PSNR on val/ -> a TOML [control] gain schedule
  choose    the gain bound and the median seed of a rate point on val/ -> its policy files and recipe
  card      a shipped model's card from the evaluations on test/ and on the kinds of path no model was trained
            on (fast handwriting; gestures with a slow tremor), and the frontier check

Reads the summary CSVs of `isc3 eval` (<stem>.summary.csv: scheme, psnr_db, episodes, dc, ..., se_mm, se_ci95).
Plain Python: no numpy needed.
"""
import argparse
import csv
import os
import shutil
import sys
import tempfile


def summary_path(results):
    stem = results[:-4] if results.endswith(".csv") else results
    return stem + ".summary.csv"


def read_summary(results):
    """{(scheme, psnr): row} with dc, se_mm, se_ci95, dc_ci95 as floats."""
    out = {}
    path = summary_path(results)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            key = (r["scheme"], float(r["psnr_db"]))
            out[key] = {k: (float(v) if k not in ("scheme",) else v) for k, v in r.items()}
    if not out:
        sys.exit(f"ship_select: {path}: no rows")
    return out


def write_atomic(path, text):
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=d, prefix=os.path.basename(path) + ".tmp.")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.chmod(tmp, 0o644)  # mkstemp makes it private; these are shared files
    os.replace(tmp, path)


def fmt_list(xs):
    return "[" + ", ".join(f"{x:g}" for x in xs) + "]"


def cmd_schedule(a):
    s = read_summary(a.results)
    psnrs = sorted({p for (_, p) in s})
    gains = sorted({float(name.split("gain=")[1]) for (name, _) in s if name.startswith("case1:gain=")})
    tried = [g for g in gains if a.max_gain is None or g <= a.max_gain]
    chosen, lines = [], []
    for p in psnrs:
        best = min(tried, key=lambda g: s[(f"case1:gain={g:g}", p)]["se_mm"])
        chosen.append(best)
        at15 = s.get(("case1:gain=15", p))
        lines.append(f"#   {p:g} dB: K = {best:g} 1/s, S_e {s[(f'case1:gain={best:g}', p)]['se_mm']:.1f} mm"
                     + (f" (K = 15: {at15['se_mm']:.1f} mm)" if at15 else ""))
    cap = ("" if a.max_gain is None else
           f"# Never above K = {a.max_gain:g} 1/s, the paper's gain: a stiffer loop than the paper's rings on paths faster\n"
           "# than the data it was chosen on (docs/shipped.md).\n")
    text = ("# The shipped gain schedule (docs/shipped.md): Case 1's gain with the lowest mean S_e at each PSNR on\n"
            "# val/, from K in " + fmt_list(tried) + " 1/s; linear in PSNR between the points. The fixed-gain\n"
            "# schemes use it with sched=1, and it is the prior of the shipped learned gains.\n" + cap +
            f"# Written by scripts/ship_select.py from {a.command}.\n" + "\n".join(lines) + "\n"
            "[control]\n"
            f"gain_schedule_psnr_db = {fmt_list(psnrs)}\n"
            f"gain_schedule = {fmt_list(chosen)}\n")
    write_atomic(a.out, text)
    print(f"ship_select: {a.out}: gains {fmt_list(chosen)} at {fmt_list(psnrs)} dB")


def score(s, ref, scheme):
    """Mean over the PSNRs of S_e relative to the reference scheme's (lower is better)."""
    rs = [s[(scheme, p)]["se_mm"] / ref[p] for (name, p) in s if name == scheme]
    return sum(rs) / len(rs)


def cmd_choose(a):
    ref_rows = read_summary(a.reference)
    ref = {p: r["se_mm"] for (_, p), r in ref_rows.items()}
    options = [a.base, a.base + ":trust_above=0", a.base + ":trust=0"]
    per = {}
    for seed in a.seeds:
        s = read_summary(os.path.join(a.runs, f"seed{seed}", "val.csv"))
        per[seed] = {o: score(s, ref, o) for o in options}
        per[seed]["dc"] = {p: s[(options[0], p)]["dc"] for (n, p) in s if n == options[0]}
    mean = {o: sum(per[k][o] for k in a.seeds) / len(a.seeds) for o in options}
    option = min(options, key=lambda o: mean[o])
    ranked = sorted(a.seeds, key=lambda k: per[k][option])
    seed = ranked[(len(ranked) - 1) // 2]
    run = os.path.join(a.runs, f"seed{seed}")
    roles = ["gain"] if a.base == "case3" else ["update", "gain"]
    for role in roles:
        shutil.copyfile(os.path.join(run, f"{a.base}_{role}.isc3nn"), os.path.join(a.models, f"{a.name}_{role}.isc3nn.tmp"))
        os.replace(os.path.join(a.models, f"{a.name}_{role}.isc3nn.tmp"), os.path.join(a.models, f"{a.name}_{role}.isc3nn"))
    shutil.copyfile(os.path.join(run, "curve.csv"), os.path.join(a.models, f"{a.name}.curve.csv"))
    params = option.split(":", 1)[1] if ":" in option else ""
    lines = [f"#   seed {k}: {per[k][options[0]]:.3f} free, {per[k][options[1]]:.3f} trust_above=0, {per[k][options[2]]:.3f} trust=0"
             + (" <- shipped (the median)" if k == seed else "") for k in a.seeds]
    text = (f"# The recipe of the shipped scheme {a.name} (docs/shipped.md): the learned scheme it runs, its\n"
            "# run-time parameters and its gain schedule. Chosen on val/ by scripts/ship_select.py: the score of a\n"
            "# run is its mean over 10-50 dB of S_e / S_e(case1:sched=1), 2 seeds x the val/ trajectories. Of the\n"
            "# learned gain free, never above the schedule (trust_above=0) and held to it (trust=0), the option\n"
            f"# with the lowest mean over the {len(a.seeds)} seeds ({mean[options[0]]:.3f} / {mean[options[1]]:.3f} /\n"
            f"# {mean[options[2]]:.3f}), then the median seed under it.\n"
            + "\n".join(lines) + "\n"
            f"base = \"{a.base}\"\nparams = \"{params}\"\nschedule = true\n")
    write_atomic(os.path.join(a.models, f"{a.name}.scheme.toml"), text)
    print(f"ship_select: {a.name}: option {option!r}, seed {seed} of {a.seeds} (scores "
          + ", ".join(f"{k}: {per[k][option]:.3f}" for k in a.seeds) + ")")


def row_text(s, scheme, psnrs):
    cells = []
    for p in psnrs:
        r = s.get((scheme, p))
        cells.append("-" if r is None else f"{r['se_mm']:.1f} ± {r['se_ci95']:.1f} ({r['dc']:.2f})")
    return cells


def fixed_schemes(s):
    return sorted({n for (n, _) in s if n.startswith(("case1", "case2", "kalman", "every_s_sfr", "classic-dc"))})  # one-way designs: the learned points have no feedback


def dominating(s, scheme, p, margin=0.05):
    """Fixed schemes with a DC at or below the point's and an S_e more than margin below it."""
    me = s[(scheme, p)]
    out = []
    for n in fixed_schemes(s):
        r = s.get((n, p))
        if r and r["dc"] <= me["dc"] + 1e-9 and r["se_mm"] < (1 - margin) * me["se_mm"]:
            out.append((n, r))
    return out


def periodic_at(s, p, dc, sched=True):
    """The every-s-th + SFR point with the largest s whose DC is at or above dc (sends at least as often)."""
    best = None
    for n in fixed_schemes(s):
        if not n.startswith("every_s_sfr:") or (("sched=1" in n) != sched):
            continue
        r = s.get((n, p))
        if r and r["dc"] >= dc - 1e-9 and (best is None or r["dc"] < best[1]["dc"]):
            best = (n, r)
    return best


def table(s, name, psnrs):
    head = "| scheme | " + " | ".join(f"{p:g} dB" for p in psnrs) + " |\n|---|" + "---|" * len(psnrs) + "\n"
    rows = [(name, name), ("hr-madrl (the paper's)", "hr-madrl"), ("Case 1", "case1"),
            ("Case 1, schedule", "case1:sched=1"), ("Kalman, schedule", "kalman:sched=1")]
    if name.startswith("hr-madrl-dc"):  # the classical designs at the same target DC (docs/classic.md)
        dc = name[len("hr-madrl-dc"):]
        rows += [(f"classic-dc{dc} (one-way)", f"classic-dc{dc}"), (f"classic-fb-dc{dc} (feedback)", f"classic-fb-dc{dc}")]
    body = ""
    for label, scheme in rows:
        if any((scheme, p) in s for p in psnrs):
            body += f"| {label} | " + " | ".join(row_text(s, scheme, psnrs)) + " |\n"
    if name != "case3":
        cells = []
        for p in psnrs:
            got = periodic_at(s, p, s[(name, p)]["dc"]) if (name, p) in s else None
            cells.append("-" if not got else
                         f"{got[1]['se_mm']:.1f} ± {got[1]['se_ci95']:.1f} ({got[1]['dc']:.2f}, s={got[0].split('s=')[1].split(',')[0]})")
        body += "| every s-th + SFR, schedule, DC at or above | " + " | ".join(cells) + " |\n"
    return head + body


def check_text(s, name, psnrs):
    lines = []
    for p in psnrs:
        d = dominating(s, name, p)
        lines.append(f"- {p:g} dB: " + ("no fixed scheme has a DC at or below it and an S_e more than 5 % below it" if not d else
                     "dominated by " + ", ".join(f"{n} ({r['se_mm']:.1f} mm at DC {r['dc']:.3f})" for n, r in d)))
    return "\n".join(lines)


def seeds_text(a):
    """The spread over the training seeds (docs/results/shipped/<split>_seeds_<name>.csv), when there is one."""
    out = []
    for split, label, _ in path_kinds(a):
        path = os.path.join(os.path.dirname(a.test), f"{split}_seeds_{a.name}.csv")
        if not os.path.exists(path):
            continue
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        if not out:
            out.append("## Over the training seeds (the shipped option, every seed evaluated)\n")
        out.append(f"On {label}: mean ± the 95 % interval over the {rows[0]['training_seeds']} seeds; each seed's DC / S_e (mm).\n")
        out.append("| PSNR | DC | S_e (mm) | seed: DC / S_e |\n|---|---|---|---|")
        for r in rows:
            out.append(f"| {float(r['psnr_db']):g} dB | {float(r['dc_mean']):.3f} ± {float(r['dc_ci95']):.3f} | "
                       f"{float(r['se_mm_mean']):.1f} ± {float(r['se_mm_ci95']):.1f} | {r['per_seed'].replace(' ', ', ')} |")
        out.append("")
    return "\n".join(out)


UNSEEN_TEXT = {
    "unseen": "fast handwriting, text at 200-400 mm/s (nothing is trained on it; it set one rule: the schedule "
              "never steers harder than the paper's gain)",
    "gestures": "gestures with a slow tremor, free 3-D gestures at 100-300 mm/s with a 0.4 mm tremor at 4-6 Hz "
                "(nothing is trained or chosen on it)",
}


def path_kinds(a):
    """(key, label, summary path) of test/ and of each kind of path no model was trained on that was given."""
    kinds = [("test", "test/", a.test), ("unseen", "fast handwriting", a.unseen)]
    if getattr(a, "gestures", None):
        kinds.append(("gestures", "gestures with a slow tremor", a.gestures))
    return kinds


def unseen_text(a, psnrs):
    """The card's sections on the kinds of path no model was trained on."""
    out = []
    for key, label, path in path_kinds(a)[1:]:
        s = read_summary(path)
        out.append(f"## On {label}\n\n{UNSEEN_TEXT[key]}; 10 trajectories x 2 seeds.\n\n"
                   f"{table(s, a.name, psnrs)}\n{check_text(s, a.name, psnrs)}\n")
    return "\n".join(out)


def cmd_card(a):
    test = read_summary(a.test)
    psnrs = sorted({p for (n, p) in test if n == a.name})
    recipe_path = os.path.join(a.models, f"{a.name}.scheme.toml")
    with open(a.header) as f:
        header = f.read().rstrip() + "\n"
    if os.path.exists(recipe_path):
        with open(recipe_path) as f:
            recipe = f.read().rstrip()
        choice = f"""
## The choice on val/ (`assets/models/{a.name}.scheme.toml`)

```toml
{recipe}
```
"""
    else:
        choice = "\nShipped as trained above: nothing about it was chosen on val/.\n"
    text = header + choice + f"""
## On test/ (reported once; 10 trajectories x 2 seeds per PSNR)

S_e in mm ± the 95 % interval over episodes, (DC with the warm-up):

{table(test, a.name, psnrs)}
Against every fixed scheme evaluated (Case 1 and Case 2, the Kalman receiver and every s-th sample with the
SFR, each with the paper's gain and with the schedule):

{check_text(test, a.name, psnrs)}

{unseen_text(a, psnrs)}
{seeds_text(a)}
Evaluations: `{a.command}`; the CSVs are docs/results/shipped/. The CI test
`ShippedModels.MatchTheirStoredChecks` reruns a short evaluation and compares it with
`assets/models/{a.name}.check.csv` (DC within ±0.03, S_e within 10 %).
"""
    write_atomic(os.path.join(a.models, f"{a.name}.md"), text)
    print(f"ship_select: wrote {os.path.join(a.models, a.name + '.md')}")


T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262}


def cmd_seeds(a):
    """Each training seed's mean DC and S_e per PSNR (its own evaluation), and their mean and t interval."""
    runs = sorted(d for d in os.listdir(a.runs) if d.startswith("seed"))
    per = {}
    for d in runs:
        s = read_summary(os.path.join(a.runs, d, f"{a.split}.csv"))
        for (scheme, p), r in s.items():
            per.setdefault(p, []).append((int(d[4:]), r["dc"], r["se_mm"]))
    out = ["scheme,psnr_db,training_seeds,dc_mean,dc_ci95,se_mm_mean,se_mm_ci95,per_seed"]
    for p in sorted(per):
        pts = sorted(per[p])
        n = len(pts)
        def mci(xs):
            m = sum(xs) / n
            if n < 2:
                return m, 0.0
            sd = (sum((x - m) ** 2 for x in xs) / (n - 1)) ** 0.5
            return m, T95.get(n - 1, 2.0) * sd / n ** 0.5
        dm, dc = mci([x[1] for x in pts])
        sm, sc = mci([x[2] for x in pts])
        seeds = " ".join(f"{k}:{dcv:.3f}/{se:.2f}" for k, dcv, se in pts)
        out.append(f"{a.name},{p:g},{n},{dm:.4f},{dc:.4f},{sm:.3f},{sc:.3f},{seeds}")
    write_atomic(a.out, "\n".join(out) + "\n")
    print(f"ship_select: wrote {a.out}")


RESULTS_ORDER = ["hr-madrl-dc15", "hr-madrl-dc30", "hr-madrl-dc50", "hr-madrl", "case3", "case4", "case5", "case6",
                 "case7", "hr-madrl_ff", "case1", "case1:sched=1", "case2:s=2", "case2:s=3", "case2:s=4", "kalman",
                 "kalman:sched=1", "kalman_ff", "every_s_sfr", "skip_error", "scpc", "semccc", "deadband_hold",
                 "deadband_pred", "send_on_delta", "mirror", "kalman_event", "noise_free", "classic-dc15", "classic-dc30",
                 "classic-dc50", "classic-dc100", "classic-fb-dc15", "classic-fb-dc30", "classic-fb-dc50"]


def grid(s, fmt, names, psnrs):
    head = "| scheme | " + " | ".join(f"{p:g} dB" for p in psnrs) + " |\n|---|" + "---|" * len(psnrs) + "\n"
    body = ""
    for n in names:
        if not any((n, p) in s for p in psnrs):
            continue
        cells = []
        for p in psnrs:
            r = s.get((n, p))
            cells.append("-" if r is None else fmt(r))
        body += f"| {n} | " + " | ".join(cells) + " |\n"
    return head + body


def periodic_names(s):
    key = lambda n: int(n.split("s=")[1].split(",")[0])
    every = sorted({n for (n, _) in s if n.startswith("every_s_sfr:s=") and "sched=1" in n}, key=key)
    kal = sorted({n for (n, _) in s if n.startswith("kalman:s=") and "sched=1" in n}, key=key)
    plain = sorted({n for (n, _) in s if n.startswith("every_s_sfr:s=") and "sched" not in n}, key=key)
    return every, kal, plain


def cmd_results(a):
    test = read_summary(a.test)
    psnrs = sorted({p for (n, p) in test})
    se = lambda r: f"{r['se_mm']:.1f} ± {r['se_ci95']:.1f}"
    dc = lambda r: f"{r['dc']:.3f}"
    both = lambda r: f"{r['se_mm']:.1f} ({r['dc']:.2f})"
    every, kal, plain = periodic_names(test)
    out = [open(a.header).read().rstrip(), ""]
    for key, label, path in path_kinds(a):
        s = read_summary(path)
        out += [f"## Every scheme on {label}", "", "S_e (mm) ± the 95 % interval over the 20 episodes:", "",
                grid(s, se, RESULTS_ORDER, psnrs), "DC (warm-up included):", "", grid(s, dc, RESULTS_ORDER, psnrs),
                f"The fixed designs over s on {label}, S_e in mm (DC): every s-th sample with the SFR and the schedule, "
                "with the Kalman receiver and the schedule, and with the SFR and the paper's gain:", "",
                grid(s, both, every + kal + plain, psnrs)]
        for n in ("hr-madrl-dc15", "hr-madrl-dc30", "hr-madrl-dc50", "case3"):
            path = os.path.join(os.path.dirname(a.test), f"{key}_seeds_{n}.csv")
            if not os.path.exists(path):
                continue
            with open(path, newline="") as f:
                rows = list(csv.DictReader(f))
            if n == "hr-madrl-dc15":
                out += [f"Each rate point over its 5 training seeds on {label} (the shipped option; mean ± the 95 % "
                        "interval over seeds, S_e in mm (DC)):", "",
                        "| scheme | " + " | ".join(f"{float(r['psnr_db']):g} dB" for r in rows) + " |",
                        "|---|" + "---|" * len(rows)]
            out.append(f"| {n} (5 seeds) | " + " | ".join(
                f"{float(r['se_mm_mean']):.1f} ± {float(r['se_mm_ci95']):.1f} ({float(r['dc_mean']):.2f})" for r in rows) + " |")
        out.append("")
    out += [open(a.footer).read().rstrip(), ""]
    write_atomic(a.out, "\n".join(out))
    print(f"ship_select: wrote {a.out}")


def cmd_shipped(a):
    """docs/shipped.md's tables: the shipped schemes beside the references, S_e (DC), test/ and fast handwriting,
    and for each rate point the fixed schemes with a DC at or below its own and an S_e more than 5 % below."""
    names = ["hr-madrl-dc15", "hr-madrl-dc30", "hr-madrl-dc50", "hr-madrl", "case3", "case5", "case6", "case7",
             "case1", "case1:sched=1", "kalman:sched=1", "classic-dc15", "classic-dc30", "classic-dc50", "classic-dc100",
             "classic-fb-dc15", "classic-fb-dc30", "classic-fb-dc50"]
    both = lambda r: f"{r['se_mm']:.1f} ({r['dc']:.2f})"
    out = []
    for _, label, path in path_kinds(a):
        s = read_summary(path)
        psnrs = sorted({p for (n, p) in s})
        every, _, _ = periodic_names(s)
        out += [f"### On {label}", "", "S_e in mm (DC), 20 episodes per cell:", "", grid(s, both, names + every, psnrs)]
        for n in ("hr-madrl-dc15", "hr-madrl-dc30", "hr-madrl-dc50", "case3"):
            out += [f"- `{n}`:"] + ["  " + l for l in check_text(s, n, psnrs).splitlines()]
        out.append("")
    print("\n".join(out))


# Each subcommand: its function and its required string options (the others are added below).
COMMANDS = {
    "schedule": (cmd_schedule, ["results", "out"]),
    "choose": (cmd_choose, ["name", "runs", "reference", "models"]),
    "card": (cmd_card, ["name", "test", "unseen", "models", "header"]),
    "seeds": (cmd_seeds, ["name", "runs", "split", "out"]),
    "results": (cmd_results, ["test", "unseen", "header", "footer", "out"]),
    "shipped": (cmd_shipped, ["test", "unseen"]),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    parsers = {}
    for name, (_, required) in COMMANDS.items():
        parsers[name] = sub.add_parser(name)
        for opt in required:
            parsers[name].add_argument("--" + opt, required=True)
    for name in ("schedule", "card"):
        parsers[name].add_argument("--command", default="isc3 eval", help="the evaluation's command, for the text")
    for name in ("card", "results", "shipped"):
        parsers[name].add_argument("--gestures", help="the summary of a second kind of path nothing is trained on")
    parsers["schedule"].add_argument("--max-gain", type=float, help="the largest gain the schedule may take (1/s)")
    parsers["choose"].add_argument("--base", required=True, choices=["hr-madrl", "case3"])
    parsers["choose"].add_argument("--seeds", type=int, nargs="+", required=True)
    a = ap.parse_args()
    COMMANDS[a.cmd][0](a)


if __name__ == "__main__":
    main()
