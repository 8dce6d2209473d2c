#!/usr/bin/python3
"""scripts/classic_select.py on small summaries with known answers. Checked: the periodic rate after the
warm-up; `choose` keeps a periodic candidate only at the target's rate (within 1e-3 relative) and with the
schedule, takes of each event family the threshold with the largest DC not above the target + 0.005 (not
the lowest S_e), counts event triggers only with feedback, picks the lowest S_e, and writes the recipe's
comment lines, arrays and feedback keys (absent on a one-way link); a PSNR without a candidate is an error
and writes nothing; `headroom` interpolates each event family's S_e at the target DC (rows unsorted) and
leaves out a target outside every family's DC range. Run by ctest as scripts.classic_select."""
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "classic_select.py")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_ship_select import summary  # noqa: E402  (the summary CSV writer both script tests use)
R15 = "0.0892857"  # rate_for(0.15, 1200, 80)
R30 = "0.25"       # rate_for(0.3, 1200, 80)


def run(*args, ok=True):
    r = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)
    if ok and r.returncode != 0:
        sys.exit(f"classic_select {' '.join(args)} failed: {r.stderr}")
    return r


def check(cond, what):
    if not cond:
        sys.exit("FAIL: " + what)


def check_rates():
    sys.path.insert(0, os.path.join(ROOT, "scripts"))
    from classic_select import rate_for
    check(abs(rate_for(0.15, 1200, 80) - 0.0892857) < 1e-7, "rate_for(0.15, 1200, 80)")
    check(rate_for(1, 1200, 80) == 1, "rate_for(1, ...) = 1")
    from classic_select import label_key
    check(label_key("oracle") < label_key("d0") < label_key("d20") < label_key("oneway"), "headroom labels: oracle, delays, oneway")
    out = run("rates", "--slots", "1200", "--warmup", "80").stdout.splitlines()
    check(out == ["0.15 0.0892857", "0.3 0.25", "0.5 0.464286", "1 1"], "rates: " + str(out))


VAL = [
    # 10 dB: periodic Kalman 41.2 beats periodic SFR 45; a wrong rate and a row without the schedule are
    # not candidates. With feedback, skip_error's threshold 3.5 (DC 0.152, within +0.005) is the one taken,
    # not 5 (DC 0.12, lower S_e), and beats the Kalman receiver's best (kalman_event accel 0.1, 39 mm); the
    # kalman_event family with accel 0.3 has no DC at or below 0.155 and is skipped.
    (f"every_s_sfr:rate={R15},sched=1", 10, 0.15, 45.0),
    (f"kalman:rate={R15},accel=0.3,sched=1", 10, 0.15, 41.2),
    (f"kalman:rate={R30},accel=0.3,sched=1", 10, 0.3, 10.0),
    (f"every_s_sfr:rate={R15}", 10, 0.15, 5.0),
    ("skip_error:thr=2,sched=1", 10, 0.2, 20.0),
    ("skip_error:thr=3.5,sched=1", 10, 0.152, 38.0),
    ("skip_error:thr=5,sched=1", 10, 0.12, 30.0),
    ("kalman_event:thr=3,accel=0.3,sched=1", 10, 0.16, 1.0),
    ("kalman_event:thr=4,accel=0.1,sched=1", 10, 0.149, 39.0),
    ("case1:sched=1", 10, 1.0, 2.0),
    # 20 dB: the rate written with 4 digits still matches; the periodic SFR is best with or without feedback.
    ("every_s_sfr:rate=0.0893,sched=1", 20, 0.15, 20.0),
    ("kalman:rate=0.0893,accel=0.3,sched=1", 20, 0.15, 25.0),
    ("kalman_event:thr=2,accel=0.3,sched=1", 20, 0.15, 22.0),
]


def check_choose(d):
    val = os.path.join(d, "val.csv")
    summary(val, VAL)
    out = os.path.join(d, "classic-dc15.scheme.toml")
    r = run("choose", "--results", val, "--target-dc", "0.15", "--name", "classic-dc15", "--out", out,
            "--command", "isc3 eval --trajectories val")
    check(r.stdout.startswith("classic_select: ") and len(r.stdout.splitlines()) == 1, "choose prints one line: " + r.stdout)
    lines = open(out).read().splitlines()
    want = [
        "# The recipe of the classical scheme classic-dc15 (docs/classic.md): chosen on val/ by scripts/classic_select.py",
        "# from isc3 eval --trajectories val; per PSNR the candidate with the lowest S_e at a DC at or below 0.15 (+0.005).",
        f"#   10 dB: kalman:rate={R15},accel=0.3,sched=1  S_e 41.2 mm, DC 0.150 (every_s_sfr:rate={R15},sched=1: 45.0 mm)",
        "#   20 dB: every_s_sfr:rate=0.0893,sched=1  S_e 20.0 mm, DC 0.150 (kalman:rate=0.0893,accel=0.3,sched=1: 25.0 mm)",
        'base = "classic"',
        "target_dc = 0.15",
        "psnr_db = [10, 20]",
        'tx = ["periodic", "periodic"]',
        f"rate = [{R15}, 0.0893]",
        "thr_mm = [0, 0]",
        'receiver = ["kalman", "sfr"]',
        "accel = [0.3, 0]",
        "schedule = true",
    ]
    check(lines == want, "one-way recipe:\n" + "\n".join(lines))

    run("choose", "--results", val, "--target-dc", "0.15", "--name", "classic-dc15", "--out", out,
        "--feedback-delay", "5", "--feedback-loss", "0.05")
    text = open(out).read()
    lines = text.splitlines()
    check("#   10 dB: skip_error:thr=3.5,sched=1  S_e 38.0 mm, DC 0.152 "
          "(kalman_event:thr=4,accel=0.1,sched=1: 39.0 mm)" in lines, "feedback, 10 dB: " + text)
    for line in ('tx = ["event", "periodic"]', "rate = [0, 0.0893]", "thr_mm = [3.5, 0]", 'receiver = ["sfr", "sfr"]',
                 "accel = [0, 0]", "feedback_delay_slots = 5", "feedback_loss_p = 0.05"):
        check(line in lines, f"feedback recipe has {line!r}: " + text)
    check(lines[-1] == "schedule = true", "feedback recipe ends with the schedule")
    check(not [f for f in os.listdir(d) if ".tmp." in f], "no temporary file left")

    # 30 dB has only a periodic row at another rate: an error naming the PSNR and the target; nothing written.
    bad = os.path.join(d, "bad.csv")
    summary(bad, VAL + [(f"every_s_sfr:rate={R30},sched=1", 30, 0.3, 5.0)])
    bad_out = os.path.join(d, "bad.scheme.toml")
    r = run("choose", "--results", bad, "--target-dc", "0.15", "--name", "x", "--out", bad_out, ok=False)
    check(r.returncode != 0 and "30 dB" in r.stderr and "target DC 0.15" in r.stderr, "no candidate at 30 dB: " + r.stderr)
    check(not os.path.exists(bad_out), "no recipe written on an error")


def check_headroom(d):
    # oracle at 20 dB: kalman_event accel 0.3 through (0.1, 30) and (0.2, 10) -> 20 at DC 0.15; skip_error
    # (0.1, 40), (0.2, 30) -> 35; the lowest, 20, against the periodic 25 (the best at the rate): 20 %.
    # At DC 0.3 no family reaches: the event cell is empty, the periodic one (12) is there.
    summary(os.path.join(d, "oracle.csv"), [
        ("kalman_event:thr=1,accel=0.3,sched=1", 20, 0.2, 10.0), ("kalman_event:thr=2,accel=0.3,sched=1", 20, 0.1, 30.0),
        ("skip_error:thr=1,sched=1", 20, 0.2, 30.0), ("skip_error:thr=2,sched=1", 20, 0.1, 40.0),
        (f"kalman:rate={R15},accel=0.3,sched=1", 20, 0.15, 25.0), (f"every_s_sfr:rate={R15},sched=1", 20, 0.15, 27.0),
        (f"every_s_sfr:rate={R30},sched=1", 20, 0.3, 12.0), ("every_s_sfr:rate=0.2,sched=1", 20, 0.2, 1.0)])
    # d5: accel 0.3 through (0.12, 24), (0.18, 18) -> 21; accel 0.1, rows unsorted, (0.1, 30), (0.2, 20) -> 25:
    # 21 against 25: 16 %.
    summary(os.path.join(d, "d5.csv"), [
        ("kalman_event:thr=1,accel=0.3,sched=1", 20, 0.18, 18.0), ("kalman_event:thr=2,accel=0.3,sched=1", 20, 0.12, 24.0),
        ("kalman_event:thr=1,accel=0.1,sched=1", 20, 0.3, 5.0), ("kalman_event:thr=2,accel=0.1,sched=1", 20, 0.1, 30.0),
        ("kalman_event:thr=3,accel=0.1,sched=1", 20, 0.2, 20.0),
        (f"kalman:rate={R15},accel=0.3,sched=1", 20, 0.15, 25.0)])
    table = os.path.join(d, "headroom.csv")
    r = run("headroom", "--results", "d5=" + os.path.join(d, "d5.csv"), "oracle=" + os.path.join(d, "oracle.csv"),
            "--target-dc", "0.15", "--target-dc", "0.3", "--out", table)
    rows = open(table).read().splitlines()
    want = ["label,psnr_db,target_dc,event_se_mm,periodic_se_mm,headroom_pct",
            "oracle,20,0.15,20.000,25.000,20.00",
            "oracle,20,0.3,,12.000,",
            "d5,20,0.15,21.000,25.000,16.00",
            "d5,20,0.3,5.000,,"]
    check(rows == want, "headroom CSV:\n" + "\n".join(rows))
    check("| oracle | 20.0 / 25.0 (20.0 %) | - / 12.0 |" in r.stdout, "headroom table: " + r.stdout)
    check("| d5 | 21.0 / 25.0 (16.0 %) | 5.0 / - |" in r.stdout, "headroom table: " + r.stdout)
    r = run("headroom", "--results", "late=" + table, "--target-dc", "0.15", "--out", table, ok=False)
    check(r.returncode != 0 and "'late'" in r.stderr, "a bad label is an error: " + r.stderr)


def main():
    check_rates()
    with tempfile.TemporaryDirectory() as d:
        check_choose(d)
        check_headroom(d)
    print("classic_select: all checks passed")


if __name__ == "__main__":
    main()
