#!/usr/bin/env python3
"""The classical frontier schemes (docs/classic.md): their choice on val/ and the feedback-delay study.

  rates     the periodic sender's rate after the warm-up for each target DC: lines "DC RATE"
  choose    per PSNR the classical candidate with the lowest S_e at a DC at or below a target
            -> the scheme's recipe (TOML) the C++ side reads
  headroom  per feedback delay, PSNR and target DC, the event trigger's S_e (interpolated at the target DC)
            against the periodic sender's -> a CSV and a markdown table

The candidates are rows of the summary CSVs of `isc3 eval` (<stem>.summary.csv) whose scheme is one of
  every_s_sfr:rate=R,sched=1            periodic sender, SFR receiver
  kalman:rate=R,accel=A,sched=1         periodic sender, Kalman receiver
  skip_error:thr=T,sched=1              event trigger (needs feedback), SFR receiver
  kalman_event:thr=T,accel=A,sched=1    event trigger (needs feedback), Kalman receiver
with exactly these parameters; other rows are ignored. A periodic candidate counts for a target DC d when
its rate is rate_for(d, slots, warmup) within 1e-3 relative.
Plain Python: no numpy needed.
"""
import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ship_select import fmt_list, summary_path, write_atomic  # noqa: E402

TARGETS = [0.15, 0.3, 0.5, 1.0]
DC_SLACK = 0.005  # an event threshold qualifies with a val DC up to the target plus this
RATE_TOL = 1e-3   # relative

# base -> (sender, receiver, its parameters besides sched)
KINDS = {
    "every_s_sfr": ("periodic", "sfr", ("rate",)),
    "kalman": ("periodic", "kalman", ("rate", "accel")),
    "skip_error": ("event", "sfr", ("thr",)),
    "kalman_event": ("event", "kalman", ("thr", "accel")),
}


def fail(msg):
    sys.exit(f"classic_select: {msg}")


def rate_for(d, slots, warmup):
    """The periodic rate after the warm-up that gives DC d over an episode of `slots` slots, of which the
    first `warmup` always send: (d*L - W) / (L - W); 1 for d = 1."""
    if not 0 <= warmup < slots:
        raise ValueError(f"warm-up {warmup} not in [0, slots = {slots})")
    if d == 1:
        return 1.0
    r = (d * slots - warmup) / (slots - warmup)
    if not 0 < r <= 1:
        raise ValueError(f"DC {d:g} is not reachable with {warmup} warm-up slots of {slots} (rate {r:.6g})")
    return r


def rate_matches(rate, want):
    return abs(rate - want) <= RATE_TOL * want


def parse_spec(spec):
    """'base:a=1,b=2' -> ('base', {'a': '1', 'b': '2'})."""
    base, _, rest = spec.partition(":")
    params = {}
    for item in filter(None, rest.split(",")):
        name, eq, value = item.partition("=")
        if not eq:
            raise ValueError(f"parameter {item!r} has no '='")
        params[name] = value
    return base, params


def candidate(row):
    """The candidate a summary row describes, or None if it is not one."""
    spec = row["scheme"]
    try:
        base, params = parse_spec(spec)
    except ValueError:
        return None
    if base not in KINDS:
        return None
    tx, receiver, names = KINDS[base]
    if set(params) != set(names) | {"sched"} or params["sched"] != "1":
        return None
    try:
        vals = {k: float(params[k]) for k in names}
    except ValueError:
        return None
    return {"spec": spec, "base": base, "tx": tx, "receiver": receiver, "psnr": float(row["psnr_db"]),
            "rate": vals.get("rate", 0.0), "thr": vals.get("thr", 0.0), "accel": vals.get("accel", 0.0),
            "dc": float(row["dc"]), "se": float(row["se_mm"])}


def read_candidates(results):
    """The candidate rows of a results CSV's summary."""
    path = summary_path(results)
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    missing = [c for c in ("scheme", "psnr_db", "dc", "se_mm") if rows and c not in rows[0]]
    if missing:
        fail(f"{path}: no column {', '.join(missing)}")
    try:
        out = [c for c in map(candidate, rows) if c]
    except ValueError as e:
        fail(f"{path}: {e}")
    if not out:
        fail(f"{path}: no candidate rows (" + ", ".join(KINDS) + ")")
    return out


def periodic_at(cands, p, want):
    return [c for c in cands if c["psnr"] == p and c["tx"] == "periodic" and rate_matches(c["rate"], want)]


def families(cands, p):
    """{(base, accel): [event rows]} at PSNR p."""
    out = {}
    for c in cands:
        if c["psnr"] == p and c["tx"] == "event":
            out.setdefault((c["base"], c["accel"]), []).append(c)
    return out


def threshold_at(rows, target):
    """The row with the largest DC at or below target + DC_SLACK (the lowest S_e among equal DCs), or None."""
    ok = [c for c in rows if c["dc"] <= target + DC_SLACK]
    return min(ok, key=lambda c: (-c["dc"], c["se"], c["spec"])) if ok else None


def qualifying(cands, p, target, want, feedback):
    out = periodic_at(cands, p, want)
    if feedback:
        for _, rows in sorted(families(cands, p).items()):
            c = threshold_at(rows, target)
            if c:
                out.append(c)
    return out


def lowest(cands):
    return min(cands, key=lambda c: (c["se"], c["spec"]))


def choice_line(p, best, ok):
    others = [c for c in ok if c["receiver"] != best["receiver"]]
    line = f"#   {p:g} dB: {best['spec']}  S_e {best['se']:.1f} mm, DC {best['dc']:.3f}"
    if others:
        o = lowest(others)
        line += f" ({o['spec']}: {o['se']:.1f} mm)"
    return line


def recipe_text(a, psnrs, chosen, lines):
    fb = a.feedback_delay is not None
    text = (f"# The recipe of the classical scheme {a.name} (docs/classic.md): chosen on val/ by scripts/classic_select.py\n"
            f"# from {a.command}; per PSNR the candidate with the lowest S_e at a DC at or below {a.target_dc:g}"
            f" (+{DC_SLACK:g}).\n" + "\n".join(lines) + "\n"
            'base = "classic"\n'
            f"target_dc = {a.target_dc:g}\n"
            f"psnr_db = {fmt_list(psnrs)}\n"
            "tx = [" + ", ".join(f'"{c["tx"]}"' for c in chosen) + "]\n"
            f"rate = {fmt_list(c['rate'] for c in chosen)}\n"
            f"thr_mm = {fmt_list(c['thr'] for c in chosen)}\n"
            "receiver = [" + ", ".join(f'"{c["receiver"]}"' for c in chosen) + "]\n"
            f"accel = {fmt_list(c['accel'] for c in chosen)}\n")
    if fb:
        text += f"feedback_delay_slots = {a.feedback_delay:g}\nfeedback_loss_p = {a.feedback_loss:g}\n"
    return text + "schedule = true\n"


def cmd_rates(a):
    for d in a.dc:
        try:
            print(f"{d:g} {rate_for(d, a.slots, a.warmup):.6g}")
        except ValueError as e:
            fail(str(e))


def target_rate(a, d):
    try:
        return rate_for(d, a.slots, a.warmup)
    except ValueError as e:
        fail(str(e))


def cmd_choose(a):
    if a.feedback_delay is None and a.feedback_loss:
        fail("--feedback-loss needs --feedback-delay")
    fb = a.feedback_delay is not None
    want = target_rate(a, a.target_dc)
    cands = read_candidates(a.results)
    psnrs = sorted({c["psnr"] for c in cands})
    chosen, lines = [], []
    for p in psnrs:
        ok = qualifying(cands, p, a.target_dc, want, fb)
        if not ok:
            kinds = f"a periodic rate {want:.6g}" + (
                f" or an event threshold with a DC at or below {a.target_dc + DC_SLACK:g}" if fb else
                "; event triggers count only with --feedback-delay")
            fail(f"{summary_path(a.results)}: no candidate at {p:g} dB for target DC {a.target_dc:g} ({kinds})")
        best = lowest(ok)
        chosen.append(best)
        lines.append(choice_line(p, best, ok))
    write_atomic(a.out, recipe_text(a, psnrs, chosen, lines))
    print(f"classic_select: {a.out}: {a.name} at DC {a.target_dc:g}: "
          + ", ".join(f"{p:g} dB {c['spec']} ({c['se']:.1f} mm)" for p, c in zip(psnrs, chosen)))


def interp(rows, target):
    """S_e of the rows' (DC, S_e) polyline, sorted by DC, at DC target; None outside its DC range."""
    pts = sorted((c["dc"], c["se"]) for c in rows)
    for (d0, s0), (d1, s1) in zip(pts, pts[1:]):
        if d0 <= target <= d1:
            return s0 if d1 == d0 else s0 + (s1 - s0) * (target - d0) / (d1 - d0)
    if len(pts) == 1 and pts[0][0] == target:
        return pts[0][1]
    return None


def label_key(label):
    """oracle sorts as delay -1, dN as N, oneway (no feedback: the Tx's noise-free copy) last."""
    if label == "oracle":
        return -1
    if label == "oneway":
        return 10 ** 9
    if label.startswith("d") and label[1:].isdigit():
        return int(label[1:])
    fail(f"--results: label {label!r} is none of 'oracle', d<delay in slots>, 'oneway'")


def parse_results(items):
    out = {}
    for item in items:
        label, eq, path = item.partition("=")
        if not eq or not path:
            fail(f"--results: {item!r} is not LABEL=PATH")
        label_key(label)
        if label in out:
            fail(f"--results: label {label!r} given twice")
        out[label] = path
    return sorted(out.items(), key=lambda lp: label_key(lp[0]))


def headroom_rows(a):
    rows = []
    for label, path in parse_results(a.results):
        cands = read_candidates(path)
        for p in sorted({c["psnr"] for c in cands}):
            fams = families(cands, p)
            for t in a.target_dc:
                ev = [s for s in (interp(r, t) for r in fams.values()) if s is not None]
                per = [c["se"] for c in periodic_at(cands, p, target_rate(a, t))]
                e, q = (min(ev) if ev else None), (min(per) if per else None)
                h = 100 * (q - e) / q if e is not None and q else None
                rows.append({"label": label, "psnr": p, "target": t, "event": e, "periodic": q, "headroom": h})
    return rows


def fmt(x, spec):
    return "" if x is None else format(x, spec)


def headroom_markdown(rows, targets):
    labels = list(dict.fromkeys(r["label"] for r in rows))
    psnrs = sorted({r["psnr"] for r in rows})
    cols = [(p, t) for p in psnrs for t in targets]
    at = {(r["label"], r["psnr"], r["target"]): r for r in rows}
    out = ["S_e (mm) of the event trigger at the target DC / of the periodic sender (headroom %):", "",
           "| label | " + " | ".join(f"{p:g} dB, DC {t:g}" for p, t in cols) + " |",
           "|---|" + "---|" * len(cols)]
    for lab in labels:
        cells = []
        for p, t in cols:
            r = at.get((lab, p, t))
            if r is None:
                cells.append("-")
                continue
            cell = f"{fmt(r['event'], '.1f') or '-'} / {fmt(r['periodic'], '.1f') or '-'}"
            cells.append(cell + (f" ({r['headroom']:.1f} %)" if r["headroom"] is not None else ""))
        out.append(f"| {lab} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def cmd_headroom(a):
    rows = headroom_rows(a)
    lines = ["label,psnr_db,target_dc,event_se_mm,periodic_se_mm,headroom_pct"]
    lines += [f"{r['label']},{r['psnr']:g},{r['target']:g},{fmt(r['event'], '.3f')},{fmt(r['periodic'], '.3f')},"
              f"{fmt(r['headroom'], '.2f')}" for r in rows]
    write_atomic(a.out, "\n".join(lines) + "\n")
    print(headroom_markdown(rows, a.target_dc))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    ps = {n: sub.add_parser(n) for n in ("rates", "choose", "headroom")}
    for p in ps.values():
        p.add_argument("--slots", type=int, default=1200, help="slots per episode (L)")
        p.add_argument("--warmup", type=int, default=80, help="warm-up slots that always send (W)")
    ps["rates"].add_argument("--dc", type=float, nargs="+", default=TARGETS, help="the target DCs")
    c = ps["choose"]
    c.add_argument("--results", required=True, help="the val/ evaluation's results CSV (its .summary.csv is read)")
    c.add_argument("--target-dc", type=float, required=True)
    c.add_argument("--name", required=True, help="the scheme's name, for the text")
    c.add_argument("--out", required=True, help="the recipe to write")
    c.add_argument("--feedback-delay", type=int, help="the feedback link's delay in slots (event triggers need it)")
    c.add_argument("--feedback-loss", type=float, default=0.0, help="the feedback link's loss probability")
    c.add_argument("--command", default="isc3 eval", help="the evaluation's command, for the text")
    h = ps["headroom"]
    h.add_argument("--results", nargs="+", required=True, metavar="LABEL=PATH",
                   help="one results CSV per feedback delay: oracle=PATH, d0=PATH, d5=PATH, ..., oneway=PATH")
    h.add_argument("--target-dc", type=float, action="append", required=True)
    h.add_argument("--out", required=True, help="the table CSV to write")
    a = ap.parse_args()
    {"rates": cmd_rates, "choose": cmd_choose, "headroom": cmd_headroom}[a.cmd](a)


if __name__ == "__main__":
    main()
