#!/usr/bin/python3
"""scripts/plot_results.py's frontier: from a small results CSV (a baseline, a learned scheme over two
target duty cycles in two variant families with two training seeds each), a tuning CSV and a
receiver-bound CSV it draws frontier.png (a real PNG with the expected size) and names it in the report;
the rate knob's runs join into one curve per family, sorted by D, at the seeds' means; a bad bound row is
refused with its file and line. Run by ctest as scripts.plot_frontier."""
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "plot_results.py")

HEADER = "scheme,psnr_db,seed,trajectory,slots,dc,se_mm,p95_mm,max_mm,dc_after_warmup,fault,return_update\n"


def write(path, text):
    with open(path, "w") as f:
        f.write(text)


def main():
    with tempfile.TemporaryDirectory() as d:
        rows = []
        for p, se1 in ((20, 24.0), (40, 6.7)):
            rows.append(f"case1,{p},1,traj_0000,1200,1.0,{se1},{2 * se1},{3 * se1},1.0,0,-1000")
            for family in ("rate", "rate_greedy"):
                for dc_target, dc, se in ((30, 0.31, 1.4 * se1), (15, 0.17, 2 * se1)):
                    for seed in (1, 2):
                        rows.append(f"{family}_dc{dc_target}/hr-madrl/seed{seed},{p},1,traj_0000,1200,{dc + 0.01 * seed},"
                                    f"{se + seed},{2 * se},{3 * se},{dc - 0.06},0,-2000")
        results = os.path.join(d, "results.csv")
        write(results, HEADER + "\n".join(rows) + "\n")
        tuning = os.path.join(d, "tuning.csv")
        write(tuning, "scheme,param,value,psnr_db,dc,dc_ci95,se_mm,se_ci95\n" + "".join(
            f"every_s_sfr:s={s},s,{s},{p},{1 / s:.3f},0,{se * s ** 0.5:.2f},0\n" for s in (1, 2, 4) for p, se in ((20, 24), (40, 6.7))))
        bound = os.path.join(d, "bound.csv")
        write(bound, "psnr_db,receiver,dc,err_mm,q\n" + "".join(
            f"{p},every {s}th (Kalman),{1 / s:.3f},{e * s ** 0.4:.2f},0.01\n" for s in (1, 4, 7) for p, e in ((20.0, 22), (40.0, 3))) +
              "20.0,trigger thr=0.3 (Kalman),0.2,45,0.01\n40.0,\"every 7th, smoother (not causal)\",0.2,2.5,0.1\n")
        sys.path.insert(0, os.path.dirname(SCRIPT))
        import plot_results
        curves = plot_results.rate_curves(plot_results.group(plot_results.read_results(results)), 40)
        assert sorted(curves) == ["hr-madrl", "hr-madrl (greedy)"], curves
        for pts in curves.values():
            assert [d for d, _, _ in pts] == [15, 30], pts
            assert abs(pts[0][1] - 0.185) < 1e-9 and abs(pts[0][2] - (2 * 6.7 + 1.5)) < 1e-9, pts
        out = os.path.join(d, "report")
        run = subprocess.run([sys.executable, SCRIPT, "--results", results, "--out", out, "--models", d, "--tuning", tuning,
                              "--bound", bound], capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        png = os.path.join(out, "frontier.png")
        with open(png, "rb") as f:
            head = f.read(24)
        assert head[:8] == b"\x89PNG\r\n\x1a\n", "frontier.png is not a PNG"
        width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
        assert width > 600 and height > 300, (width, height)
        with open(os.path.join(out, "report.md")) as f:
            md = f.read()
        assert "## The frontier" in md and "![frontier](frontier.png)" in md, md

        write(bound, "psnr_db,receiver,dc,err_mm,q\n20.0,every 4th (Kalman),0.3,not-a-number,0.01\n")
        bad = subprocess.run([sys.executable, SCRIPT, "--results", results, "--out", out, "--models", d, "--bound", bound],
                             capture_output=True, text=True)
        assert bad.returncode != 0 and f"{bound}:2: bad row" in bad.stderr, bad.stderr
    print("plot_frontier: ok")


if __name__ == "__main__":
    main()
