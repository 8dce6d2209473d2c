#!/usr/bin/python3
"""scripts/ship_select.py on small summaries with known answers. Checked: the schedule takes Case 1's gain
with the lowest S_e at each PSNR; `choose` takes the run-time option with the lowest mean score over seeds
and then the median seed (not the best), copies that seed's policy files under the scheme's name and writes
a recipe the C++ side reads (base, params, schedule); `seeds` gives the mean and Student-t interval over
seeds; the card names a fixed scheme with a DC at or below the point's and an S_e more than 5 % below it,
and no other. Run by ctest as scripts.ship_select."""
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "ship_select.py")
HEAD = "scheme,psnr_db,episodes,dc,dc_ci95,dc_after_warmup,dc_after_warmup_ci95,se_mm,se_ci95,p95_mm,p95_ci95,max_mm,max_ci95\n"


def summary(path, rows):
    """rows: (scheme, psnr, dc, se)"""
    with open(path[:-4] + ".summary.csv", "w") as f:
        f.write(HEAD)
        for s, p, dc, se in rows:
            name = f'"{s}"' if "," in s else s
            f.write(f"{name},{p},10,{dc},0,{dc},0,{se},1.0,0,0,0,0\n")


def run(*args):
    r = subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"ship_select {' '.join(args)} failed: {r.stderr}")
    return r.stdout


def check(cond, what):
    if not cond:
        sys.exit("FAIL: " + what)


def main():
    with tempfile.TemporaryDirectory() as d:
        # The schedule: at 20 dB K = 5 is best, at 40 dB K = 15.
        summary(os.path.join(d, "gains.csv"), [("case1:gain=5", 20, 1, 20.0), ("case1:gain=15", 20, 1, 50.0),
                                               ("case1:gain=5", 40, 1, 12.0), ("case1:gain=15", 40, 1, 6.0)])
        out = os.path.join(d, "gain_schedule.toml")
        run("schedule", "--results", os.path.join(d, "gains.csv"), "--out", out)
        text = open(out).read()
        check("gain_schedule_psnr_db = [20, 40]" in text and "gain_schedule = [5, 15]" in text, "schedule: " + text)
        # Capped at 10: at 40 dB the best gain not above the cap is 5.
        run("schedule", "--results", os.path.join(d, "gains.csv"), "--out", out, "--max-gain", "10")
        text = open(out).read()
        check("gain_schedule = [5, 5]" in text and "Never above K = 10" in text, "capped schedule: " + text)

        # choose: three seeds; the bound trust_above=0 has the lower mean score; scores under it 1.2, 0.9, 1.0
        # -> the median is seed 3 (1.0), not the best (seed 2).
        runs, models = os.path.join(d, "runs"), os.path.join(d, "models")
        os.makedirs(models)
        summary(os.path.join(d, "ref.csv"), [("case1:sched=1", 20, 1, 10.0), ("case1:sched=1", 40, 1, 5.0)])
        for seed, free, bound in ((1, 1.5, 1.2), (2, 1.6, 0.9), (3, 1.1, 1.0)):
            rd = os.path.join(runs, f"seed{seed}")
            os.makedirs(rd)
            rows = []
            for opt, sc in (("hr-madrl", free), ("hr-madrl:trust_above=0", bound), ("hr-madrl:trust=0", 2.0)):
                rows += [(opt, 20, 0.15, 10.0 * sc), (opt, 40, 0.15, 5.0 * sc)]
            summary(os.path.join(rd, "val.csv"), rows)
            for role in ("update", "gain"):
                with open(os.path.join(rd, f"hr-madrl_{role}.isc3nn"), "w") as f:
                    f.write(f"{role} of seed {seed}")
            with open(os.path.join(rd, "curve.csv"), "w") as f:
                f.write("episode\n")
        run("choose", "--name", "hr-madrl-dc15", "--base", "hr-madrl", "--runs", runs, "--seeds", "1", "2", "3",
            "--reference", os.path.join(d, "ref.csv"), "--models", models)
        recipe = open(os.path.join(models, "hr-madrl-dc15.scheme.toml")).read()
        check('base = "hr-madrl"\nparams = "trust_above=0"\nschedule = true\n' in recipe, "recipe: " + recipe)
        check("seed 3:" in recipe and recipe.index("<- shipped") > recipe.index("seed 3:"), "median seed: " + recipe)
        check(open(os.path.join(models, "hr-madrl-dc15_update.isc3nn")).read() == "update of seed 3", "copied files")

        # seeds: S_e 10, 12, 14 at one PSNR: mean 12, sd 2, t(2) = 4.303 -> interval 4.969.
        for seed, se in ((1, 10.0), (2, 12.0), (3, 14.0)):
            summary(os.path.join(runs, f"seed{seed}", "test.csv"), [("hr-madrl:trust_above=0", 20, 0.15, se)])
        seeds_csv = os.path.join(d, "seeds.csv")
        run("seeds", "--name", "hr-madrl-dc15", "--runs", runs, "--split", "test", "--out", seeds_csv)
        row = open(seeds_csv).read().splitlines()[1].split(",")
        check(row[2] == "3" and abs(float(row[5]) - 12.0) < 1e-9 and abs(float(row[6]) - 4.969) < 1e-3, "seeds: " + str(row))

        # card: every 4th sample at DC 0.14 with 9 mm dominates a point at DC 0.15 with 10 mm (more than 5 %
        # below, DC not above); every 3rd at DC 0.20 does not (DC above); case1 at DC 1 does not.
        res = os.path.join(d, "res")
        os.makedirs(res)
        rows = [("hr-madrl-dc15", 20, 0.15, 10.0), ("every_s_sfr:s=4,sched=1", 20, 0.14, 9.0),
                ("every_s_sfr:s=3,sched=1", 20, 0.20, 5.0), ("case1", 20, 1.0, 20.0), ("hr-madrl", 20, 0.4, 30.0)]
        summary(os.path.join(res, "test.csv"), rows)
        summary(os.path.join(res, "unseen.csv"), [("hr-madrl-dc15", 20, 0.15, 10.0), ("every_s_sfr:s=4,sched=1", 20, 0.14, 9.6)])
        header = os.path.join(d, "head.md")
        with open(header, "w") as f:
            f.write("# hr-madrl-dc15\n")
        summary(os.path.join(res, "gestures.csv"), [("hr-madrl-dc15", 20, 0.15, 10.0), ("every_s_sfr:s=4,sched=1", 20, 0.14, 8.0)])
        run("card", "--name", "hr-madrl-dc15", "--test", os.path.join(res, "test.csv"), "--unseen",
            os.path.join(res, "unseen.csv"), "--gestures", os.path.join(res, "gestures.csv"), "--models", models,
            "--header", header)
        card = open(os.path.join(models, "hr-madrl-dc15.md")).read()
        test_part, rest = card.split("## On fast handwriting")
        unseen_part, gestures_part = rest.split("## On gestures with a slow tremor")
        check("dominated by every_s_sfr:s=4,sched=1 (8.0 mm at DC 0.140)" in gestures_part, "card, gestures: " + gestures_part)
        check("dominated by every_s_sfr:s=4,sched=1 (9.0 mm at DC 0.140)" in test_part, "card, test: " + test_part)
        check("s=3" not in test_part.split("Against every fixed scheme")[1], "card: a higher DC does not dominate")
        check("no fixed scheme has a DC at or below it" in unseen_part, "card, unseen: 9.6 is within 5 %")
        check('params = "trust_above=0"' in card, "card shows the recipe")
    print("ship_select: all checks passed")


if __name__ == "__main__":
    main()
