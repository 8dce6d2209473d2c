#!/usr/bin/python3
"""scripts/frontier_table.py on a small sweep with known answers: two groups of two training seeds at one
PSNR, a fixed scheme and an every-s-th curve through (0.25, 20) - (0.5, 10) - (1, 5) mm. Checked: the
seeds' mean and Student-t interval (t = 12.706 for 2 seeds), each seed against the curve in per cent, the
count of cells near the target, and the frontier check (a fixed point below the curve joining the groups'
means is named with its margin, one above it is not); a bad --target is refused. Run by ctest as
scripts.frontier_table."""
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "frontier_table.py")
HEADER = "scheme,psnr_db,seed,trajectory,slots,dc,se_mm,p95_mm,max_mm,dc_after_warmup,fault,return_update\n"


def main():
    with tempfile.TemporaryDirectory() as d:
        rows = [
            # group lo: seeds at DC 0.25 / 0.35 (curve 20 / 16 mm), S_e 22 and 14.4 -> +10 % and -10 %
            "lo/hr-madrl/seed1,30,1,t0,1200,0.25,22.0,1,1,0.2,0,0",
            "lo/hr-madrl/seed2,30,1,t0,1200,0.35,14.4,1,1,0.3,0,0",
            # group hi: DC 0.5 twice (curve 10 mm), S_e 9 and 11 over two episodes each -> means 9.0, 11.0
            "hi/hr-madrl/seed1,30,1,t0,1200,0.5,8.0,1,1,0.4,0,0",
            "hi/hr-madrl/seed1,30,2,t0,1200,0.5,10.0,1,1,0.4,0,0",
            "hi/hr-madrl/seed2,30,1,t0,1200,0.5,11.0,1,1,0.4,0,0",
            # a faulted episode is left out
            "hi/hr-madrl/seed2,30,2,t0,1200,0.9,99.0,1,1,0.9,diverged,0",
            "case1,30,1,t0,1200,1.0,12.0,1,1,1.0,0,0",
        ]
        results = os.path.join(d, "results.csv")
        with open(results, "w") as f:
            f.write(HEADER + "\n".join(rows) + "\n")
        tuning = os.path.join(d, "results.tuning.csv")
        with open(tuning, "w") as f:
            f.write("scheme,param,value,psnr_db,dc,dc_ci95,se_mm,se_ci95\n")
            for s, dc, se in ((4, 0.25, 20.0), (2, 0.5, 10.0), (1, 1.0, 5.0)):
                f.write(f"every_s_sfr:s={s},s,{s},all,{dc},0,{se},0\n")
                f.write(f"every_s_sfr:s={s},s,{s},30,{dc},0,{se},0\n")
        run = subprocess.run([sys.executable, SCRIPT, "--results", results, "--tuning", tuning, "--target", "lo/hr-madrl=0.3",
                              "--curve", "lo/hr-madrl,hi/hr-madrl"], capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        out = run.stdout
        # lo: DC mean 0.30 +- 12.706 * 0.0707 / sqrt(2) = 0.635; S_e 18.2 +- 48.3; seeds +10 % and -10 %
        assert "DC 0.300 +- 0.635 (0.25-0.35)" in out, out
        assert "S_e 18.2 +- 48.3 (14.4-22.0) mm" in out, out
        assert "against every_s_sfr: -10 to +10 %" in out, out
        assert "cells within 0.1 of 0.3: 2 of 2" in out, out
        # hi: the faulted episode is left out, so seed 2 is 11.0 at DC 0.5; seeds -10 % and +10 %
        assert "DC 0.500 +- 0.000 (0.50-0.50)  S_e 10.0 +- 12.7 (9.0-11.0) mm" in out, out
        # the curve joins (0.30, 18.2) and (0.50, 10.0); every 4th (0.25, 20) lies below its lowest point's
        # S_e at a lower DC, every 2nd (0.5, 10) is on it (not below), case1 at DC 1 is off its range
        frontier = out.split("frontier:")[1]
        assert "curve 0.300/18.2 -> 0.500/10.0" in frontier, out
        assert "lower DC and lower S_e than a point of the curve: none" in frontier, out
        assert "below the lines joining the points: none" in frontier, out
        # a point inside the range and below: move case1 to DC 0.4 with 12 mm (curve there: 14.1 mm)
        with open(results, "a") as f:
            f.write("send_on_delta,30,1,t0,1200,0.4,12.0,1,1,0.4,0,0\n")
        run = subprocess.run([sys.executable, SCRIPT, "--results", results, "--tuning", tuning,
                              "--curve", "lo/hr-madrl,hi/hr-madrl"], capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        # it also has a lower DC and S_e than the point (0.50, 10.0)? No: 12 > 10; and than (0.30, 18.2)? No:
        # 0.4 > 0.3. A point at (0.28, 17.0) beats (0.30, 18.2) by 6.6 %.
        assert "send_on_delta (0.40, 12.0 mm: -14.9 %)" in run.stdout, run.stdout
        assert "a point of the curve: none" in run.stdout, run.stdout
        with open(results, "a") as f:
            f.write("mirror,30,1,t0,1200,0.28,17.0,1,1,0.2,0,0\n")
        run = subprocess.run([sys.executable, SCRIPT, "--results", results, "--tuning", tuning,
                              "--curve", "lo/hr-madrl,hi/hr-madrl"], capture_output=True, text=True)
        assert "mirror (DC 0.280, 17.0 mm) beats 0.300/18.2 by 6.6 %" in run.stdout, run.stdout
        assert "mirror (0.28, 17.0 mm: below the lowest point)" in run.stdout, run.stdout
        bad = subprocess.run([sys.executable, SCRIPT, "--results", results, "--tuning", tuning, "--target", "lo=x"],
                             capture_output=True, text=True)
        assert bad.returncode != 0 and "--target lo=x" in bad.stderr, bad.stderr
    print("frontier_table: ok")


if __name__ == "__main__":
    main()
